# Consensus Normflow baseline (Yin et al., 2022): RealNVP on absolute positions.
name: normflow
absolute_positions: true
init_std: 0.3
exploration: white        # white: per-step noise | gsde: per-episode gain perturbation (algos/exploration.py)
sde_std: 0.3              # gsde: std of the perturbation entries, as a fraction of the task gain k
sde_learn: true           # gsde: learn Sigma (false: keep it at its initial value)
kwargs:
  n_flows: 1
  hidden: 16
  gain: null              # K (null: the task's linear gain)
  damping: null           # D (null: the task's linear damping)
