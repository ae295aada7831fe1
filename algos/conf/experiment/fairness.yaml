# @package _global_
# The fairness search (benchmarks/README.md, "Fairness protocol"): the same small search for every policy of
# the paper protocol and our variants, on held-out seeds (not 0-9), at the same budget per policy:
# initial exploration std {0.1, 0.3, 1.0} x learning rate {3e-4, 3e-3} (the actor's, policy.lr, and the critic's
# with it: one rate for both, as the stored search had it), both paper tasks, seed 100,
# 300,000 env steps, then the deterministic success over 100 episodes at d = 0. 60 runs, ~1.5 h with 2 jobs here
# (placing ran 1,950 frames/s per job with two side by side: ~170 s per run with startup and evaluation).
#   python -m algos.bench.sweep +experiment=fairness store=$PWD/benchmarks/results/sweeps/fairness store_commit=true
#   python benchmarks/fairness.py benchmarks/results/sweeps/fairness --publish   # the choice per policy -> CSV
defaults:
  - override /hydra/launcher: joblib   # n_jobs=-1: one job per core

n_robots: 3
total_frames: 300000
checkpoint_every_frames: 100000
nthread: 1
torch_threads: 1
progress: false
evaluate: true
eval:
  displacements: [0.0]
  trials: 100
  video: false
wandb:
  mode: disabled
algo:
  critic_lr: ${policy.lr}       # the critic trains at the searched rate too

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/fairness
    subdir: ${task.name}_${policy_label:${policy.name},${policy.label}}_std${policy.init_std}_lr${policy.lr}_s${seed}
  sweeper:
    params:
      task: placing,insertion
      policy: icnn_relu,normflow_relu,central_fcnn,icnn,fcnn
      policy.init_std: 0.1,0.3,1.0
      policy.lr: 3e-4,3e-3
      seed: 100
  callbacks:
    progress:
      _target_: algos.bench.sweep.SweepProgress
