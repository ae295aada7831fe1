task:
  name: docking
  episode_length: null
  control: null
  kwargs: {}
  entry_point: null
  module: null
policy:
  name: normflow
  label: null
  absolute_positions: true
  init_std: 0.03
  lr: 0.0003
  kwargs:
    n_flows: 1
    hidden: 16
    gain: null
    damping: null
exploration:
  name: white
  sde_std: null
  sde_learn: null
algo:
  name: mappo
  critic_lr: 0.0003
  gamma: 0.99
  lmbda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 0.0
  critic_coeff: 0.5
  epochs: 4
  minibatch_size: 1024
  max_grad_norm: 1.0
  critic_hidden:
  - 64
  - 64
  normalize_critic: true
topology:
  name: ring
  kwargs: {}
  adjacency: null
eval:
  displacements:
  - 0.0
  - 1.0
  trials: 100
  direction:
  - 1.0
  - 0.0
  - 0.0
  directions: 4
  video: false
  modes:
  - deterministic
  - stochastic
n_robots: 17
seed: 4
num_envs: 32
total_frames: 300000
checkpoint_every_frames: 100000
resume: false
run_dir: /work/wt_v3/multirun/standard/docking_normflow_mappo_n17_ring_s4
device: cpu
backend: native
nthread: 1
torch_threads: 1
progress: false
evaluate: true
wandb:
  mode: disabled
  project: invariant-consensus-marl
store: /work/main/benchmarks/results/sweeps/standard
store_commit: true
transfer:
  sources:
  - - 9
    - ring
  - - 17
    - path
  n_robots:
  - 3
  - 5
  - 9
  - 17
  - 33
  topologies:
  - complete
  - ring
  - star
  - path
  - random
  trials: 100
