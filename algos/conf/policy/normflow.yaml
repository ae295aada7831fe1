# Consensus Normflow baseline (Yin et al., 2022): RealNVP on absolute positions.
name: normflow
lr: ${algo.critic_lr}      # the actor's Adam rate: the critic's (not searched)
absolute_positions: true
init_std: 0.3
kwargs:
  n_flows: 1
  hidden: 16
  gain: null              # K (null: the task's linear gain)
  damping: null           # D (null: the task's linear damping)
