# Ablation (issue 31): the paper's ICNN plus ONE of our extras, the learned full quadratic term A = mu I + F F^T
# (started at k I); damping fixed at the task's. icnn_relu_paper has neither extra, icnn_relu both.
defaults:
  - icnn_relu
  - _self_
label: icnn_relu_learned_a
kwargs:
  learn_quadratic: true
  learn_damping: false
