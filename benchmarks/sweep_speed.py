"""Training speed of one sweep run per (task, n_robots, policy): the input of the sweep wall-time estimates.

Each case is a real ``python -m algos.train`` subprocess (startup included) with
the sweep settings (``nthread=1``, ``torch_threads=1``, wandb off) for a few
PPO iterations. It records the wall time of the whole process and the median
frames/s of the iterations after the first (warm-up).

    python benchmarks/sweep_speed.py                       # the cases below, 3 iterations each
    python benchmarks/sweep_speed.py --iterations 2 --cases formation:24:icnn placing:3:fcnn

Writes ``benchmarks/results/sweep_speed.csv``.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = [f"{t}:{n}:icnn" for t in ("formation", "multi_insertion", "multi_placing") for n in (3, 6, 12, 24)]
CASES += [f"formation:12:{p}" for p in ("normflow", "fcnn", "linear")]
CASES += [f"{t}:3:{p}" for t in ("placing", "insertion") for p in ("icnn", "normflow", "fcnn")]


def one_case(task: str, n_robots: int, policy: str, iterations: int, run_dir: Path) -> dict:
    sys.path.insert(0, str(ROOT))
    from algos.loggers import read_scalars

    base = ["task=" + task, f"n_robots={n_robots}", "policy=" + policy, "nthread=1", "torch_threads=1",
            "wandb.mode=disabled", "progress=false", f"run_dir={run_dir}", "hydra.output_subdir=null"]
    t0 = time.perf_counter()
    probe = subprocess.run([sys.executable, "-m", "algos.train", *base, "total_frames=1", "checkpoint_every_frames=1"],
                           cwd=ROOT, capture_output=True, text=True)
    if probe.returncode:
        raise RuntimeError(f"{task}:{n_robots}:{policy} failed: {probe.stderr.strip().splitlines()[-1]}")
    one_iter_wall = time.perf_counter() - t0
    frames_per_iter = int(read_scalars(run_dir)["iteration"][0][0])
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "algos.train", *base, f"total_frames={iterations * frames_per_iter}",
                    f"checkpoint_every_frames={iterations * frames_per_iter}"], cwd=ROOT, check=True,
                   capture_output=True)
    wall = time.perf_counter() - t0
    fps = [v for _, v in read_scalars(run_dir)["perf/fps"][1:]]
    return {"task": task, "n_robots": n_robots, "policy": policy, "frames_per_iteration": frames_per_iter,
            "iterations": iterations, "wall_s": round(wall, 2), "startup_s": round(one_iter_wall - frames_per_iter / statistics.median(fps), 2),
            "frames_per_s": round(statistics.median(fps), 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--cases", nargs="+", default=CASES, help="task:n_robots:policy")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "sweep_speed.csv")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, case in enumerate(args.cases):
            task, n, policy = case.split(":")
            rows.append(one_case(task, int(n), policy, args.iterations, Path(tmp) / str(i)))
            print(",".join(str(v) for v in rows[-1].values()), flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
