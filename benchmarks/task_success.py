"""Success rates of the reference controllers on the scalable tasks.

    python benchmarks/task_success.py --episodes 100 --seed 0
    python benchmarks/task_success.py --displacement 5 -3 2   # the team moved by d
    python benchmarks/task_success.py --grid --publish       # every (task, n, topology) cell of the learning sweep

``--grid`` runs the fixture tasks over n in {3, 5, 9, 17, 33} x {complete, ring, star, path, random}
and writes ``task_success_grid.csv`` in the current folder, ``--out PATH``, or with ``--publish`` the shipped
``benchmarks/results/task_success_grid.csv``, with each cell's verdict under the earlier rule (the
scripted controller >= 0.9 and the untrained linear law <= 0.3); the current rule certifies inside the
policy class (``benchmarks/certify.py``, benchmarks/RULES.md), and these rows are the fixture tasks' reference
rows. Rows are written as cells finish, and a rerun skips the cells already in that file.

For every (task, control, n, topology) runs ``--episodes`` seeded episodes in
one batch under (a) the untrained linear consensus law with the task's
``linear_law`` and (b) the hand-written scripted controller (fixture tasks),
and prints a Markdown table: success (goal reached at the last step and no
collision in the episode), goal reached regardless of collisions, and the
share of episodes with a collision.
"""

from __future__ import annotations

import argparse
import pathlib

from tqdm import tqdm

import pz_envs
from algos.bench.outputs import add_output_options, output_path, shown
from algos.files import read_csv, write_csv
from pz_envs.controllers import linear_consensus
from pz_envs.rollout import rollout

ROOT = pathlib.Path(__file__).resolve().parents[1]
GRID_CSV = ROOT / "benchmarks" / "results" / "task_success_grid.csv"
GRID_TASKS = (("multi_insertion", "force"), ("multi_placing", "velocity"))
GRID_N = (3, 5, 9, 17, 33)
GRID_TOPOLOGIES = ("complete", "ring", "star", "path", "random")
POSSIBLE, MATTERS = 0.9, 0.3  # scripted >= POSSIBLE and linear <= MATTERS: a learning benchmark

CASES = [
    ("multi_insertion", "force", 3, "complete"),
    ("multi_insertion", "force", 5, "ring"),
    ("multi_insertion", "force", 9, "ring"),
    ("multi_placing", "velocity", 3, "complete"),
    ("multi_placing", "velocity", 5, "ring"),
    ("multi_placing", "velocity", 9, "ring"),
    ("formation", "velocity", 3, "complete"),
    ("formation", "force", 3, "complete"),
    ("formation", "velocity", 8, "ring"),
    ("formation", "force", 8, "ring"),
]


def run(task, control, n, topology, controller, episodes, seed, displacement=(0.0, 0.0, 0.0)):
    core = pz_envs.make_batched(task, num_envs=episodes, n_robots=n, topology=topology, control=control, seed=seed)
    gain, damping = core.linear_law

    def act(obs):
        return (
            core.scripted_actions() if controller == "scripted" else linear_consensus(obs, core.layout, gain, damping)
        )

    episode = rollout(core, act, seed, {"displacement": list(displacement)[: core.dim]})
    return episode.info["success"].mean(), episode.reached.mean(), episode.info["collided"].mean()


def grid(episodes: int, seed: int, out: pathlib.Path) -> None:
    """Both reference controllers on every cell; a row per (cell, controller), the verdict per cell."""
    done = (
        [cells for _, cells in read_csv(out, ["task", "n_robots", "topology", "controller"])] if out.is_file() else []
    )
    version = {task: pz_envs.task_version(task) for task, _ in GRID_TASKS}
    for r in done:
        r["task_version"] = int(r.get("task_version") or 1)  # rows written before the column: version 1
    done = [r for r in done if r["task_version"] == version.get(r["task"])]  # a task's older version: rerun
    have = {(r["task"], int(r["n_robots"]), r["topology"], r["controller"]) for r in done}
    cells = [(t, c, n, g) for t, c in GRID_TASKS for n in GRID_N for g in GRID_TOPOLOGIES]
    rows = list(done)
    bar = tqdm(total=2 * len(cells), initial=len(have), desc="cells x controllers")
    for task, control, n, topology in cells:
        for controller in ("scripted", "linear"):
            if (task, n, topology, controller) in have:
                continue
            s, r, c = run(task, control, n, topology, controller, episodes, seed)
            rows.append(
                {
                    "task": task,
                    "task_version": version[task],
                    "control": control,
                    "n_robots": n,
                    "topology": topology,
                    "controller": controller,
                    "episodes": episodes,
                    "seed": seed,
                    "success": float(s),
                    "reached": float(r),
                    "collided": float(c),
                }
            )
            write_csv(out, rows, list(rows[-1]))
            bar.update()
    bar.close()
    by_cell: dict[tuple, dict] = {}
    for r in rows:
        by_cell.setdefault((r["task"], int(r["n_robots"]), r["topology"]), {})[r["controller"]] = float(r["success"])
    print("| task | n | topology | scripted | linear | learning benchmark? |\n|---|---|---|---|---|---|")
    for (task, n, topology), s in sorted(by_cell.items()):
        ok = s.get("scripted", 0) >= POSSIBLE and s.get("linear", 1) <= MATTERS
        why = "yes" if ok else ("no: scripted < 0.9" if s.get("scripted", 0) < POSSIBLE else "no: linear > 0.3")
        print(
            f"| {task} | {n} | {topology} | {s.get('scripted', float('nan')):.2f} | {s.get('linear', float('nan')):.2f} | {why} |"
        )
    print(f"written: {shown(out)}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--displacement", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("DX", "DY", "DZ"))
    parser.add_argument("--grid", action="store_true", help="every cell of the learning sweep, to a CSV")
    add_output_options(parser, GRID_CSV)  # --grid's CSV; the table without --grid is printed only
    args = parser.parse_args(argv)
    if args.grid:
        return grid(args.episodes, args.seed, output_path(parser, args, GRID_CSV))
    print("| task | control | n | topology | controller | success | goal reached | collided |")
    print("|---|---|---|---|---|---|---|---|")
    for task, control, n, topology in CASES:
        controllers = ["linear"] + (["scripted"] if hasattr(pz_envs.make_batched(task), "scripted_actions") else [])
        for controller in controllers:
            s, r, c = run(task, control, n, topology, controller, args.episodes, args.seed, args.displacement)
            print(f"| {task} | {control} | {n} | {topology} | {controller} | {s:.0%} | {r:.0%} | {c:.0%} |", flush=True)


if __name__ == "__main__":
    main()
