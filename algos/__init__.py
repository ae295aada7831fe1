"""algos: TorchRL MAPPO/IPPO training, evaluation and decentralised execution."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering for evaluation videos
