"""How far does shaping alone go? The linear law with an anisotropic quadratic potential.

P(y) = 1/2 y^T A y with A = diag(k_axial on the approach axis, k_lateral across it):
a large k_lateral / k_axial aligns the robots across the insertion (placing)
axis before they close in along it - the "align first" that the scripted
controllers do, expressed as a consensus law. The ICNN policy's learned
quadratic term (A = mu I + F F^T) contains every such law, so this is a floor
for what training can reach with the quadratic part alone, and a check that the
tasks are solvable within the policy class. 100 seeded episodes per row;
writes shaped_quadratic.csv in the current folder, ``--out PATH``, or with ``--publish`` the shipped
benchmarks/results/shaped_quadratic.csv (``--scaling``: shaped_quadratic_scaling.csv the same way).

    python benchmarks/shaped_quadratic.py [--episodes 100] --publish
    python benchmarks/shaped_quadratic.py --scaling --publish   # the fixture tasks at n in {3, 5, 9, 17} x 3 graphs
    python benchmarks/shaped_quadratic.py --scaling --starts grid    # both on the shared grid of starts
    python benchmarks/shaped_quadratic.py --scaling --starts lanes --publish  # both with each item in its own lane

``--scaling`` runs the same laws on ``multi_insertion`` and ``multi_placing`` over team sizes and graphs and
reports, beside the team's success (every item in, no collision), the per-item success: the share of items
inside their slots at the end that never touched anything they must not (the fixture outside their channel,
another item). Each task starts as it is built (multi_insertion v2: in lanes; multi_placing: on the shared grid)
unless ``--starts grid|lanes`` says otherwise (``lanes``: each item started in front of its own slot, so no two
paths cross). Rows go to shaped_quadratic_scaling.csv (``--publish``: benchmarks/results/) with their task version
and starts, as cells finish; a rerun computes only the cells not in that file yet at the tasks' current versions.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

import pz_envs
from algos.bench.outputs import add_output_options, output_path
from algos.files import format_cell, read_csv, write_csv
from marl_consensus import make_policy
from pz_envs.fixtures import STARTS
from pz_envs.rollout import rollout

RESULTS = Path(__file__).resolve().parent / "results"
SHIPPED = RESULTS / "shaped_quadratic.csv"

# task, keywords, approach axis (insertion / placing direction)
TASKS = [
    ("multi_insertion", {"n_robots": 3, "topology": "complete"}, 0),
    ("insertion", {}, 1),
    ("multi_placing", {"n_robots": 3, "topology": "complete"}, 2),
    ("placing", {}, 2),
]
# (axial, lateral) multiples of the task's gain
RATIOS = [(1, 1), (1 / 3, 1), (0.1, 1), (1 / 3, 3), (1, 10), (1 / 3, 10)]
SCALING_TASKS = [("multi_insertion", 0), ("multi_placing", 2)]
SCALING_N = (3, 5, 9, 17)
SCALING_TOPOLOGIES = ("complete", "ring", "star")
SCALING_CSV = RESULTS / "shaped_quadratic_scaling.csv"  # the shipped rows of --scaling
SCALING_KEY = ["task", "task_version", "starts", "n_robots", "topology", "k_axial", "k_lateral", "episodes", "seed"]
SCALING_COLUMNS = SCALING_KEY + ["success_rate", "item_success", "collided"]


def shaped_law(core, axis: int, axial: float, lateral: float):
    """The linear law with A = diag(axial k on ``axis``, lateral k across it), k the task's gain."""
    k, damping = core.linear_law
    gains = np.full(core.dim, lateral * k)
    gains[axis] = axial * k
    law_kwargs = {"gain": gains.tolist()} | ({"damping": damping} if core.layout.second_order else {})
    return make_policy("linear", core.layout, **law_kwargs)


def episode(core, head, seed: int, per_item: bool = False):
    """One batch of seeded episodes under ``head``: (team success, collided, per-item success or None)."""
    touched = np.zeros((core.num_envs, core.n_robots - 1), dtype=bool)

    def act(obs):
        with torch.no_grad():
            return head(torch.from_numpy(obs)).numpy()

    def touch(_) -> None:  # the items that touched anything, ever in the episode
        touched[...] |= core.colliding_items(core.positions())

    info = rollout(core, act, seed, each_step=touch if per_item else None).info
    item = None
    if per_item:
        along, lat = core.fixture_frame(core.positions())
        placed = core.in_channel(lat) & (along < -core.config["success_depth"])
        item = float((placed & ~touched).mean())
    return float(info["success"].mean()), float(info["collided"].mean()), item


