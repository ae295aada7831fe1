# Consensus Normflow with the L4DC paper's networks: coupling nets of two hidden ReLU layers.
defaults:
  - normflow
  - _self_
label: normflow_relu      # in leaderboards, beside the predecessor code's SELU coupling nets (normflow)
lr: 0.003                 # chosen by the fairness search (benchmarks/fairness.py)
init_std: 0.3             # chosen by the fairness search (benchmarks/fairness.py)
kwargs:
  activation: relu
