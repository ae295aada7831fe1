# Decentralised execution (algos/execute.py): the defaults of python -m algos.execute checkpoint=...
delay: 0                  # steps a message takes over the channel
drop: 0.0                 # probability that a message is lost
switch_prob: 0.0          # probability that an edge is down, redrawn every switch_every steps (time-varying graph)
switch_every: 10
episodes: 10              # simulations stepped together, one episode each
displacement: [0.0, 0.0, 0.0]   # m, the whole team moved before the episode
tol: 0.01                 # convergence: every robot's error below tol (m) until the episode ends
export: false             # export the numpy-only controller first (ICNN, linear) and let it drive the robots
video: true               # episode.mp4 of the first simulation
