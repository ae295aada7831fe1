# Ablation (issue 31): Consensus Normflow given the extras our ICNN head has - a learned latent gain matrix
# K = 0.1 k I + F F^T (started at k I) and a learned positive diagonal damping D (started at the task's) - so that
# what they add is attributed to them and not to the ICNN. normflow_relu has both fixed, as published.
defaults:
  - normflow_relu
  - _self_
label: normflow_relu_extras
kwargs:
  learn_gain: true
  learn_damping: true
