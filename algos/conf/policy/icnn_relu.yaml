# Consensus ICNN as the paper has it: ReLU activations (its section 4: every network has ReLU layers).
defaults:
  - icnn
  - _self_
label: icnn_relu          # in leaderboards, beside the softplus default (icnn)
kwargs:
  activation: relu
