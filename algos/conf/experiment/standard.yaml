# @package _global_
# Standard sweep: formation x 5 topologies x n_robots {3, 6, 12, 24} x {icnn, normflow, fcnn, linear} x 3 seeds
# = 240 runs of 64,000 env steps (10 PPO iterations), each evaluated at 6 displacements.
# The budget makes the sweep ~3.4 CPU-hours (~1.7 h wall with 2 jobs) on the project's 2-core machine (benchmarks/README.md, `sweep_plan.py`).
#   python -m algos.bench.sweep +experiment=standard
defaults:
  - override /task: formation          # a group choice, so that task=<name> on the command line still wins
  - override /hydra/launcher: joblib   # n_jobs=-1: one job per core

total_frames: 64000
checkpoint_every_frames: 32000
resume: true                    # every sweep job continues from its checkpoint when there is one
nthread: 1                      # one MuJoCo thread per job: jobs run side by side
torch_threads: 1                # one learner thread per job, likewise
progress: false
evaluate: true
eval:
  displacements: [0.0, 0.1, 0.2, 0.5, 1.0, 2.0]
  trials: 32
  video: false
wandb:
  mode: disabled

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/standard
  sweeper:
    params:
      topology: complete,ring,path,star,random
      n_robots: 3,6,12,24
      policy: icnn,normflow,fcnn,linear
      seed: 0,1,2
  callbacks:
    progress:
      _target_: algos.bench.sweep.SweepProgress
