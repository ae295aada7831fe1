# Consensus Normflow (normflow_relu) whose flow reads positions from the task's nominal team position instead of
# the world origin (issue 31, point 2: the input frame is a setting of this baseline the paper does not state).
# The centre is the task's, given on the command line: placing [0,0,0.8], insertion [0.5,0,0.35] (m).
defaults:
  - normflow_relu
  - _self_
label: normflow_relu_centred
kwargs:
  input_centre: ???         # policy.kwargs.input_centre=[x,y,z]
