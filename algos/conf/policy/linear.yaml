# Linear consensus law (2): P = k/2 |y|^2; only the exploration std is learned.
name: linear
lr: ${algo.critic_lr}      # the actor's Adam rate: the critic's (not searched)
absolute_positions: false
init_std: 0.3
kwargs:
  gain: null              # k (null: the task's linear_law)
  damping: null           # D of the force law (null: the task's)
