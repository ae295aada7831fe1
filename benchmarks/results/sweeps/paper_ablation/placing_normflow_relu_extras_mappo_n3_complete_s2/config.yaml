task:
  name: placing
  episode_length: null
  control: null
  kwargs: {}
  entry_point: null
  module: null
policy:
  name: normflow
  label: normflow_relu_extras
  absolute_positions: true
  init_std: 0.3
  lr: 0.003
  kwargs:
    n_flows: 1
    hidden: 16
    gain: null
    damping: null
    activation: relu
    learn_gain: true
    learn_damping: true
exploration:
  name: white
  sde_std: null
  sde_learn: null
algo:
  name: mappo
  lr: 0.003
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
  name: complete
  kwargs: {}
  adjacency: null
eval:
  displacements:
  - 0.0
  - 0.1
  - 0.2
  - 0.5
  - 1.0
  trials: 100
  direction:
  - 1.0
  - 0.0
  - 0.0
  directions: 8
  video: false
  modes:
  - deterministic
  - stochastic
n_robots: 3
seed: 2
num_envs: 32
total_frames: 1000000
checkpoint_every_frames: 100000
resume: false
run_dir: /work/wt_abl/multirun/paper/placing_normflow_relu_extras_mappo_n3_complete_s2
device: cpu
backend: native
nthread: 1
torch_threads: 1
progress: false
evaluate: true
wandb:
  mode: disabled
  project: invariant-consensus-marl
store: /work/main/benchmarks/results/sweeps/paper_ablation
store_commit: true
transfer:
  sources: []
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
