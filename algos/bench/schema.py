"""The row schemas of the benchmark CSVs (documented in ``benchmarks/README.md``).

A **run row** is one training run (one seed); a **leaderboard row** summarises the
seeds of one ``KEY``. A user's own method is compared by writing run rows:
the ``REQUIRED`` columns, plus any of the optional ones.
"""

from __future__ import annotations

import math
from pathlib import Path

from algos.files import SchemaError, parse_float, read_csv

KEY = ["task", "topology", "n_robots", "policy", "algo", "frames"]
REQUIRED = KEY + ["seed", "return"]
FRAMES_TO = "frames_to_0.9"  # env steps until the training success first stays >= 0.9 (empty: not reached)
PROVENANCE = ["experiment", "task_version", "version", "commit"]  # which sweep, task version and code made the row
OPTIONAL = ["decentralised", "return_auc", "success_rate", FRAMES_TO, "collisions", "fps"] + PROVENANCE
SUCCESS_AT = "success@"  # prefix of success-at-displacement columns, e.g. success@0.2 (metres): the mean law
FIRST10_AT = "success10@"  # the same over the first 10 trials only (the paper's evaluation size)
STOCHASTIC_AT = "stochastic_success@"  # with the trained exploration noise
COLLISION_FREE_AT = "collision_free@"  # goal reached and no collision in the episode (the mean law)
AT_PREFIXES = (SUCCESS_AT, FIRST10_AT, STOCHASTIC_AT, COLLISION_FREE_AT)
INTEGER = ("n_robots", "frames", "seed")
TEXT = (
    "task",
    "topology",
    "policy",
    "algo",
    "decentralised",
    "experiment",
    "task_version",
    "version",
    "commit",
)  # decentralised: yes | no
RATES = ("success_rate",)
POLICY_ORDER = (
    "icnn_relu",
    "icnn",
    "normflow_relu",
    "normflow",
    "central_fcnn",
    "fcnn",
    "linear",
)  # how tables and figures list policies: the methods, the baselines, the untrained law
BUDGET_FREE = ("linear",)  # mean law without a trainable parameter: its rows stand for every budget (compare)


def policy_rank(policy: str) -> tuple:
    """Sort key of a policy name (``icnn`` or ``icnn/mappo``): :data:`POLICY_ORDER`, others after by name."""
    name = policy.split("/")[0]
    return (POLICY_ORDER.index(name) if name in POLICY_ORDER else len(POLICY_ORDER), policy)


def success_column(displacement: float, prefix: str = SUCCESS_AT) -> str:
    return f"{prefix}{displacement:g}"


def displacement_columns(columns, prefix: str = SUCCESS_AT) -> list[str]:
    """The ``<prefix>d`` columns of ``columns`` (default ``success@d``), sorted by ``d``."""
    return sorted((c for c in columns if c.startswith(prefix)), key=lambda c: float(c[len(prefix) :]))


def all_displacement_columns(columns) -> list[str]:
    """Every family's displacement columns: ``success@d``, then ``success10@d``, then ``stochastic_success@d``."""
    return [c for prefix in AT_PREFIXES for c in displacement_columns(columns, prefix)]


def ci_column(column: str, bound: str) -> str:
    """``success@0.2`` -> ``success_lo@0.2`` (``bound``: lo | hi): the leaderboard's 95% CI of a column."""
    stem, _, d = column.partition("@")
    return f"{stem}_{bound}@{d}"


def run_columns(rows: list[dict]) -> list[str]:
    """Column order of a run CSV holding ``rows``."""
    seen = {c for row in rows for c in row}
    return (
        REQUIRED
        + [c for c in OPTIONAL if c in seen and c not in PROVENANCE]
        + all_displacement_columns(seen)
        + [c for c in PROVENANCE if c in seen]
    )


def parse_value(path, line: int, column: str, text: str):
    """One typed cell of a run row."""
    if column in TEXT:
        if column in REQUIRED and not text:
            raise SchemaError(f"{path}, row {line}, column {column}: empty")
        return text
    if column in INTEGER:
        value = parse_float(path, line, column, text)
        if math.isnan(value) or value != int(value) or value < 0:
            raise SchemaError(f"{path}, row {line}, column {column}: expected a non-negative integer, got {text!r}")
        return int(value)
    value = parse_float(path, line, column, text)
    if column in REQUIRED and math.isnan(value):
        raise SchemaError(f"{path}, row {line}, column {column}: empty")
    if (column in RATES or column.startswith(AT_PREFIXES)) and not (math.isnan(value) or 0.0 <= value <= 1.0):
        raise SchemaError(f"{path}, row {line}, column {column}: a rate must lie in [0, 1], got {text!r}")
    return value


def read_runs(path: str | Path) -> list[dict]:
    """Typed run rows of a run CSV; :class:`SchemaError` names the file, row and column of the first bad cell."""
    raw_rows = read_csv(path, REQUIRED)
    if not raw_rows:
        raise SchemaError(f"{path}: no rows")
    for column in raw_rows[0][1]:
        prefix = next((p for p in AT_PREFIXES if column.startswith(p)), None)
        if prefix:
            parse_float(path, 1, column, column[len(prefix) :])
        elif column not in REQUIRED + OPTIONAL:
            raise SchemaError(
                f"{path}, row 1, column {column}: unknown column; valid: "
                f"{', '.join(REQUIRED + OPTIONAL)}, {', '.join(p + '<metres>' for p in AT_PREFIXES)}"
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
