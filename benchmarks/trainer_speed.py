"""End-to-end MAPPO training speed: the native batched TorchRL face vs PettingZooWrapper + Collector.

Same task, policy, PPO settings and frames per iteration on both paths; runs
are interleaved (native, pettingzoo, native, ...) because the machine is noisy,
the first iteration of each run is dropped (warm-up), and medians are quoted.

    python benchmarks/trainer_speed.py                      # formation, n=3, icnn
    python benchmarks/trainer_speed.py --task multi_insertion --policy icnn --repeats 3

Writes ``benchmarks/results/trainer_speed.csv`` and prints a Markdown table.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def one_run(task, policy, n_robots, backend, num_envs, iterations, run_dir):
    from hydra import compose, initialize_config_dir

    from algos.config import CONF_DIR, register_schema
    from algos.loggers import read_scalars
    from algos.trainer import Trainer

    register_schema()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[
            f"task={task}", f"policy={policy}", f"n_robots={n_robots}", f"backend={backend}",
            f"num_envs={num_envs}", "wandb.mode=disabled", "progress=false", f"run_dir={run_dir}",
        ])
    trainer = Trainer(cfg)
    trainer.iterations = iterations
    trainer.train()
    s = read_scalars(run_dir)
    rows = list(zip(*(s[k] for k in ("time/collect_s", "time/update_s"))))[1:]  # drop the warm-up iteration
    collect = sum(c for (_, c), _ in rows)
    update = sum(u for _, (_, u) in rows)
    frames = trainer.frames_per_batch * len(rows)
    return {"fps": frames / (collect + update), "collect_share": collect / (collect + update),
            "env_steps_per_s_collect": frames / collect, "frames_per_iteration": trainer.frames_per_batch}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="formation")
    parser.add_argument("--policy", default="icnn")
    parser.add_argument("--n-robots", type=int, default=3)
    parser.add_argument("--num-envs", type=int, default=16, help="simulations (native) = episodes per iteration (both)")
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "trainer_speed.csv"))
    args = parser.parse_args()

    results = {"native": [], "pettingzoo": []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            for backend in results:
                res = one_run(args.task, args.policy, args.n_robots, backend, args.num_envs, args.iterations,
                              Path(tmp) / f"{backend}{r}")
                results[backend].append(res)
                print(f"repeat {r} {backend:10s} {res['fps']:8.0f} frames/s  collect share {res['collect_share']:.2f}",
                      flush=True)

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    summary = {}
    with open(out, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["task", "policy", "n_robots", "backend", "repeat", "frames_per_s", "collect_share",
                         "collect_env_steps_per_s", "frames_per_iteration"])
        for backend, runs in results.items():
            for r, res in enumerate(runs):
                writer.writerow([args.task, args.policy, args.n_robots, backend, r, f"{res['fps']:.1f}",
                                 f"{res['collect_share']:.3f}", f"{res['env_steps_per_s_collect']:.1f}",
                                 res["frames_per_iteration"]])
            summary[backend] = {k: statistics.median(x[k] for x in runs) for k in ("fps", "collect_share",
                                                                                    "env_steps_per_s_collect")}
    nat, pz = summary["native"], summary["pettingzoo"]
    print(f"\n{args.task}, n={args.n_robots}, policy={args.policy}, MAPPO, {args.num_envs} episodes per iteration, "
          f"medians of {args.repeats} interleaved runs")
    print("| path | training frames/s | collect share (env + actor) | learner share | collection env-steps/s |")
    print("|---|---|---|---|---|")
    for name, s in (("native batched EnvBase", nat), ("PettingZooWrapper + Collector", pz)):
        print(f"| {name} | {s['fps']:.0f} | {s['collect_share']:.0%} | {1 - s['collect_share']:.0%} | "
              f"{s['env_steps_per_s_collect']:.0f} |")
    print(f"speed-up: {nat['fps'] / pz['fps']:.1f}x end to end, {nat['env_steps_per_s_collect'] / pz['env_steps_per_s_collect']:.1f}x in collection")
    print(f"written: {out}")


if __name__ == "__main__":
    main()
