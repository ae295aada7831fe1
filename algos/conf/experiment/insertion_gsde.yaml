# @package _global_
# The round-4 learning settings for multi_insertion (benchmarks/TRAINING.md): gSDE exploration on the consensus
# error and an entropy bonus that keeps it alive (the reward length scale of 3 cm, round 4's third setting, is
# multi_insertion's own since its version 2). 1.2M env steps.
#   python -m algos.train +experiment=insertion_gsde policy=icnn seed=0
defaults:
  - override /task: multi_insertion
  - override /exploration: gsde

n_robots: 3
total_frames: 1200000
policy:
  init_std: 0.02
exploration:
  sde_std: 0.6
algo:
  entropy_coeff: 0.01
