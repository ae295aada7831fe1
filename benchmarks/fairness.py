"""The fairness protocol's choice: each policy's initial exploration std and learning rate from its search runs.

Reads the runs of a search (``+experiment=fairness``, ``paper_search``, ``standard_search``: a sweep folder or its
results store), and for every policy (``--per-task``: every policy and task) picks the (init_std, lr) with the
highest deterministic success at d = 0 averaged over the tasks and seeds, ties broken by the sample efficiency
``return_auc`` (each task's divided by its best), and says whether the choice is interior to the grid or on its
edge (a knob at the smallest or largest value searched: extend the grid there), and whether any setting
succeeded (if none did, the choice rests on return alone). Writes ``fairness.csv`` (one row per run, the chosen ones marked) in the
current folder, ``--out PATH``, or with ``--publish`` the shipped ``benchmarks/results/fairness.csv``, and prints
the table; ``--apply`` writes the choices into ``algos/conf/policy/<label>.yaml`` (``init_std`` and ``lr``), the
one place they live.

    python benchmarks/fairness.py benchmarks/results/sweeps/fairness --publish
    python benchmarks/fairness.py benchmarks/results/sweeps/fairness --apply --publish
"""

from __future__ import annotations

import argparse
import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from algos.bench.aggregate import finished_runs, run_config, run_row
from algos.bench.outputs import add_output_options, output_path
from algos.config import CONF_DIR, upgrade
from algos.files import write_csv

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "fairness.csv"


def search_rows(root: Path) -> list[dict]:
    """One row per finished search run: task, policy label, init_std, lr, seed, success@0, return_auc, fps."""
    rows = []
    for run_dir in finished_runs(root):
        cfg, _ = run_config(run_dir)
        row = run_row(run_dir)
        rows.append(
            {
                "task": row["task"],
                "policy": row["policy"],
                "init_std": float(cfg["policy"]["init_std"]),
                "lr": float(upgrade(cfg)["policy"]["lr"]),  # the actor's rate (a stored run's of either layout)
                "seed": row["seed"],
                "frames": row["frames"],
                "success@0": row.get("success@0", float("nan")),
                "return_auc": row["return_auc"],
                "fps": row["fps"],
                "commit": row["commit"],
            }
        )
    return rows


@dataclass(frozen=True)
class Choice:
    """A policy's chosen setting, with what a reader must know about it."""

    init_std: float
    lr: float
    success: float  # its mean success@0 over the tasks and seeds it ran on
    runs: int  # how many runs that mean is over
    edges: tuple[str, ...]  # the knobs whose chosen value is the smallest or largest its grid has ("init_std max")
    by_return: bool  # no setting of the policy succeeded: chosen by return_auc alone

    def note(self) -> str:
        parts = [f"init_std {self.init_std:g}, lr {self.lr:g}, success@0 {self.success:.2f} over {self.runs} runs"]
        parts.append("on the grid's edge: " + ", ".join(self.edges) if self.edges else "interior")
        if self.by_return:
            parts.append("no setting succeeded: chosen by return_auc")
        return "; ".join(parts)


def runs_per_task(runs: dict) -> dict[str, int]:
    """How many runs (keys ``(task, seed)``) a setting has on each task."""
    return {t: sum(1 for task, _ in runs if task == t) for t in {task for task, _ in runs}}


def choose(rows: list[dict], per_task: bool = False) -> dict:
    """policy (or (policy, task) with ``per_task``) -> :class:`Choice`: the (init_std, lr) with the highest mean
    success@0 over the tasks and seeds, then the highest mean return_auc (each task's over its best). A candidate
    ran on every (task, seed) that any setting of the policy ran on: a setting with fewer runs is not compared."""
    best_auc = defaultdict(lambda: -np.inf)
    for r in rows:
        best_auc[r["task"]] = max(best_auc[r["task"]], r["return_auc"])
    groups: dict = defaultdict(lambda: defaultdict(dict))
    for r in rows:
        key = (r["policy"], r["task"]) if per_task else r["policy"]
        score = (r["success@0"], r["return_auc"] / abs(best_auc[r["task"]] or 1.0))
        groups[key][(r["init_std"], r["lr"])][(r["task"], r["seed"])] = score
    chosen = {}
    for key, settings in groups.items():
        most = defaultdict(int)
        for runs in settings.values():
            for t, count in runs_per_task(runs).items():
                most[t] = max(most[t], count)
        complete = {k: v for k, v in settings.items() if runs_per_task(v) == most}
        if not complete:
            continue
        mean = {k: tuple(np.mean([score[i] for score in v.values()]) for i in (0, 1)) for k, v in complete.items()}
        best = max(mean, key=lambda k: mean[k])
        edges = tuple(
            f"{name} {'min' if value == min(grid) else 'max'}"
            for name, value, grid in zip(("init_std", "lr"), best, zip(*settings))
            if value in (min(grid), max(grid))
        )
        by_return = max(m[0] for m in mean.values()) == 0
        chosen[key] = Choice(best[0], best[1], mean[best][0], len(complete[best]), edges, by_return)
    return chosen


