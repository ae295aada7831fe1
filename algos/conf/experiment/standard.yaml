# @package _global_
# The standard sweep (v3, issue 35, point 5): what topology and team size do to learning, on the two scalable tasks
# whose cells are certified inside the policy class (benchmarks/README.md, "Learning cells, certified inside the
# policy class"): crossing (velocity) and docking (velocity) x n_robots {9, 17} x {complete, ring, path} here, and
# n = 3 on {complete, path} by a second command (at n = 3 the ring is the complete graph); 5 seeds; each of ICNN,
# Normflow and the relative-informed FCNN at its own white-exploration std and learning rate from the search
# (+experiment=standard_search: held-out seeds 100-102 on crossing (9, ring); `python benchmarks/fairness.py
# benchmarks/results/sweeps/standard_search` prints the choices), the same budget and evaluation for every policy;
# the untrained linear law beside them (`policy=linear total_frames=1 policy.lr=0.003`: its mean law has no trainable
# parameter; linear's and normflow's lr default to the critic's, which this file ties to the policy's, so theirs is
# given on the command line).
# Runs trained on (9, ring) and (17, path) are evaluated zero-shot on sweep.yaml's 25 cells (`transfer`). The
# commands, one per policy (the values are the search's choices; benchmarks/README.md, "The standard sweep v3"):
#   S=$PWD/benchmarks/results/sweeps/standard
#   python -m algos.bench.sweep +experiment=standard policy=P policy.init_std=STD policy.lr=LR store=$S store_commit=true
#   python -m algos.bench.sweep +experiment=standard policy=P policy.init_std=STD policy.lr=LR n_robots=3 topology=complete,path store=$S store_commit=true
# and for P = icnn the floor relative to the gain, which on the search's cell is the same law (benchmarks/README.md,
# docking): policy.kwargs.strong_convexity=null policy.kwargs.strong_convexity_ratio=0.05
defaults:
  - override /task: crossing            # a group choice, so that task=<name> on the command line still wins
  - override /hydra/launcher: joblib    # n_jobs=-1: one job per core

total_frames: 300000                    # the search's budget
checkpoint_every_frames: 100000
nthread: 1                              # one MuJoCo thread per job: jobs run side by side
torch_threads: 1                        # one learner thread per job, likewise
progress: false
evaluate: true
eval:
  displacements: [0.0, 1.0]             # the consensus laws are translation invariant; the relative-informed FCNN
  directions: 4                         # reads its own position: 1 m along 4 horizontal directions shows it
  modes: [deterministic, stochastic]
  trials: 100
  video: false
algo:
  critic_lr: ${policy.lr}               # one rate for actor and critic, as the search had it
transfer:
  sources: [[9, ring], [17, path]]      # evaluated on sweep.yaml's grid: n in {3, 5, 9, 17, 33} x 5 graphs
wandb:
  mode: disabled

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/standard
  sweeper:
    params:
      task: crossing,docking
      n_robots: 9,17
      topology: complete,ring,path
      seed: range(5)
  callbacks:
    progress:
      _target_: algos.bench.sweep.SweepProgress
