"""Training speed of one config, measured from the trainer's own per-iteration time split.

Used by the speed benchmarks (``benchmarks/trainer_speed.py``, ``benchmarks/gpu_check.py``) and by
:mod:`benchmarks.sweep_plan`'s frames/s table: ``measure_training(["task=formation", "n_robots=9"], 3)``.
"""

from __future__ import annotations

import statistics
import tempfile

from algos.config import compose_config
from algos.loggers import read_scalars
from algos.trainer import Trainer, peak_rss_mb


def rates(frames_per_batch: int, n_agents: int, collect: list[float], update: list[float]) -> dict:
    """frames/s, robot-frames/s and the mean time split of timed iterations (their collect and update seconds)."""
    frames = frames_per_batch * len(collect)
    wall = sum(collect) + sum(update)
    return {
        "frames_per_s": frames / wall,
        "robot_frames_per_s": frames * n_agents / wall,
        "collect_s": statistics.mean(collect),
        "update_s": statistics.mean(update),
        "frames_per_iteration": frames_per_batch,
        "n_agents": n_agents,
        "peak_rss_mb": peak_rss_mb(),
    }


def measure_training(overrides: list[str], iterations: int) -> dict:
    """Train ``iterations`` PPO iterations of ``overrides``; the first (warm-up) is dropped from the rates."""
    if iterations < 2:
        raise ValueError(f"need >= 2 iterations (the first is warm-up), got {iterations}")
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(compose_config([*overrides, "wandb.mode=disabled", "progress=false", f"run_dir={tmp}"]))
        trainer.iterations = iterations
        trainer.train()
        s = read_scalars(tmp)
    collect = [v for _, v in s["time/collect_s"]][1:]
    update = [v for _, v in s["time/update_s"]][1:]
    return rates(trainer.frames_per_batch, trainer.env_info.n_agents, collect, update)
