# The ICNN as the paper describes it (issue 31's ablation): ReLU ICNN plus a FIXED scalar quadratic term for
# strong convexity (A = k I, k the task's linear gain: the same starting law as icnn_relu) and a FIXED damping
# (the task's); only the ICNN part learns. icnn_relu adds both of our extras: a learned full A and a learned D.
defaults:
  - icnn_relu
  - _self_
label: icnn_relu_paper
kwargs:
  learn_quadratic: false
  learn_damping: false
