"""The row schemas of the benchmark CSVs (documented in ``benchmarks/README.md``).

A **run row** is one training run (one seed); a **leaderboard row** summarises the
seeds of one ``KEY``. A user's own method is compared by writing run rows:
the :func:`required` columns, plus any of the optional ones. The metrics' columns come from the metric table
(:mod:`algos.bench.metrics`); this module adds what identifies a row and where it came from.
"""

from __future__ import annotations

import math
from pathlib import Path

from algos.bench import metrics
from algos.files import SchemaError, parse_float, read_csv
from marl_consensus import HEADS

KEY = ["task", "topology", "n_robots", "policy", "algo", "frames"]
PROVENANCE = ["experiment", "task_version", "version", "commit"]  # which sweep, task version and code made the row
DESCRIPTORS = ["decentralised"]  # yes | no: whether the policy runs one copy per robot
INTEGER = ("n_robots", "frames", "seed")
TEXT = ("task", "topology", "policy", "algo", *DESCRIPTORS, *PROVENANCE)
POLICY_ORDER = (
    "icnn_relu",
    "icnn",
    "normflow_relu",
    "normflow",
    "central_fcnn",
    "fcnn",
    "linear",
)  # how tables and figures list policies: the methods, the baselines, the untrained law
# heads without a trainable parameter (the untrained linear law): their rows stand for every budget (compare)
BUDGET_FREE = tuple(name for name, cls in HEADS.items() if not cls.trainable)


def required() -> list[str]:
    """The columns every run row has: the key, the seed and the required metrics (the return)."""
    return KEY + ["seed"] + [m.column for m in metrics.scalars() if m.required]


def optional() -> list[str]:
    """The other columns of a run row but the metric families' (``success@d``)."""
    return DESCRIPTORS + [m.column for m in metrics.scalars() if not m.required] + PROVENANCE


def policy_rank(policy: str) -> tuple:
    """Sort key of a policy name (``icnn`` or ``icnn/mappo``): :data:`POLICY_ORDER`, others after by name."""
    name = policy.split("/")[0]
    return (POLICY_ORDER.index(name) if name in POLICY_ORDER else len(POLICY_ORDER), policy)


def run_columns(rows: list[dict]) -> list[str]:
    """Column order of a run CSV holding ``rows``: the required columns, the descriptors, the other metrics in
    table order, the families' columns, the provenance."""
    seen = {c for row in rows for c in row}
    return (
        required()
        + [c for c in optional() if c in seen and c not in PROVENANCE]
        + metrics.all_displacement_columns(seen)
        + [c for c in PROVENANCE if c in seen]
    )


def parse_value(path, line: int, column: str, text: str):
    """One typed cell of a run row."""
    if column in TEXT:
        if column in required() and not text:
            raise SchemaError(f"{path}, row {line}, column {column}: empty")
        return text
    if column in INTEGER:
        value = parse_float(path, line, column, text)
        if math.isnan(value) or value != int(value) or value < 0:
            raise SchemaError(f"{path}, row {line}, column {column}: expected a non-negative integer, got {text!r}")
        return int(value)
    value = parse_float(path, line, column, text)
    if column in required() and math.isnan(value):
        raise SchemaError(f"{path}, row {line}, column {column}: empty")
    if metrics.metric(column).rate and not (math.isnan(value) or 0.0 <= value <= 1.0):
        raise SchemaError(f"{path}, row {line}, column {column}: a rate must lie in [0, 1], got {text!r}")
    return value


def read_runs(path: str | Path) -> list[dict]:
    """Typed run rows of a run CSV; :class:`SchemaError` names the file, row and column of the first bad cell."""
    raw_rows = read_csv(path, required())
    if not raw_rows:
        raise SchemaError(f"{path}: no rows")
    prefixes = [m.column for m in metrics.families()]
    for column in raw_rows[0][1]:
        prefix = next((p for p in prefixes if column.startswith(p)), None)
        if prefix:
            parse_float(path, 1, column, column[len(prefix) :])
        elif column not in required() + optional():
            raise SchemaError(
                f"{path}, row 1, column {column}: unknown column; valid: "
                f"{', '.join(required() + optional())}, {', '.join(p + '<metres>' for p in prefixes)}"
            )
    rows, seen = [], {}
    for line, raw in raw_rows:
        row = {c: parse_value(path, line, c, v) for c, v in raw.items()}
        ident = tuple(row[c] for c in KEY + ["seed"])
        if ident in seen:
            raise SchemaError(
                f"{path}, row {line}, column seed: seed {row['seed']} repeats row {seen[ident]} "
                f"for the same {', '.join(KEY)}"
            )
        seen[ident] = line
        rows.append(row)
    return rows
