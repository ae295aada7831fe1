# @package _global_
# The hard section (the standard sweep's version 2, issue 14, named `standard` until the certified sweep replaced
# it; its rows ran as `+experiment=standard` at bd26511): what topology and team size do to learning, on the
# fixture tasks, most of whose cells no law of the policy class solves (benchmarks/README.md, "The hard section").
# multi_insertion (v2: each peg in its own lane) and multi_placing (v2) x n_robots {3, 9} x topology
# {complete, ring, star} x {icnn, fcnn (relative-informed), normflow} x seeds {0, 1, 2}, one protocol for every
# policy: gSDE exploration on the consensus error with round 4's settings (init_std 0.02, sde_std 0.6, entropy
# bonus 0.01; chosen on ICNN runs, benchmarks/TRAINING.md - not searched per policy), each policy's own lr (its
# YAML), the same budget. The plan (benchmarks/README.md, "The standard sweep's plan": at n = 3 the ring is the
# complete graph, so n = 3 runs on complete and star):
#   S=$PWD/benchmarks/results/sweeps/hard
#   python -m algos.bench.sweep +experiment=hard n_robots=3 topology=complete,star store=$S store_commit=true
#   python -m algos.bench.sweep +experiment=hard n_robots=9 task=multi_insertion store=$S store_commit=true
#   python -m algos.bench.sweep +experiment=hard n_robots=9 task=multi_placing store=$S store_commit=true
# and each of them again with `policy=linear total_frames=1`: the untrained linear law, one iteration (its mean law
# has no trainable parameter). Runs trained at (n=3, complete) and (n=9, ring) are then evaluated zero-shot on
# n in {3, 5, 9, 17, 33} x 5 graphs (`transfer`, sweep.yaml's grid).
defaults:
  - override /task: multi_insertion    # a group choice, so that task=<name> on the command line still wins
  - override /exploration: gsde
  - override /hydra/launcher: joblib   # n_jobs=-1: one job per core

total_frames: 600000
checkpoint_every_frames: 100000
policy:
  init_std: 0.02
exploration:
  sde_std: 0.6
algo:
  entropy_coeff: 0.01
nthread: 1                      # one MuJoCo thread per job: jobs run side by side
torch_threads: 1                # one learner thread per job, likewise
progress: false
evaluate: true
eval:
  displacements: [0.0, 1.0]     # the consensus laws are translation invariant; the relative-informed FCNN reads
  directions: 4                 # its own position: 1 m along 4 horizontal directions shows it
  modes: [deterministic, stochastic]
  trials: 100
  video: false
transfer:
  sources: [[3, complete], [9, ring]]   # evaluated on sweep.yaml's grid: n in {3, 5, 9, 17, 33} x 5 graphs
wandb:
  mode: disabled

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/hard
  sweeper:
    params:
      task: multi_insertion,multi_placing
      n_robots: 3,9
      topology: complete,ring,star
      policy: icnn,fcnn,normflow
      seed: 0,1,2
  callbacks:
    progress:
      _target_: algos.bench.sweep.SweepProgress
