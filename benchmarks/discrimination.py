"""Does a sweep separate its methods? Per trained cell, the pairs of policies whose mean laws differ.

For every setting (task, topology, n_robots, frames) of a shipped leaderboard's runs and every pair of its
policies, P(A > B) on the mean law's success at d = 0 (``success@0``) with its 95% bootstrap CI
(:func:`algos.bench.compare.compare`, over seeds). A cell *separates* when at least one pair's CI lies clear of
1/2; a cell where every policy's mean success is 0 ranks nobody. The untrained linear law counts as a policy (it
is compared on every budget: :data:`algos.bench.schema.BUDGET_FREE`), so a learned law that beats it separates
its cell; a setting with one method (the linear law's own one-iteration budget) is no trained cell. "At 0" reads
the IQM over seeds. Prints a Markdown table, one row per cell, and the two shares the standard sweep is judged by
(benchmarks/README.md, "The standard sweep"): cells that separate (target >= 70%), cells with every policy at 0
(target none).

    python benchmarks/discrimination.py standard [--metric success@0] [--dir DIR]
    python benchmarks/discrimination.py standard --per-seed     # each trained policy's runs, seed by seed

``--per-seed`` lists instead, per trained cell and policy, the metric of every seed and the same at 1 m
(``success@1``, the mean over the displacement's directions): the rows behind an IQM.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

from algos.bench.compare import SETTING, compare
from algos.bench.schema import BUDGET_FREE, read_runs

LEADERBOARD = Path(__file__).resolve().parents[1] / "benchmarks" / "leaderboard"


def cells(runs: Path, metric: str) -> dict[tuple, dict]:
    """``{setting: {"separated": [(a, b, P, lo, hi)], "means": {policy: IQM}}}`` of ``runs``: each unordered pair
    once, the pair listed as (the better, the worse) where its CI is clear of 1/2."""
    out: dict[tuple, dict] = defaultdict(lambda: {"separated": [], "means": {}})
    for r in compare(runs, [runs], metric):
        setting = tuple(r[k] for k in SETTING)
        cell = out[setting]
        cell["means"][r["method"]], cell["means"][r["baseline"]] = r["method_iqm"], r["baseline_iqm"]
        if r["method"] < r["baseline"] and (r["p_improvement_lo"] > 0.5 or r["p_improvement_hi"] < 0.5):
            better = r["p_improvement_lo"] > 0.5
            a, b = (r["method"], r["baseline"]) if better else (r["baseline"], r["method"])
            p, lo, hi = (r["p_improvement"], r["p_improvement_lo"], r["p_improvement_hi"])
            cell["separated"].append((a, b, *((p, lo, hi) if better else (1 - p, 1 - hi, 1 - lo))))
    return dict(out)


def per_seed(runs: Path, metric: str) -> list[str]:
    """Markdown rows ``| task | graph | n | frames | policy | metric per seed | at 1 m per seed |`` of the learned
    policies' runs (a policy trained in the cell: the untrained law's one-iteration budget is no trained cell)."""
    shifted = metric[:-1] + "1" if metric.endswith("@0") else None
    seeds: dict[tuple, dict[int, dict]] = defaultdict(dict)
    for r in read_runs(runs):
        seeds[(*(r[k] for k in SETTING), f"{r['policy']}/{r['algo']}")][int(r["seed"])] = r
    trained = {key[:-1] for key in seeds if key[-1].split("/")[0] not in BUDGET_FREE}
    lines = [
        f"| task | graph | n | frames | policy | {metric} per seed | {shifted or '-'} per seed |",
        "|---|---|---|---|---|---|---|",
    ]
    for key in sorted(k for k in seeds if k[:-1] in trained):
        by_seed = seeds[key]

        def row(column):
            return ", ".join(f"{float(by_seed[s][column]):.2f}" for s in sorted(by_seed)) if column else "-"

        lines.append(
            "| " + " | ".join(str(v) for v in key) + f" | {row(metric)} (seeds {sorted(by_seed)}) | {row(shifted)} |"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("name", help="a shipped leaderboard's stem, e.g. standard (reads <name>_runs.csv)")
    parser.add_argument("--metric", default="success@0", help="a run metric (default: the mean law's success at d = 0)")
    parser.add_argument("--dir", type=Path, default=LEADERBOARD, help="where <name>_runs.csv is")
    parser.add_argument("--per-seed", action="store_true", help="each trained policy's runs seed by seed, no pairs")
    args = parser.parse_args()
    runs = args.dir / f"{args.name}_runs.csv"
    if not runs.is_file():
        parser.error(f"no runs CSV {runs}; aggregate the store first (python -m algos.bench aggregate ...)")
    if args.per_seed:
        print("\n".join(per_seed(runs, args.metric)))
        return
    table = {s: c for s, c in cells(runs, args.metric).items() if len(c["means"]) >= 2}  # a trained cell
    print(f"| task | graph | n | frames | {args.metric} IQM per policy | pairs clear of 1/2: P(A > B) [95% CI] |")
    print("|---|---|---|---|---|---|")
    for setting, c in sorted(table.items(), key=lambda kv: tuple(str(v) for v in kv[0])):
        means = ", ".join(f"{p} {m:.2f}" for p, m in sorted(c["means"].items()))
        pairs = "; ".join(f"{a} > {b} {p:.2f} [{lo:.2f}, {hi:.2f}]" for a, b, p, lo, hi in c["separated"]) or "none"
        print("| " + " | ".join(str(v) for v in setting) + f" | {means} | {pairs} |")
    separated = sum(bool(c["separated"]) for c in table.values())
    zero = sum(all(m == 0 for m in c["means"].values()) for c in table.values())
    print(
        f"\n{separated} of {len(table)} cells separate at least one pair ({separated / len(table):.0%}); "
        f"{zero} have every policy at 0."
    )


if __name__ == "__main__":
    main()
