# Ablation (issue 31): the paper's ICNN plus ONE of our extras, the learned positive diagonal damping D of
# eq. (4) (started at the task's); quadratic term fixed at k I. Force control only: a first-order law has no D.
defaults:
  - icnn_relu
  - _self_
label: icnn_relu_learned_d
kwargs:
  learn_quadratic: false
  learn_damping: true
