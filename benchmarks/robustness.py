"""Decentralised execution under communication delay, packet loss and switching edges.

For every policy (a trained checkpoint, or the untrained linear law of a task),
runs ``--episodes`` decentralised episodes (algos.decentralised) per channel
setting and records the success rate and the median convergence step (every
robot's error below ``--tol`` until the episode ends). Sweeps delay (steps) at
no loss, drop probability at no delay, and the edge switch probability.
Writes robustness.csv and robustness.png in the current folder, ``--out PATH`` and the PNG beside it, or with
``--publish`` the shipped benchmarks/results/robustness.csv and robustness.png.

    python benchmarks/robustness.py --checkpoints runs/*/checkpoints/last.pt \
        --linear multi_insertion insertion formation:force --shaped insertion:1:30:300 --episodes 100 --publish
"""

from __future__ import annotations

import argparse
import csv
import os
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

import pz_envs
from algos.bench.outputs import add_output_options, output_path, shown
from algos.channel import ChannelModel
from algos.config import exit_on_config_error
from algos.decentralised import DecentralisedTeam
from algos.envs import make_core
from algos.evaluate import EVAL_SEED_OFFSET, load_policy
from algos.files import write_csv
from algos.policy import Policy
from marl_consensus import make_policy

RESULTS = Path(__file__).resolve().parent / "results"
SHIPPED = RESULTS / "robustness.csv"  # and robustness.png beside it, as beside any --out


def linear_policy(spec: str, n_robots: int, topology: str, shaped: bool = False):
    """The untrained linear law of ``task`` or ``task:control`` at the task's gains, or, with ``shaped``,
    ``task:axis:k_axial:k_lateral`` -> the anisotropic law A = diag(k_lateral, ..., k_axial on axis, ...)
    (see benchmarks/shaped_quadratic.py). Returns (label, core factory, policy)."""
    task, *rest = spec.split(":")
    control = rest[0] if rest and not shaped else None
    kwargs = {"n_robots": n_robots, "topology": topology} if task not in ("placing", "insertion") else {}
    if control:
        kwargs["control"] = control

    def make(num_envs, seed):
        return pz_envs.make_batched(task, num_envs=num_envs, seed=seed, **kwargs)

    probe = make(1, 0)
    gain, damping = probe.linear_law
    label = f"{task}{'-' + control if control else ''} linear (untrained)"
    if shaped:
        axis, k_axial, k_lateral = int(rest[0]), float(rest[1]), float(rest[2])
        gain = [k_axial if k == axis else k_lateral for k in range(probe.dim)]
        label = f"{task} shaped linear (k_axial {k_axial:g}, k_lateral {k_lateral:g})"
    head = make_policy("linear", probe.layout, gain=gain, **({"damping": damping} if probe.layout.second_order else {}))
    probe.close()
    return label, make, Policy.of_law(head)


def checkpoint_policy(path: str):
    cfg, policy = load_policy(path)
    label = f"{cfg.task.name} {cfg.policy.name} n={cfg.n_robots} {cfg.topology.name} s{cfg.seed}"
    return label, (lambda num_envs, seed: make_core(cfg, num_envs, seed=seed)), policy


