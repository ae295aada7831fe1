"""algos: TorchRL MAPPO/IPPO training, evaluation and decentralised execution."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering for evaluation videos
# Idle OpenMP threads sleep instead of spinning (read once, when torch loads its OpenMP runtime): on busy cores
# the PPO update's spinning threads slowed the quick start twelvefold (benchmarks/TRAINING.md, the update's threads).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
