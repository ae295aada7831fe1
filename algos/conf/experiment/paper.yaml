# @package _global_
# The paper's protocol: placing and insertion (3 Franka arms) x its three policies x 10 seeds x 1M env steps,
# then the displacement evaluation: d in {0, 0.1, 0.2, 0.5, 1} m along 8 horizontal directions 45 degrees
# apart, the same 100 starts for every (d, direction), the mean law and the noisy policy, and the paper's
# 10-trial figure (the first 10 of the 100). 60 runs. The policies as the paper has them: the ICNN with ReLU
# (icnn_relu), Consensus Normflow with ReLU coupling nets (normflow_relu) and one centralised FCNN on the
# absolute team state (central_fcnn); each with the init_std and lr of the fairness search (its YAML).
# Each finished run's rows are committed to the results store (benchmarks/results/sweeps/paper):
#   python -m algos.bench.sweep +experiment=paper store=$PWD/benchmarks/results/sweeps/paper store_commit=true
# Our variants beside them (5 seeds, the same store):
#   python -m algos.bench.sweep +experiment=paper policy=icnn,fcnn "seed=range(5)" store=... store_commit=true
# (icnn: softplus; fcnn: per-robot, on its neighbours' relative positions and aggregates plus its own position).
defaults:
  - override /hydra/launcher: joblib   # n_jobs=-1: one job per core

n_robots: 3
total_frames: 1000000
checkpoint_every_frames: 100000
nthread: 1                      # one MuJoCo thread per job: jobs run side by side
torch_threads: 1                # one learner thread per job, likewise
progress: false
evaluate: true
eval:
  displacements: [0.0, 0.1, 0.2, 0.5, 1.0]
  directions: 8                 # each d > 0 along 8 horizontal directions 45 degrees apart, the same starts for each
  modes: [deterministic, stochastic]
  trials: 100
  video: false
wandb:
  mode: disabled

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/paper
  sweeper:
    params:
      task: placing,insertion
      policy: icnn_relu,normflow_relu,central_fcnn
      seed: range(10)
  callbacks:
    progress:
      _target_: algos.bench.sweep.SweepProgress
