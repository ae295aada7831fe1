"""The fairness protocol's choice: each policy's initial exploration std and learning rate from its search runs.

Reads the runs of ``+experiment=fairness`` (a sweep folder or its results store), and for every policy picks
the (init_std, lr) with the highest deterministic success at d = 0 averaged over the tasks, ties broken by
the sample efficiency ``return_auc`` (each task's divided by its best, averaged over the tasks). Every policy
gets the same grid, seeds and budget. Writes ``fairness.csv`` (one row per run, the chosen ones marked) in the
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


def choose(rows: list[dict]) -> dict[str, tuple[float, float]]:
    """policy -> (init_std, lr) by mean success@0 over the tasks, then mean normalised return_auc."""
    best_auc = defaultdict(lambda: -np.inf)
    for r in rows:
        best_auc[r["task"]] = max(best_auc[r["task"]], r["return_auc"])
    scores: dict[str, dict[tuple, list]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        scores[r["policy"]][(r["init_std"], r["lr"])].append((r["success@0"], r["return_auc"] / best_auc[r["task"]]))
    tasks = {r["task"] for r in rows}
    chosen = {}
    for policy, settings in scores.items():
        complete = {k: v for k, v in settings.items() if len(v) == len(tasks)}  # a setting run on every task
        if complete:
            chosen[policy] = max(
                complete, key=lambda k: (np.mean([s for s, _ in complete[k]]), np.mean([a for _, a in complete[k]]))
            )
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
    add_output_options(parser, OUT)
    args = parser.parse_args()
    args.out = output_path(parser, args, OUT)
    rows = search_rows(args.root)
    chosen = choose(rows)
    for r in rows:
        r["chosen"] = "yes" if chosen.get(r["policy"]) == (r["init_std"], r["lr"]) else ""
    rows.sort(key=lambda r: (r["policy"], r["task"], r["init_std"], r["lr"]))
    write_csv(args.out, rows, list(rows[0]))
    tasks = sorted({r["task"] for r in rows})
    print("| policy | init_std | lr | " + " | ".join(f"{t} success@0 / return_auc" for t in tasks) + " | chosen |")
    print("|---" * (4 + len(tasks)) + "|")
    by = {(r["policy"], r["init_std"], r["lr"], r["task"]): r for r in rows}
    for policy, std, lr in sorted({(r["policy"], r["init_std"], r["lr"]) for r in rows}):
        cells = [
            f"{by[(policy, std, lr, t)]['success@0']:.2f} / {by[(policy, std, lr, t)]['return_auc']:.1f}"
            if (policy, std, lr, t) in by
            else "-"
            for t in tasks
        ]
        mark = "**yes**" if chosen.get(policy) == (std, lr) else ""
        print(f"| {policy} | {std:g} | {lr:g} | " + " | ".join(cells) + f" | {mark} |")
    print(f"written: {args.out}")
    for policy, (std, lr) in sorted(chosen.items()):
        print(f"{policy}: init_std {std:g}, lr {lr:g}" + (f" -> {apply(policy, std, lr)}" if args.apply else ""))


if __name__ == "__main__":
    main()
