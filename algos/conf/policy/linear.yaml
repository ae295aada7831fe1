# Linear consensus law (2): P = k/2 |y|^2; only the exploration std is learned.
name: linear
absolute_positions: false
init_std: 0.3
exploration: white        # white: per-step noise | gsde: per-episode gain perturbation (algos/exploration.py)
sde_std: 0.3              # gsde: std of the perturbation entries, as a fraction of the task gain k
sde_learn: true           # gsde: learn Sigma (false: keep it at its initial value)
kwargs:
  gain: null              # k (null: the task's linear_gains)
  damping: null           # D of the force law (null: the task's)
