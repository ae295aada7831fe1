# FCNN baseline: MLP with two hidden ReLU layers; sees absolute positions as in the paper.
name: fcnn
absolute_positions: true
init_std: 0.3
exploration: white        # white: per-step noise | gsde: per-episode gain perturbation (algos/exploration.py)
sde_std: 0.3              # gsde: std of the perturbation entries, as a fraction of the task gain k
sde_learn: true           # gsde: learn Sigma (false: keep it at its initial value)
kwargs:
  hidden_sizes: [64, 64]