def settings(delays, drops, switches):
    out = [("delay", d, ChannelModel(delay=d)) for d in delays]
    out += [("drop", p, ChannelModel(drop=p)) for p in drops if p > 0]
    out += [("switch_prob", s, ChannelModel(switch_prob=s)) for s in switches if s > 0]
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoints", nargs="*", default=[])
    parser.add_argument("--linear", nargs="*", default=[], help="task or task:control for the untrained linear law")
    parser.add_argument(
        "--shaped", nargs="*", default=[], help="task:axis:k_axial:k_lateral, an anisotropic linear law"
    )
    parser.add_argument("--n-robots", type=int, default=3)
    parser.add_argument("--topology", default="complete")
    parser.add_argument("--delays", type=int, nargs="+", default=[0, 1, 2, 4, 8])
    parser.add_argument("--drops", type=float, nargs="+", default=[0.1, 0.3, 0.5, 0.8])
    parser.add_argument("--switches", type=float, nargs="+", default=[0.1, 0.3])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--tol", type=float, default=0.01)
    parser.add_argument("--seed", type=int, default=EVAL_SEED_OFFSET)
    add_output_options(parser, SHIPPED)
    parser.add_argument("--replot", action="store_true", help="only redraw the PNG from the existing output CSV")
    args = parser.parse_args()
    args.out = output_path(parser, args, SHIPPED)
    if args.replot:
        if not args.out.is_file():
            parser.error(f"--replot: no {shown(args.out)} to redraw (--publish: the shipped one)")
        with open(args.out, newline="") as fh:
            rows = [
                {**r, "value": float(r["value"]), "success_rate": float(r["success_rate"])} for r in csv.DictReader(fh)
            ]
        plot(rows, args.out.with_suffix(".png"))
        return
    if not (args.checkpoints or args.linear or args.shaped):
        parser.error("give --checkpoints, --linear and/or --shaped")
    torch.set_num_threads(1)
    policies = [linear_policy(s, args.n_robots, args.topology) for s in args.linear]
    policies += [linear_policy(s, args.n_robots, args.topology, shaped=True) for s in args.shaped]
    policies += [checkpoint_policy(p) for p in args.checkpoints]
    grid = settings(args.delays, args.drops, args.switches)
    rows = []
    with tqdm(total=len(policies) * len(grid), desc="robustness") as bar:
        for label, make, policy in policies:
            core = make(args.episodes, args.seed)
            for axis, value, channel in grid:
                result = DecentralisedTeam(core, policy, channel, seed=args.seed).run_episode(args.seed, tol=args.tol)
                conv = result.converged[~np.isnan(result.converged)]
                rows.append(
                    {
                        "policy": label,
                        "task": core.name,
                        "control": core.control,
                        "axis": axis,
                        "value": value,
                        "episodes": args.episodes,
                        "success_rate": float(result.success.mean()),
                        "converged_share": len(conv) / args.episodes,
                        "median_convergence_step": float(np.median(conv)) if len(conv) else float("nan"),
                        "collisions": float(result.collisions.mean()),
                    }
                )
                bar.update()
                bar.set_postfix_str(f"{label[:30]} {axis}={value} success={rows[-1]['success_rate']:.2f}")
            core.close()
    out = write_csv(args.out, rows, list(rows[0]))
    plot(rows, out.with_suffix(".png"))
    print(f"wrote {out} and {out.with_suffix('.png')}")


def plot(rows, path: Path):
    import matplotlib  # slow to import: only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes_names = ["delay", "drop", "switch_prob"]
    fig, axes = plt.subplots(1, 3, figsize=(14, 5.2), sharey=True)
    for ax, axis in zip(axes, axes_names):
        for label in dict.fromkeys(r["policy"] for r in rows):
            pts = [(0, r) for r in rows if r["policy"] == label and r["axis"] == "delay" and r["value"] == 0]
            pts = [(r["value"], r) for r in rows if r["policy"] == label and r["axis"] == axis] + (
                pts if axis != "delay" else []
            )
            pts.sort(key=lambda p: p[0])
            if pts:
                ax.plot([p[0] for p in pts], [p[1]["success_rate"] for p in pts], marker="o", label=label)
        ax.set_xlabel(
            {
                "delay": "message delay (control steps)",
                "drop": "drop probability",
                "switch_prob": "edge switch-off probability",
            }[axis]
        )
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("success rate")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8)
    fig.suptitle("Decentralised execution: success under channel imperfections")
    fig.tight_layout(rect=(0, 0.17, 1, 1))
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


if __name__ == "__main__":
    exit_on_config_error(main)
