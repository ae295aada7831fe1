# Consensus ICNN as the paper has it: ReLU activations (its section 4: every network has ReLU layers).
defaults:
  - icnn
  - _self_
label: icnn_relu          # in leaderboards, beside the softplus default (icnn)
lr: 0.003                 # chosen by the fairness search (benchmarks/fairness.py)
init_std: 0.3             # chosen by the fairness search (benchmarks/fairness.py)
kwargs:
  activation: relu
