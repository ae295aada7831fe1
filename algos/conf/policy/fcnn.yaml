# FCNN baseline: MLP with two hidden ReLU layers; sees absolute positions as in the paper.
name: fcnn
lr: 0.003                 # chosen by the fairness search (benchmarks/fairness.py)
absolute_positions: true
init_std: 1               # chosen by the fairness search (benchmarks/fairness.py)
kwargs:
  hidden_sizes: [64, 64]
