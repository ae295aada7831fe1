"""Learning curves and displacement generalisation: icnn vs normflow vs fcnn vs linear, several seeds.

    python benchmarks/learning_curves.py --task formation --n-robots 6 --frames 200000
    python benchmarks/learning_curves.py --task multi_insertion --n-robots 3 --frames 200000
    python benchmarks/learning_curves.py --task formation --n-robots 6 --override algo.lr=3e-3   # same for all policies

Each (policy, seed) trains with the default MAPPO config (``algos/conf``), then
its final checkpoint is evaluated deterministically over ``--trials`` episodes
per displacement (the paper's Figure 4 protocol). Runs continue from their
checkpoints (an interrupted benchmark resumes; a finished run is read back), so
several invocations over disjoint ``--policies`` can share the work, and a last
one with all policies assembles the figure. Writes, under
``benchmarks/results/``: ``learning_<task>_n<N>[_<overrides>].png`` (return and
success vs env steps, mean and min-max over seeds; success per displacement)
and the matching ``.csv`` (one row per run and displacement).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
from algos.files import write_csv
POLICIES = ("icnn", "normflow", "fcnn", "linear")


def train_and_evaluate(task, n_robots, policy, seed, frames, run_dir, displacements, trials, overrides, modes):
    """Train (continuing ``run_dir``'s checkpoint if there is one), then evaluate in each of ``modes``
    ("deterministic": the mean law, the paper's protocol; "stochastic": with the trained exploration noise).
    A finished run with an evaluation of the same displacements and trials is read back, not redone."""
    from hydra import compose, initialize_config_dir

    from algos.config import CONF_DIR, register_schema
    from algos.loggers import read_scalars
    from algos.trainer import Trainer

    register_schema()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[
            f"task={task}", f"policy={policy}", f"n_robots={n_robots}", f"seed={seed}",
            f"total_frames={frames}", "wandb.mode=disabled", "progress=false", f"run_dir={run_dir}", "resume=true",
            *overrides,
        ])
    trainer = Trainer(cfg)
    fresh = trainer.iteration < trainer.iterations
    trainer.train()
    rows = [row for mode in modes for row in evaluation(Path(run_dir), mode, fresh, displacements, trials)]
    return read_scalars(run_dir), rows


def evaluation(run_dir: Path, mode: str, fresh: bool, displacements, trials) -> list[dict]:
    from algos.evaluate import evaluate_checkpoint

    out = run_dir / ("eval" if mode == "deterministic" else f"eval_{mode}")
    if not fresh and (out / "eval.csv").is_file():
        with open(out / "eval.csv", newline="") as fh:
            rows = [{k: (v if k == "mode" else float(v)) for k, v in r.items()} for r in csv.DictReader(fh)]
        if [r["displacement"] for r in rows] == list(displacements) and all(r["trials"] == trials for r in rows) \
                and all(r.get("mode") == mode for r in rows):
            return rows
    return evaluate_checkpoint(run_dir / "checkpoints" / "last.pt", displacements, trials, out, video=False,
                               modes=[mode])


def plot(curves, evals, displacements, title, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    modes = sorted({r["mode"] for per_seed in evals.values() for rows in per_seed for r in rows})
    fig, axes = plt.subplots(1, 2 + len(modes), figsize=(5 * (2 + len(modes)), 4))
    colors = dict(zip(POLICIES, ("tab:red", "tab:blue", "tab:green", "tab:gray")))
    for policy, runs in curves.items():
        for ax, key in zip(axes[:2], ("train/return", "train/success")):
            steps = np.array([s for s, _ in runs[0][key]])
            values = np.array([[v for _, v in r[key]] for r in runs])
            ax.plot(steps, values.mean(0), color=colors[policy], label=f"{policy} ({len(runs)} seeds)")
            ax.fill_between(steps, values.min(0), values.max(0), color=colors[policy], alpha=0.2)
            ax.set_xlabel("env steps")
            ax.set_ylabel(key.split("/")[1] + " (training episodes)")
            ax.grid(alpha=0.3)
    width = 0.8 / max(len(evals), 1)
    for ax, mode in zip(axes[2:], modes):
        for k, (policy, per_seed) in enumerate(evals.items()):
            rates = np.array([[r["success_rate"] for r in rows if r["mode"] == mode] for rows in per_seed])
            x = np.arange(len(displacements)) + (k - (len(evals) - 1) / 2) * width
            ax.bar(x, rates.mean(0), width, yerr=rates.std(0), color=colors[policy], label=policy, capsize=2)
        ax.set_xticks(np.arange(len(displacements)), [f"{d:g}" for d in displacements])
        ax.set_xlabel("team displacement [m]")
        ax.set_ylabel(f"success rate ({mode} policy)")
        ax.set_ylim(0, 1.05)
        ax.legend(fontsize=8)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="formation")
    parser.add_argument("--n-robots", type=int, default=6)
    parser.add_argument("--policies", nargs="+", default=list(POLICIES), choices=POLICIES)
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--frames", type=int, default=200_000)
    parser.add_argument("--displacements", nargs="+", type=float, default=[0.0, 0.1, 0.2, 0.5])
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--override", nargs="*", default=[], help="Hydra overrides applied to every run")
    parser.add_argument("--runs-dir", default=str(ROOT / "runs" / "learning_curves"))
    parser.add_argument("--name", help="results name (default: learning_<task>_n<N>[_<overrides>])")
    parser.add_argument("--stochastic", action="store_true",
                        help="also evaluate each run with its trained exploration noise (rows with mode=stochastic)")
    args = parser.parse_args()

    name = args.name or "_".join([f"learning_{args.task}_n{args.n_robots}",
                                  *(o.replace("=", "").replace(".", "-") for o in args.override)])
    results = ROOT / "benchmarks" / "results"
    results.mkdir(parents=True, exist_ok=True)
    curves, evals, table = {}, {}, []
    for seed in args.seeds:  # seeds outermost: every policy has results early
        for policy in args.policies:
            run_dir = Path(args.runs_dir) / f"{name}_{policy}_s{seed}"
            modes = ("deterministic", "stochastic") if args.stochastic else ("deterministic",)
            scalars, rows = train_and_evaluate(args.task, args.n_robots, policy, seed, args.frames, run_dir,
                                               args.displacements, args.trials, args.override, modes)
            curves.setdefault(policy, []).append(scalars)
            evals.setdefault(policy, []).append(rows)
            last = {k: scalars[k][-1][1] for k in ("train/return", "train/success")}
            for r in rows:
                table.append({"task": args.task, "n_robots": args.n_robots, "policy": policy, "seed": seed,
                              "frames": scalars["train/return"][-1][0], "final_train_return": last["train/return"],
                              "final_train_success": last["train/success"], **r})
            print(f"{policy:8s} seed {seed}: train return {last['train/return']:.2f} success {last['train/success']:.2f}; "
                  f"eval success {[r['success_rate'] for r in rows]}", flush=True)
            write_csv(results / f"{name}.csv", table, list(table[0]))
            plot(curves, evals, args.displacements,
                 f"{args.task}, n={args.n_robots}, MAPPO {' '.join(args.override) or '(default config)'}, {args.frames} env steps per run",
                 results / f"{name}.png")
    print(f"written: {results / name}.png and .csv")


if __name__ == "__main__":
    main()
