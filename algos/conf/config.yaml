# Top config: python -m algos.train task=<task> policy=<policy> algo=<algo> topology=<topology> n_robots=N seed=S
defaults:
  - config_schema
  - task: formation
  - policy: icnn
  - exploration: white
  - algo: mappo
  - topology: complete
  - eval: default
  - override hydra/job_logging: stdout   # no <job>.log written into the run folder before the job runs
  - _self_

n_robots: 3
seed: 0
num_envs: 32              # simulations stepped together; one iteration = one episode of each
total_frames: 100000      # env steps (one frame = one step of one simulation, all robots)
checkpoint_every_frames: 25000
resume: false             # true: continue from run_dir/checkpoints/last.pt
run_dir: ${hydra:runtime.output_dir}
device: cpu               # the learner's device (cuda moves actor, critic and minibatches)
backend: ${default_backend:${task.entry_point}}  # native: batched TorchRL env; pettingzoo: PettingZooWrapper (with an entry point)
nthread: null             # MuJoCo threads of the batched core (null: min(2, cores))
torch_threads: null       # PPO-update threads (null: min(2, cores)); collection acts on 1 while MuJoCo's batch has the cores
progress: true
evaluate: false           # run the displacement evaluation after training
wandb:
  mode: offline           # offline | online | disabled
  project: invariant-consensus-marl

hydra:
  run:
    dir: runs/${hydra.sweep.subdir}   # the run folder's name, in one place
  sweep:
    dir: multirun
    subdir: ${task_label:${task.name},${task.entry_point}}_${policy_label:${policy.name},${policy.label}}_${algo.name}_n${n_robots}_${topology.name}_s${seed}
  job:
    chdir: false
  output_subdir: null     # no .hydra/ either: a run folder holds only what the run writes (its config.yaml)
