"""GPU check: the trainer on ``device=cuda`` against the same run on the CPU, then frames/s on both.

    python benchmarks/gpu_check.py            # < 8 minutes on one GPU; exit 1 on any mismatch
    bash benchmarks/gpu_check.sh              # the same on a bare accelerator machine (installs carried wheels)

1. A short multi_insertion run (n=3, icnn, MAPPO, 2 iterations) on cpu and on cuda from the same seed: the
   logged metrics are finite on both, the checkpoints hold the same keys and shapes, the cuda checkpoint
   loads with ``weights_only=True`` and evaluates on the CPU. (Values are not compared: float reductions
   differ between devices, and PPO amplifies the difference.)
2. frames/s for n in {3, 17} (complete graph) on both devices, 3 iterations each, the first dropped.
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import torch

from algos.bench.timing import measure_training
from algos.config import compose_config
from algos.evaluate import evaluate_checkpoint
from algos.files import load_checkpoint as load
from algos.loggers import read_scalars
from algos.trainer import Trainer


def short_run(device: str, run_dir: str) -> tuple[dict, dict]:

    cfg = compose_config(
        [
            "task=multi_insertion",
            "policy=icnn",
            "n_robots=3",
            "num_envs=16",
            "total_frames=8000",
            f"device={device}",
            "wandb.mode=disabled",
            "progress=false",
            f"run_dir={run_dir}",
        ]
    )
    Trainer(cfg).train()
    scalars = {k: [v for _, v in rows] for k, rows in read_scalars(run_dir).items()}
    return scalars, load(Path(run_dir) / "checkpoints" / "last.pt")


def main() -> int:
    if not torch.cuda.is_available():
        print("no CUDA device visible to torch: nothing to check")
        return 1
    print(f"torch {torch.__version__}, {torch.cuda.get_device_name(0)}")
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        runs = {dev: short_run(dev, f"{tmp}/{dev}") for dev in ("cpu", "cuda")}
        for dev, (scalars, _) in runs.items():
            bad = [k for k, vs in scalars.items() if not all(math.isfinite(v) for v in vs)]
            print(
                f"{dev}: {len(scalars)} metrics, non-finite: {bad or 'none'}; last return "
                f"{scalars['train/return'][-1]:.2f}"
            )
            failures += [f"{dev}: non-finite {k}" for k in bad]
        for part in ("policy", "critic"):
            cpu, cuda = (runs[d][1][part] for d in ("cpu", "cuda"))
            shapes = {k: tuple(v.shape) for k, v in cpu.items()}, {k: tuple(v.shape) for k, v in cuda.items()}
            if shapes[0] != shapes[1]:
                failures.append(f"{part} state dicts differ between devices")
        rows = evaluate_checkpoint(Path(tmp) / "cuda" / "checkpoints" / "last.pt", [0.0], 8, f"{tmp}/eval", video=False)
        print(f"cuda checkpoint evaluated on the CPU: success {rows[0]['success_rate']:.2f}")
    print("\n| device | n | frames/s | robot-frames/s | collect s | update s |\n|---|---|---|---|---|---|")
    for n in (3, 17):
        for dev in ("cpu", "cuda"):
            r = measure_training(["task=multi_insertion", "policy=icnn", f"n_robots={n}", f"device={dev}"], 3)
            print(
                f"| {dev} | {n} | {r['frames_per_s']:.0f} | {r['robot_frames_per_s']:.0f} | {r['collect_s']:.2f} | "
                f"{r['update_s']:.2f} |",
                flush=True,
            )
    print(
        "\nFAILED: " + "; ".join(failures)
        if failures
        else "\nOK: cuda run matches the cpu run's shapes, metrics finite"
    )
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
