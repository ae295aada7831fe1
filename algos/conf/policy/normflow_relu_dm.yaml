# Consensus Normflow (normflow_relu) reading positions in decimetres from the task's nominal team position
# (issue 31, point 2); its gains stay metric, so it starts from the same linear law (marl_consensus/heads.py).
defaults:
  - normflow_relu_centred
  - _self_
label: normflow_relu_dm
kwargs:
  input_scale: 0.1
