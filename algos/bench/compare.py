"""``python -m algos.bench compare MY.csv``: your runs against the leaderboard, seed by seed.

``MY.csv`` holds run rows (:mod:`algos.bench.schema`). For each of your methods
(policy/algo) on a setting (task, topology, n_robots, frames) and each
leaderboard method on the same setting, the table gives both IQMs with 95 %
bootstrap CIs and the probability of improvement P(yours > theirs) with its
CI (:mod:`algos.bench.stats`), for one metric (``--metric``, default return),
and beside it the exact two-sided Mann-Whitney p-value of the same two samples
(``p_value``) and that p Holm-adjusted over the table's distinct tests (``p_holm``: the same two samples in the
other order are one test, a sample against itself is none and keeps p = 1).
A budget-free law (:data:`~algos.bench.schema.BUDGET_FREE`: the untrained linear law, whose mean law has no
trainable parameter, run with ``total_frames=1``) is compared on every budget of its (task, topology,
n_robots) where it has no rows of its own.

Rows of different task versions are not compared: a shared setting where your rows and the leaderboard's record
different ``task_version`` s is refused, in one line naming them; different ``experiment`` s (the sweep's
protocol: its evaluation, budgets, settings) are compared with a one-line warning naming them. A side that does
not record the field is not checked.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from algos.bench import stats
from algos.bench.schema import BUDGET_FREE, read_runs
from algos.files import SchemaError, write_csv

SETTING = ["task", "topology", "n_robots", "frames"]
COLUMNS = SETTING + [
    "metric",
    "method",
    "method_seeds",
    "method_iqm",
    "method_iqm_lo",
    "method_iqm_hi",
    "baseline",
    "baseline_seeds",
    "baseline_iqm",
    "baseline_iqm_lo",
    "baseline_iqm_hi",
    "p_improvement",
    "p_improvement_lo",
    "p_improvement_hi",
    "p_value",
    "p_holm",
]


def by_method(rows: list[dict], metric: str, path) -> dict[tuple, dict[str, np.ndarray]]:
    """``{setting: {policy/algo: scores over seeds}}``; a missing or empty ``metric`` is an error naming the file."""
    if rows and metric not in rows[0]:
        scores = [k for k, v in rows[0].items() if isinstance(v, float)]  # the schema types the measures as floats
        raise SchemaError(f"{path}: no column '{metric}'; its metric columns: {', '.join(scores)}")
    out: dict[tuple, dict[str, list]] = {}
    for row in rows:
        value = row.get(metric, math.nan)
        if isinstance(value, str) or math.isnan(value):
            raise SchemaError(
                f"{path}, column {metric}: no number for {row['policy']}/{row['algo']} seed {row['seed']} "
                f"on {row['task']} {row['topology']} n={row['n_robots']}"
            )
        out.setdefault(tuple(row[c] for c in SETTING), {}).setdefault(f"{row['policy']}/{row['algo']}", []).append(
            value
        )
    return {k: {m: np.asarray(v) for m, v in d.items()} for k, d in out.items()}


def lend_budget_free(table: dict, settings) -> dict:
    """``table`` with the scores of each budget-free method also at every setting of ``settings`` that differs from
    its own in ``frames`` only, where it has none (from its largest budget when it has several)."""
    out = {s: dict(table.get(s, {})) for s in {*table, *settings}}
    for own in sorted(table, key=lambda s: -s[-1]):
        for method, scores in table[own].items():
            if method.split("/")[0] in BUDGET_FREE:
                for setting in out:
                    if setting[:-1] == own[:-1]:
                        out[setting].setdefault(method, scores)
    return out


PROTOCOL = ("task_version", "experiment")  # provenance that must agree (refused) or should (warned)


def recorded(rows: list[dict]) -> dict[tuple, dict[str, set]]:
    """``{setting: {field: values}}`` of the :data:`PROTOCOL` fields that ``rows`` record."""
    out: dict[tuple, dict[str, set]] = {}
    for row in rows:
        fields = out.setdefault(tuple(row[c] for c in SETTING), {})
        for field in PROTOCOL:
            if row.get(field):
                fields.setdefault(field, set()).add(str(row[field]))
    return out


def check_protocol(mine, ours: dict, theirs: dict, shared: list[tuple]) -> None:
    """Refuse shared settings of different task versions, warn about different experiments (one line each)."""
    differ: dict[str, list[str]] = {}
    for setting in shared:
        for field in PROTOCOL:
            a, b = ours.get(setting, {}).get(field), theirs.get(setting, {}).get(field)
            if a and b and a != b:
                where = " ".join(str(v) for v in setting)
                differ.setdefault(field, []).append(
                    f"{where}: yours {', '.join(sorted(a))}, theirs {', '.join(sorted(b))}"
                )
    if "task_version" in differ:
        raise SchemaError(
            f"{mine}: different task versions from the leaderboard's (task_version on {'; '.join(differ['task_version'])}): "
            f"not comparable; rerun at the leaderboard's version or pass a leaderboard of the same version"
        )
    if "experiment" in differ:
        print(
            f"warning: your rows and the leaderboard's come from different experiments, so their protocols may differ "
            f"(experiment on {'; '.join(differ['experiment'])})"
        )


def compare(mine: str | Path, leaderboards: list[str | Path], metric: str = "return") -> list[dict]:
    """Comparison rows of every (your method, leaderboard method) pair on a shared setting."""
    my_rows = read_runs(mine)
    ours = by_method(my_rows, metric, mine)
    theirs: dict[tuple, dict[str, np.ndarray]] = {}
    their_protocol: dict[tuple, dict[str, set]] = {}
    for path in leaderboards:
        rows = read_runs(path)
        for setting, methods in by_method(rows, metric, path).items():
            theirs.setdefault(setting, {}).update(methods)
        for setting, fields in recorded(rows).items():
            for field, values in fields.items():
                their_protocol.setdefault(setting, {}).setdefault(field, set()).update(values)
    theirs = lend_budget_free(theirs, ours)
    theirs = {s: m for s, m in theirs.items() if m}
    shared = [s for s in ours if s in theirs]
    if not shared:

        def show(keys) -> str:
            return "; ".join(" ".join(str(v) for v in k) for k in sorted(keys, key=str)) or "none"

        raise SchemaError(
            f"{mine}: no setting ({', '.join(SETTING)}) in common with the leaderboard; "
            f"yours: {show(ours)}; leaderboard: {show(theirs)}"
        )
    check_protocol(mine, recorded(my_rows), their_protocol, shared)
    out, tests = [], []  # a test: the setting and the two (method, scores) samples, in either order
    for setting in sorted(shared, key=str):
        for method, x in sorted(ours[setting].items()):
            for baseline, y in sorted(theirs[setting].items()):
                row = dict(
                    zip(SETTING, setting),
                    metric=metric,
                    method=method,
                    method_seeds=x.size,
                    baseline=baseline,
                    baseline_seeds=y.size,
                    p_improvement=float(stats.probability_of_improvement(x, y)),
                )
                for who, scores in (("method", x), ("baseline", y)):
                    lo, hi = stats.bootstrap_ci(scores)
                    row.update({f"{who}_iqm": float(stats.iqm(scores)), f"{who}_iqm_lo": lo, f"{who}_iqm_hi": hi})
                row["p_improvement_lo"], row["p_improvement_hi"] = stats.improvement_ci(x, y)
                row["p_value"] = stats.rank_test(x, y)
                out.append(row)
                tests.append((setting, frozenset({(method, tuple(x)), (baseline, tuple(y))})))
    family = {test: row["p_value"] for test, row in zip(tests, out) if len(test[1]) == 2}
    adjusted = dict(zip(family, stats.holm(list(family.values()))))
    for test, row in zip(tests, out):
        row["p_holm"] = float(adjusted.get(test, 1.0))
    return out


def interval(row: dict, prefix: str) -> str:
    """marl-eval's cell style: ``value [lo, hi]``."""
    return f"{row[prefix]:.3g} [{row[prefix + '_lo']:.3g}, {row[prefix + '_hi']:.3g}]"


