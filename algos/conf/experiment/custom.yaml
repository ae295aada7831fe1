# @package _global_
# A sweep over a task of your own (a module that registers it with pz_envs.register, as examples/custom_task.py
# does): trains every (policy, seed), evaluates each run under the displacement protocol, prints a line per
# finished job, and leaves a folder that aggregate, figures and export read. Copy it to make your own grid.
#   python -m algos.bench.sweep +experiment=custom task.module=my_tasks task.name=rendezvous n_robots=4
#   python -m algos.bench aggregate multirun/custom          # -> custom_runs.csv, custom.csv (IQM, CIs, success@d)
# Any key narrows or widens it: seed=0, policy=icnn,fcnn,linear, total_frames=200000, hydra.sweep.dir=...
defaults:
  - override /task: custom
  - override /hydra/launcher: joblib   # n_jobs=-1: one job per core

total_frames: 64000             # 10 PPO iterations of 32 episodes of 200 steps; raise it for a real comparison
checkpoint_every_frames: 32000
nthread: 1                      # one MuJoCo thread per job: jobs run side by side
torch_threads: 1                # one learner thread per job, likewise
progress: false                 # jobs side by side: one line per finished job instead of their bars
evaluate: true
eval:
  displacements: [0.0, 0.5, 1.0]
  trials: 32
  video: false
wandb:
  mode: disabled

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/custom
  sweeper:
    params:
      policy: icnn,fcnn
      seed: 0,1,2
  callbacks:
    progress:
      _target_: algos.bench.sweep.SweepProgress
