"""The timing helpers every speed benchmark shares.

:func:`call_seconds` and :func:`interleaved_seconds` time plain callables (``benchmarks/icnn_speed.py``,
``controller_latency.py``, ``speed.py``); :func:`measure_training` times one training config from the
trainer's own per-iteration time split (``benchmarks/trainer_speed.py``, ``gpu_check.py``):
``measure_training(["task=formation", "n_robots=9"], 3)``.
"""

from __future__ import annotations

import statistics
import tempfile
import time

from algos.config import compose_config
from algos.loggers import read_scalars
from algos.trainer import Trainer, peak_rss_mb


def call_seconds(fn, repeats: int, warmup: int = 0) -> list[float]:
    """Wall seconds of ``repeats`` calls of ``fn()`` (after ``warmup`` untimed ones)."""
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return samples


def interleaved_seconds(runners: dict, rounds: int) -> dict[str, list[float]]:
    """Wall seconds per round of each of ``runners`` (name -> callable), alternating every round after one
    warm-up call each, so that a noisy machine slows them alike."""
    for run in runners.values():
        run()
    times: dict[str, list[float]] = {name: [] for name in runners}
    for _ in range(rounds):
        for name, run in runners.items():
            times[name] += call_seconds(run, 1)
    return times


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
