"""Training speed of one sweep run per (task, n_robots, policy): the input of the sweep wall-time estimates.

Each case is a real ``python -m algos.train`` subprocess (startup included) with
the sweep settings (``nthread=1``, ``torch_threads=1``, wandb off, 32
simulations) for a few PPO iterations. It records the wall time of the whole
process, its overhead (wall time minus the iterations' collect and update time:
imports, env and model construction, plots) and the median frames/s of the
iterations after the first (warm-up; with one iteration, that one) and their
median collection time.

    python benchmarks/sweep_speed.py --publish             # the cases below, 2 iterations each
    python benchmarks/sweep_speed.py --iterations 2 --cases formation:24:icnn placing:3:fcnn --publish

Writes ``sweep_speed.csv`` in the current folder, ``--out PATH``, or with ``--publish`` the shipped
``benchmarks/results/sweep_speed.csv``: a case measured again replaces its row in that file, the others stay.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pz_envs
from algos.bench.outputs import add_output_options, output_path
from algos.files import read_csv, write_csv
from algos.loggers import read_scalars

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "benchmarks" / "results" / "sweep_speed.csv"
NUM_ENVS = 32  # the trainer's default: one iteration is one episode of 32 simulations
# the runs of the two sweeps: standard (fixture tasks at n = 3, 9) and paper (the Franka tasks, its policies)
CASES = [
    f"{t}:{n}:{p}"
    for t in ("multi_insertion", "multi_placing")
    for n in (3, 9)
    for p in ("icnn", "fcnn", "normflow", "linear")
]
CASES += [f"{t}:3:{p}" for t in ("placing", "insertion") for p in ("icnn_relu", "normflow_relu", "central_fcnn")]
KEY = ("task", "n_robots", "policy")


def one_case(task: str, n_robots: int, policy: str, iterations: int, run_dir: Path) -> dict:
    core = pz_envs.make_batched(task, num_envs=1, n_robots=n_robots)
    frames = iterations * NUM_ENVS * core.episode_length
    core.close()
    cmd = [
        sys.executable,
        "-m",
        "algos.train",
        "task=" + task,
        f"n_robots={n_robots}",
        "policy=" + policy,
        "nthread=1",
        "torch_threads=1",
        "wandb.mode=disabled",
        "progress=false",
        f"run_dir={run_dir}",
        "hydra.output_subdir=null",
        f"num_envs={NUM_ENVS}",
        f"total_frames={frames}",
        f"checkpoint_every_frames={frames}",
    ]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if out.returncode:
        raise RuntimeError(f"{task}:{n_robots}:{policy} failed: {out.stderr.strip().splitlines()[-1]}")
    scalars = read_scalars(run_dir)
    fps = [v for _, v in scalars["perf/fps"]]
    collect = [v for _, v in scalars["time/collect_s"]]
    busy = sum(collect) + sum(v for _, v in scalars["time/update_s"])
    return {
        "task": task,
        "n_robots": n_robots,
        "policy": policy,
        "frames_per_iteration": scalars["iteration"][0][0],
        "iterations": len(fps),
        "wall_s": round(wall, 2),
        "overhead_s": round(wall - busy, 2),
        "frames_per_s": round(statistics.median(fps[1:] or fps), 1),
        "collect_s": round(statistics.median(collect[1:] or collect), 3),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=2)
    parser.add_argument("--cases", nargs="+", default=CASES, help="task:n_robots:policy")
    add_output_options(parser, SHIPPED)
    args = parser.parse_args()
    args.out = output_path(parser, args, SHIPPED)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    kept = [r for _, r in read_csv(args.out, list(KEY))] if args.out.is_file() else []  # other cases' rows stay
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, case in enumerate(args.cases):
            task, n, policy = case.split(":")
            try:
                rows.append(one_case(task, int(n), policy, args.iterations, Path(tmp) / str(i)))
            except RuntimeError as err:
                print(f"skipped: {err}", flush=True)
                continue
            print(",".join(str(v) for v in rows[-1].values()), flush=True)
            measured = {tuple(str(r[k]) for k in KEY) for r in rows}
            others = [r for r in kept if tuple(r[k] for k in KEY) not in measured]
            write_csv(args.out, others + rows, list(rows[0]))  # after every case: a killed run keeps its rows
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