def scaling(args, out: Path) -> None:
    """Every (task, n, graph, law) cell of ``--scaling``; resumable: cells already in ``out`` at the task's current
    version are kept, rows of an older task version are dropped (rerun)."""
    version = {task: pz_envs.task_version(task) for task, _ in SCALING_TASKS}
    rows = [r for _, r in read_csv(out, SCALING_KEY)] if out.is_file() else []
    rows = [r for r in rows if int(r["task_version"]) == version.get(r["task"])]
    have = {tuple(str(r[k]) for k in SCALING_KEY) for r in rows}
    probe = {task: pz_envs.make_batched(task, num_envs=1) for task, _ in SCALING_TASKS}
    starts = {task: args.starts or core.config["starts"] for task, core in probe.items()}
    gain = {task: core.linear_law[0] for task, core in probe.items()}
    for core in probe.values():
        core.close()
    cells = [(t, a, n, g, r) for t, a in SCALING_TASKS for n in SCALING_N for g in SCALING_TOPOLOGIES for r in RATIOS]
    for task, axis, n, topology, (axial, lateral) in tqdm(cells, desc="task x n x graph x law"):
        row = {
            "task": task,
            "task_version": version[task],
            "n_robots": n,
            "topology": topology,
            "starts": starts[task],
            "k_axial": axial * gain[task],
            "k_lateral": lateral * gain[task],
            "episodes": args.episodes,
            "seed": args.seed,
        }
        if tuple(str(format_cell(row[k])) for k in SCALING_KEY) in have:
            continue
        core = pz_envs.make_batched(
            task, num_envs=args.episodes, n_robots=n, topology=topology, seed=args.seed, starts=starts[task]
        )
        success, collided, item = episode(core, shaped_law(core, axis, axial, lateral), args.seed, per_item=True)
        rows.append(row | {"success_rate": success, "item_success": item, "collided": collided})
        core.close()
        write_csv(out, rows, SCALING_COLUMNS)  # as cells finish: an interrupted run continues
    print(f"wrote {out}")
    print(
        "| task | version | starts | n | graph | best law (k_axial, k_lateral) | team success | item success | "
        "linear law |\n|---|---|---|---|---|---|---|---|---|"
    )
    for task, _ in SCALING_TASKS:
        for starts in STARTS:
            for n in SCALING_N:
                for topology in SCALING_TOPOLOGIES:
                    key = (task, str(version[task]), starts, str(n), topology)
                    cell = [r for r in rows if tuple(str(r[k]) for k in SCALING_KEY[:5]) == key]
                    if not cell:
                        continue
                    best = max(cell, key=lambda r: (float(r["success_rate"]), float(r["item_success"])))
                    linear = next(r for r in cell if float(r["k_axial"]) == float(r["k_lateral"]))
                    print(
                        f"| {task} | {version[task]} | {starts} | {n} | {topology} | "
                        f"({float(best['k_axial']):.3g}, {float(best['k_lateral']):.3g}) | "
                        f"{float(best['success_rate']):.2f} | {float(best['item_success']):.2f} | "
                        f"{float(linear['success_rate']):.2f} |"
                    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    add_output_options(parser, SHIPPED)
    parser.add_argument(
        "--scaling", action="store_true", help=f"the fixture tasks over team sizes and graphs, to {SCALING_CSV.name}"
    )
    parser.add_argument(
        "--starts",
        choices=STARTS,
        default=None,
        help="with --scaling: the fixture tasks' starts (default: each task's own)",
    )
    args = parser.parse_args()
    out = output_path(parser, args, SCALING_CSV if args.scaling else SHIPPED)
    if args.scaling:
        return scaling(args, out)
    rows = []
    for task, kwargs, axis in TASKS:
        core = pz_envs.make_batched(task, num_envs=args.episodes, seed=args.seed, **kwargs)
        k = core.linear_law[0]
        for axial, lateral in RATIOS:
            success, collided, _ = episode(core, shaped_law(core, axis, axial, lateral), args.seed)
            rows.append(
                {
                    "task": task,
                    "n_robots": core.n_robots,
                    "control": core.control,
                    "k": k,
                    "k_axial": axial * k,
                    "k_lateral": lateral * k,
                    "episodes": args.episodes,
                    "success_rate": success,
                    "collided": collided,
                }
            )
            r = rows[-1]
            print(
                f"{task:>16} k_axial {r['k_axial']:7.2f} k_lateral {r['k_lateral']:7.2f}: "
                f"success {r['success_rate']:.2f} collided {r['collided']:.2f}",
                flush=True,
            )
        core.close()
    print(f"wrote {write_csv(out, rows, list(rows[0]))}")


if __name__ == "__main__":
    main()
