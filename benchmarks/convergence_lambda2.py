"""Convergence time against the graph's algebraic connectivity lambda_2: the classic consensus result, on our tasks.

For the first-order linear law u = -k L x^ the disagreement decays as exp(-k lambda_2 t), so the time to
converge should fall as 1 / lambda_2 - until the actuators saturate. For each (n, topology) cell this runs
``--episodes`` seeded episodes of the untrained linear law (and of each ``--checkpoints`` policy, transferred
to the cell as ``python -m algos.bench transfer`` does; a network that does not fit the graph is skipped)
and records the convergence step (the first step after which every robot's error stays below ``--tol``; the
share of episodes that converge), with lambda_2 of the cell's graph.

    python benchmarks/convergence_lambda2.py                       # formation, velocity control, linear law
    python benchmarks/convergence_lambda2.py --checkpoints runs/<run>/checkpoints/last.pt --publish
    python benchmarks/convergence_lambda2.py --task multi_insertion --checkpoints <run>/checkpoints/last.pt \
        --out benchmarks/results/convergence_lambda2_multi_insertion.csv \
        --figure benchmarks/figures/convergence_lambda2_multi_insertion.png

Writes the CSV and the figure of the CSV's name: ``convergence_lambda2.csv`` and ``.png`` in the current folder,
``--out PATH`` and ``--figure PATH``, or with ``--publish`` the shipped
``benchmarks/results/convergence_lambda2.csv`` and ``benchmarks/figures/convergence_lambda2.png``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf
from tqdm import tqdm

import pz_envs
from algos import files
from algos.bench.outputs import add_output_options, output_path
from algos.bench.transfer import cell_config
from algos.config import label_of
from algos.envs import make_core
from algos.evaluate import core_policy
from pz_envs.controllers import linear_consensus
from pz_envs.rollout import rollout

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "benchmarks" / "results" / "convergence_lambda2.csv"
FIGURES = ROOT / "benchmarks" / "figures"  # the figure of the CSV's name: convergence_lambda2.png


def convergence(core, act, tol: float) -> np.ndarray:
    """Per episode, the first step after which every error stays below ``tol`` (NaN: not by the end)."""
    return rollout(core, act, seed=0, tol=tol).converged


def learned_act(state, cfg, n: int, topology: str, episodes: int):
    """(core, act) of a checkpoint's mean law moved to (n, topology), or None when its network does not fit."""
    cell = cell_config(cfg, n, topology)
    core = make_core(cell, episodes, seed=0)
    policy = core_policy(cell, core, core.graph.neighbor_table()[0])
    try:
        policy.load_state_dict(state["policy"])
    except RuntimeError:
        core.close()
        return None
    policy.eval()
    return core, lambda obs: policy.act(torch.from_numpy(obs)).numpy()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="formation")
    parser.add_argument("--control", default=None, help="the task's control mode (default: the task's first)")
    parser.add_argument("--n", type=int, nargs="+", default=[3, 5, 9, 17, 33])
    parser.add_argument("--topologies", nargs="+", default=["complete", "ring", "star", "path", "random"])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--tol", type=float, default=0.05, help="convergence: every error below tol (m)")
    parser.add_argument("--checkpoints", type=Path, nargs="*", default=[])
    add_output_options(parser, SHIPPED, figure=FIGURES / f"{SHIPPED.stem}.png")
    args = parser.parse_args()
    args.out = output_path(parser, args, SHIPPED)
    figure = output_path(parser, args, FIGURES / f"{args.out.stem}.png", "figure")
    states = [(p, files.load_checkpoint(p)) for p in args.checkpoints]
    rows = []
    cells = [(n, t) for t in args.topologies for n in args.n]
    for n, topology in tqdm(cells, desc="cells", unit="cell"):
        core = pz_envs.make_batched(
            args.task, num_envs=args.episodes, n_robots=n, topology=topology, control=args.control, seed=0
        )
        gain, damping = core.linear_law
        laws = [("linear (untrained)", core, lambda obs, c=core: linear_consensus(obs, c.layout, gain, damping))]
        for path, state in states:
            cfg = OmegaConf.create(state["config"])
            found = learned_act(state, cfg, n, topology, args.episodes)
            if found is not None:
                laws.append((f"{label_of(cfg.policy)} ({path.parent.parent.name})", *found))
        for label, law_core, act in laws:
            steps = convergence(law_core, act, args.tol)
            done = steps[~np.isnan(steps)]
            rows.append(
                {
                    "task": args.task,
                    "control": core.control,
                    "law": label,
                    "n_robots": n,
                    "topology": topology,
                    "lambda_2": core.graph.algebraic_connectivity(),
                    "episodes": args.episodes,
                    "converged": float(len(done) / args.episodes),
                    "median_step": float(np.median(done)) if len(done) else float("nan"),
                    "median_s": float(np.median(done)) * law_core.control_period if len(done) else float("nan"),
                }
            )
            if law_core is not core:
                law_core.close()
        core.close()
        files.write_csv(args.out, rows, list(rows[0]))
    plot(rows, figure)
    print(f"written: {args.out}, {figure}")


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib  # slow to import: only when the figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    laws = list(dict.fromkeys(r["law"] for r in rows))
    fig, axes = plt.subplots(1, len(laws), figsize=(5 * len(laws), 4), squeeze=False, sharey=True)
    for ax, law in zip(axes[0], laws):
        for topology in dict.fromkeys(r["topology"] for r in rows):
            pts = [r for r in rows if r["law"] == law and r["topology"] == topology and r["converged"] > 0]
            ax.plot([r["lambda_2"] for r in pts], [r["median_s"] for r in pts], "o-", label=topology)
            for r in pts:
                ax.annotate(str(r["n_robots"]), (r["lambda_2"], r["median_s"]), fontsize=7)
        lam = np.array(sorted({r["lambda_2"] for r in rows}))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("algebraic connectivity lambda_2 (labels: n)")
        ax.set_title(law, fontsize=9)
        ax.grid(alpha=0.3)
        if len(lam):
            ref = [r for r in rows if r["law"] == law and r["converged"] > 0]
            if ref:
                c = np.median([r["median_s"] * r["lambda_2"] for r in ref])
                ax.plot(lam, c / lam, "k:", label="~ 1 / lambda_2")
    axes[0][0].set_ylabel("median convergence time [s] (converged episodes)")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
