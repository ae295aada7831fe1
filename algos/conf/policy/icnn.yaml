# Consensus ICNN (the paper's policy): u_i = -grad P(y_i), eq. (8), or the force law (4).
name: icnn
lr: 0.003                 # chosen by the fairness search (benchmarks/fairness.py)
absolute_positions: false
init_std: 0.3             # chosen by the fairness search (benchmarks/fairness.py)
kwargs:
  hidden_sizes: [64, 64]
  activation: softplus    # softplus | relu (the paper's)
  strong_convexity: 0.1   # the floor mu of P's quadratic term, absolute; or
  strong_convexity_ratio: null  # mu = ratio x gain (then strong_convexity: null)
  beta: 0.1
  gain: null              # initial quadratic gain k (null: the task's linear_law)
  damping: null           # initial damping D of the force law (null: the task's)
