# @package _global_
# The round-4 learning settings for multi_insertion (benchmarks/TRAINING.md): gSDE exploration on the consensus
# error, an entropy bonus that keeps it alive, and the reward length scale 3 cm (pegs start a few cm away).
# 1.2M env steps, about 6-7 minutes here for icnn.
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
task:
  kwargs:
    length_scale: 0.03
