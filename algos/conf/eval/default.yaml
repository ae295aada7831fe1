# The displacement evaluation (algos/evaluate.py): after training with evaluate=true, and the defaults of
# python -m algos.evaluate checkpoint=...
displacements: [0.0, 0.1, 0.2, 0.5]   # m, the whole team moved by d * direction
trials: 100               # episodes per displacement, the same starts for every (d, direction)
direction: [1.0, 0.0, 0.0]
directions: 1             # > 1: every d > 0 along that many horizontal directions, 360/directions degrees apart
video: true               # episode.mp4 of the first displacement
modes: [deterministic]    # and/or stochastic: act with the trained exploration noise (seeded)