def apply(policy: str, init_std: float, lr: float) -> Path:
    """Set ``init_std`` and ``lr`` in the policy's YAML (added after ``name``/``label`` when absent)."""
    path = CONF_DIR / "policy" / f"{policy}.yaml"
    text = path.read_text()
    for key, value in (("init_std", f"{init_std:g}"), ("lr", f"{lr:g}")):
        line = f"{key + ': ' + value:<26}# chosen by the fairness search (benchmarks/fairness.py)"
        if re.search(rf"^{key}:", text, flags=re.M):
            text = re.sub(rf"^{key}:.*$", line, text, count=1, flags=re.M)
        else:
            text = re.sub(r"^(label|name):.*$", lambda m: m.group(0) + "\n" + line, text, count=1, flags=re.M)
    path.write_text(text)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path, help="the fairness sweep folder or its results store")
    parser.add_argument("--apply", action="store_true", help="write the choices into algos/conf/policy/*.yaml")
    parser.add_argument("--per-task", action="store_true", help="a choice per policy and task (not with --apply)")
    add_output_options(parser, OUT)
    args = parser.parse_args()
    args.out = output_path(parser, args, OUT)
    if args.apply and args.per_task:
        parser.error("--apply writes one setting per policy; --per-task choices go on the command line")
    rows = search_rows(args.root)
    chosen = choose(rows, args.per_task)
    for r in rows:
        choice = chosen.get((r["policy"], r["task"]) if args.per_task else r["policy"])
        r["chosen"] = "yes" if choice and (choice.init_std, choice.lr) == (r["init_std"], r["lr"]) else ""
    rows.sort(key=lambda r: (r["policy"], r["task"], r["init_std"], r["lr"], r["seed"]))
    write_csv(args.out, rows, list(rows[0]))
    tasks = sorted({r["task"] for r in rows})
    print("| policy | init_std | lr | " + " | ".join(f"{t} success@0 / return_auc" for t in tasks) + " | chosen |")
    print("|---" * (4 + len(tasks)) + "|")
    by = defaultdict(list)
    for r in rows:
        by[(r["policy"], r["init_std"], r["lr"], r["task"])].append(r)
    for policy, std, lr in sorted({(r["policy"], r["init_std"], r["lr"]) for r in rows}):
        cells = []
        for t in tasks:
            runs = by.get((policy, std, lr, t))
            mean = (np.mean([r["success@0"] for r in runs]), np.mean([r["return_auc"] for r in runs])) if runs else None
            seeds = f" ({len(runs)} seeds)" if runs and len(runs) > 1 else ""
            cells.append(f"{mean[0]:.2f} / {mean[1]:.1f}{seeds}" if runs else "-")
        marks = [
            f"**{key[1] if args.per_task else 'yes'}**"
            for key, c in chosen.items()
            if (key[0] if args.per_task else key) == policy and (c.init_std, c.lr) == (std, lr)
        ]
        print(f"| {policy} | {std:g} | {lr:g} | " + " | ".join(cells) + f" | {', '.join(marks)} |")
    print(f"written: {args.out}")
    for key, choice in sorted(chosen.items()):
        name = " on ".join(key) if args.per_task else key
        written = f" -> {apply(key, choice.init_std, choice.lr)}" if args.apply else ""
        print(f"{name}: {choice.note()}{written}")


if __name__ == "__main__":
    main()
