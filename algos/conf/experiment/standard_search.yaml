# @package _global_
# The search of the standard sweep v3 (issue 35, point 5; the protocol of benchmarks/RULES.md, "Fair to every
# method"): each policy of the sweep gets the same grid of its two knobs - the white exploration's initial std
# (a fraction of the action half-range) x the learning rate - on held-out seeds (100-102, which no sweep run
# uses), on one certified cell of the crossing task (n = 9, ring: benchmarks/README.md, "Learning cells,
# certified inside the policy class"), at the sweep's budget. 81 runs; the choice per policy is the setting with
# the highest deterministic success at d = 0 over the three seeds (by return_auc where no setting succeeds,
# marked so), and a choice on the grid's edge extends the grid before the sweep runs:
#   python -m algos.bench.sweep +experiment=standard_search store=$PWD/benchmarks/results/sweeps/standard_search store_commit=true
#   python benchmarks/fairness.py benchmarks/results/sweeps/standard_search
defaults:
  - override /task: crossing
  - override /topology: ring
  - override /hydra/launcher: joblib   # n_jobs=-1: one job per core

n_robots: 9
total_frames: 300000
checkpoint_every_frames: 100000
nthread: 1
torch_threads: 1
progress: false
evaluate: true
eval:
  displacements: [0.0]
  modes: [deterministic, stochastic]
  trials: 100
  video: false
wandb:
  mode: disabled
algo:
  critic_lr: ${policy.lr}       # the searched rate is the critic's too (one rate for both, as its first runs had it)

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/standard_search
    subdir: ${task.name}_${policy_label:${policy.name},${policy.label}}_n${n_robots}_${topology.name}_std${policy.init_std}_lr${policy.lr}_s${seed}
  sweeper:
    params:
      policy: icnn,normflow,fcnn
      policy.init_std: 0.1,0.3,1.0
      policy.lr: 3e-4,1e-3,3e-3
      seed: 100,101,102
  callbacks:
    progress:
      _target_: algos.bench.sweep.SweepProgress
