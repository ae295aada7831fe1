# @package _global_
# The paper comparison's search, v2 (issue 31, points 2-4; benchmarks/README.md, "The paper comparison's search,
# v2: the plan"): for each of the paper's three policies, its two knobs - the white exploration's initial std (a
# fraction of the action half-range) x the learning rate (actor and critic) - on a 3 x 3 grid centred on its
# earlier choice, which sat on the earlier grid's edge (lr 3e-3 for all; init_std 1.0 for central_fcnn), on three
# held-out seeds (100-102: no paper run uses them), both paper tasks, at 30 % of the paper budget (300,000 env
# steps), then the deterministic success over 100 episodes at d = 0. A store of its own: the earlier search's
# configs are of a layout the current code no longer composes (benchmarks/README.md, "Fairness protocol").
#   S=$PWD/benchmarks/results/sweeps/paper_search
#   python -m algos.bench.sweep +experiment=paper_search store=$S store_commit=true            # icnn_relu, normflow_relu
#   python -m algos.bench.sweep +experiment=paper_search policy=central_fcnn policy.init_std=0.3,1.0,3.0 store=$S store_commit=true
# Normflow's input unit and origin (point 2), searched coordinate-wise at normflow_relu's chosen (init_std, lr):
#   python -m algos.bench.sweep +experiment=paper_search task=placing policy=normflow_relu_centred,normflow_relu_dm \
#     "policy.kwargs.input_centre=[0,0,0.8]" policy.init_std=<chosen> policy.lr=<chosen> store=$S store_commit=true
#   (insertion: "policy.kwargs.input_centre=[0.5,0,0.35]"; the centres are each task's nominal team position x^)
# Placing's reward length scale (point 4), at each policy's chosen setting, the paper's 1 m against our 0.1 m:
#   python -m algos.bench.sweep +experiment=paper_search task=placing policy=<p> policy.init_std=<c> policy.lr=<c> \
#     +task.kwargs.length_scale=1.0 store=$S store_commit=true
#   python benchmarks/fairness.py $S --per-task      # the choice per policy and task, and whether it is interior
defaults:
  - override /hydra/launcher: joblib   # n_jobs=-1: one job per core

n_robots: 3
total_frames: 300000
checkpoint_every_frames: 100000
nthread: 1
torch_threads: 1
progress: false
evaluate: true
eval:
  displacements: [0.0]
  trials: 100
  video: false
wandb:
  mode: disabled
algo:
  critic_lr: ${policy.lr}       # the searched rate is the critic's too (one rate for both, as the earlier search had it)

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/paper_search
    subdir: ${task.name}_${policy_label:${policy.name},${policy.label}}_std${policy.init_std}_lr${policy.lr}_s${seed}
  sweeper:
    params:
      task: placing,insertion
      policy: icnn_relu,normflow_relu
      policy.init_std: 0.1,0.3,1.0
      policy.lr: 1e-3,3e-3,1e-2
      seed: 100,101,102
  callbacks:
    progress:
      _target_: algos.bench.sweep.SweepProgress
