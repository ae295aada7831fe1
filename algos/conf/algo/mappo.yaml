# MAPPO: shared actor, centralised critic on the global state (one value per robot).
name: mappo
critic_lr: 3.0e-3         # the critic's Adam rate (the actor's: policy.lr)
gamma: 0.99
lmbda: 0.95
clip_epsilon: 0.2
entropy_coeff: 0.0
critic_coeff: 0.5
epochs: 4
minibatch_size: 1024      # env steps per minibatch (each with all robots)
max_grad_norm: 1.0
critic_hidden: [64, 64]
normalize_critic: true    # critic input standardised (running mean/std); output offset set from the first batch
