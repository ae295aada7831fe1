# The paper's "Standard FCNN" (its predecessor code: SB3 MlpPolicy on the whole team's absolute state):
# ONE network, two hidden ReLU layers, from every robot's absolute position (and velocity, force tasks) to
# every robot's action. Centralised: not decentralisable (execution and export refuse it).
name: central_fcnn
lr: 0.003                 # chosen by the fairness search (benchmarks/fairness.py)
absolute_positions: true
init_std: 1               # chosen by the fairness search (benchmarks/fairness.py)
kwargs:
  hidden_sizes: [64, 64]