def table(rows: list[dict]) -> str:
    """The comparison as an aligned text table."""
    head = [
        "setting",
        "method",
        "IQM [95% CI]",
        "baseline",
        "IQM [95% CI]",
        "P(method > baseline) [95% CI]",
        "Mann-Whitney p (Holm)",
    ]
    body = [
        [
            f"{r['task']} {r['topology']} n={r['n_robots']} frames={r['frames']}",
            f"{r['method']} ({r['method_seeds']} seeds)",
            interval(r, "method_iqm"),
            f"{r['baseline']} ({r['baseline_seeds']} seeds)",
            interval(r, "baseline_iqm"),
            interval(r, "p_improvement"),
            f"{r['p_value']:.2g} ({r['p_holm']:.2g})",
        ]
        for r in rows
    ]
    widths = [max(len(line[i]) for line in [head] + body) for i in range(len(head))]
    return "\n".join("  ".join(cell.ljust(w) for cell, w in zip(line, widths)).rstrip() for line in [head] + body)


def run_compare(mine: str | Path, leaderboards: list[str | Path], metric: str, out: str | Path | None) -> Path:
    """Print the table for ``metric`` and write it to ``out`` (default ``<MY>_compare.csv`` beside ``MY.csv``)."""
    rows = compare(mine, leaderboards, metric)
    print(f"{metric}, {stats.RESAMPLES} bootstrap resamples over seeds")
    print(table(rows))
    path = write_csv(out or Path(mine).with_name(f"{Path(mine).stem}_compare.csv"), rows, COLUMNS)
    print(f"written: {path}")
    return path
