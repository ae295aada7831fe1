# @package _global_
# Smoke sweep: 8 tiny runs (2 topologies (complete, path) x 2 policies x 2 seeds) with evaluation; a few minutes on 2 cores.
#   python -m algos.bench.sweep +experiment=smoke
defaults:
  - override /task: formation          # a group choice, so that task=<name> on the command line still wins
  - override /hydra/launcher: joblib   # n_jobs=-1: one job per core

n_robots: 3
total_frames: 12800             # 2 PPO iterations of 32 episodes x 200 steps
checkpoint_every_frames: 6400
nthread: 1                      # one MuJoCo thread per job: jobs run side by side
torch_threads: 1                # one learner thread per job, likewise
progress: false
evaluate: true
eval:
  displacements: [0.0, 0.1, 0.2, 0.5]
  trials: 32
  video: false
wandb:
  mode: disabled

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/smoke
  sweeper:
    params:
      topology: complete,path
      policy: icnn,fcnn
      seed: 0,1
  callbacks:
    progress:
      _target_: algos.bench.sweep.SweepProgress
