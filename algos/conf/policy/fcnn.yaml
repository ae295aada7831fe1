# FCNN baseline: MLP with two hidden ReLU layers; sees absolute positions as in the paper.
name: fcnn
absolute_positions: true
init_std: 0.3
kwargs:
  hidden_sizes: [64, 64]
