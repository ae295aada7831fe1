# The paper's "Standard FCNN" (its predecessor code: SB3 MlpPolicy on the whole team's absolute state):
# ONE network, two hidden ReLU layers, from every robot's absolute position (and velocity, force tasks) to
# every robot's action. Centralised: not decentralisable (execution and export refuse it).
name: central_fcnn
absolute_positions: true
init_std: 0.3
exploration: white        # white: per-step noise | gsde: per-episode gain perturbation (algos/exploration.py)
sde_std: 0.3              # gsde: std of the perturbation entries, as a fraction of the task gain k
sde_learn: true           # gsde: learn Sigma (false: keep it at its initial value)
kwargs:
  hidden_sizes: [64, 64]
