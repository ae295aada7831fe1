"""``python -m algos.bench aggregate RUN_DIR``: finished runs -> a run CSV and a leaderboard CSV.

Every folder below ``RUN_DIR`` with a ``done.json`` is one run. Its row holds the key (task, topology, n_robots,
policy, algo, frames trained), the seed, whether the policy is decentralised, every metric of the metric table
(:mod:`algos.bench.metrics`: the final return, success rate and collisions of the training episodes, the sample
efficiency ``return_auc``, frames to 0.9, the median frames/s, the success at each evaluated displacement of
``eval/eval.csv``, ...) and the version and commit of ``done.json``. Runs without ``done.json`` are unfinished and
left out.

The leaderboard has one row per key: the number of seeds and each metric's summaries over them (IQM and mean of
the return with 95 % bootstrap CIs, :mod:`algos.bench.stats`; the IQM of ``return_auc``; the mean success rate
and success at each displacement with their CIs; mean collisions; median frames/s), and the versions and commits
that produced the seeds.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from algos import files
from algos.bench import metrics, stats
from algos.bench.identity import DONE
from algos.bench.metrics import all_displacement_columns, ci_column
from algos.bench.schema import DESCRIPTORS, KEY, PROVENANCE, run_columns
from algos.config import policy_label, safe_name
from algos.files import MissingColumns, SchemaError, parse_float, read_csv, write_csv
from marl_consensus import HEADS

SCALARS = Path("csv") / "scalars"
EVAL = Path("eval") / "eval.csv"
LEADERBOARD = (
    Path(__file__).parent / "leaderboard"
)  # the shipped leaderboard (package data; benchmarks/leaderboard links here)


def read_metric(path: Path) -> list[tuple[int, float]]:
    """``step,value`` rows of a TorchRL CSV-logger file."""
    if not path.is_file():
        raise SchemaError(f"{path}: no such file")
    out = []
    for line, text in enumerate(path.read_text().splitlines(), start=1):
        if not text or (line == 1 and text == "step,value"):  # the header (files written before it had none)
            continue
        cells = text.split(",")
        if len(cells) != 2:
            raise SchemaError(f"{path}, row {line}: expected 2 fields step,value, got {len(cells)}")
        out.append((int(parse_float(path, line, "step", cells[0])), parse_float(path, line, "value", cells[1])))
    if not out:
        raise SchemaError(f"{path}: no rows")
    return out


def logged_curve(run_dir: Path, column: str) -> list[tuple[int, float]] | None:
    """The learning curve behind a logged metric (``return``: ``train/return``), or None where its producer did not
    log it."""
    path = run_dir / SCALARS / f"{metrics.metric(column).source.scalar}.csv"
    return read_metric(path) if path.is_file() else None


def run_config(run_dir: Path) -> tuple[dict, Path]:
    """The run's config and its source: Hydra's ``.hydra/config.yaml`` (a sweep run of an earlier version), the
    ``config.yaml`` that a sweep job (:func:`algos.bench.identity.claim`) or the results store writes, else the
    one stored in the checkpoint. Only names are read from it: no code it names runs."""
    for path in (run_dir / ".hydra" / "config.yaml", run_dir / "config.yaml"):
        if path.is_file():
            return OmegaConf.to_container(OmegaConf.load(path), resolve=False), path
    path = run_dir / "checkpoints" / files.LAST
    return files.load_checkpoint(path)["config"], path


def lookup(mapping: dict, dotted: str, source: Path):
    """``mapping["a"]["b"]`` for ``"a.b"``; a missing key is a :class:`SchemaError` naming ``source``."""
    value = mapping
    for part in dotted.split("."):
        if not isinstance(value, dict) or part not in value:
            raise SchemaError(f"{source}: missing key {dotted}")
        value = value[part]
    return value


def run_row(run_dir: Path) -> dict:
    """The run row of a finished run folder: its key and seed, every metric of :data:`~algos.bench.metrics.METRICS`
    its producers wrote (a required one must be there), the descriptors and the provenance."""
    try:
        done = json.loads((run_dir / DONE).read_text())
    except json.JSONDecodeError as err:
        raise SchemaError(f"{run_dir / DONE}: not JSON ({err})") from None
    cfg, source = run_config(run_dir)
    row = {
        "task": lookup(cfg, "task.name", source),
        "topology": lookup(cfg, "topology.name", source),
        "n_robots": lookup(cfg, "n_robots", source),
        "policy": policy_label(lookup(cfg, "policy.name", source), cfg["policy"].get("label")),
        "decentralised": decentralised(lookup(cfg, "policy.name", source)),
        "algo": lookup(cfg, "algo.name", source),
        "frames": lookup(done, "frames", run_dir / DONE),
        "seed": lookup(cfg, "seed", source),
    }
    curves: dict[str, list[tuple[int, float]]] = {}
    for m in metrics.scalars():
        path = run_dir / SCALARS / f"{m.source.scalar}.csv"
        if m.required or path.is_file():
            if m.source.scalar not in curves:  # one file, read once (return and return_auc read return.csv)
                curves[m.source.scalar] = read_metric(path)
            row[m.column] = m.source.reduce(curves[m.source.scalar])
    evaluation = run_dir / EVAL
    if evaluation.is_file():
        try:
            row.update(eval_columns(evaluation))
        except MissingColumns as err:  # a malformed value still makes the run unreadable (reported, left out)
            print(f"warning: {err}; {run_dir.name} is aggregated without its evaluation", file=sys.stderr)
    row["version"], row["commit"] = lookup(done, "version", run_dir / DONE), lookup(done, "commit", run_dir / DONE)
    for key in ("experiment", "task_version"):  # absent from rows written before they were recorded
        row[key] = "" if done.get(key) is None else str(done[key])
    return row


def decentralised(head: str) -> str:
    """``yes`` or ``no``: whether head ``head`` runs one copy per robot (its class says so); empty for a head not
    registered in this process (a user's: aggregation reads names, it never imports the code they name)."""
    return "" if head not in HEADS else "yes" if HEADS[head].decentralisable else "no"


def eval_columns(evaluation: Path) -> dict[str, float]:
    """The metric families' columns of an ``eval.csv`` (``success@d`` and its variants): a row per (mode,
    displacement, direction), averaged over the directions."""
    families = metrics.families()
    needed = [m.source.column for m in families if m.source.required]
    by_column: dict[str, list[float]] = {}
    for line, cells in read_csv(evaluation, ["displacement", *dict.fromkeys(needed)]):
        d = parse_float(evaluation, line, "displacement", cells["displacement"])
        for m in families:
            column = m.source.column
            if cells.get("mode", "deterministic") != m.source.mode or not (m.source.required or cells.get(column)):
                continue  # another mode's row, or a column absent from evaluations written before it was recorded
            by_column.setdefault(metrics.at(m.column, d), []).append(
                parse_float(evaluation, line, column, cells[column])
            )
    return {column: float(np.mean(rates)) for column, rates in by_column.items()}


def warn_missing_evaluations(rows: list[dict], run_dirs: list[Path]) -> None:
    """A warning per run that lacks evaluation columns other seeds of its setting have (no ``eval.csv``, or one
    without them): the setting's leaderboard cells for those columns stay empty, and this says why."""
    groups: dict[tuple, list[tuple[dict, Path]]] = {}
    for row, run_dir in zip(rows, run_dirs):
        groups.setdefault(group_key(row), []).append((row, run_dir))
    for members in groups.values():
        expected = all_displacement_columns({c for row, _ in members for c in row})
        for row, run_dir in members:
            missing = [c for c in expected if c not in row]
            if missing:
                why = f"no {EVAL}" if not (run_dir / EVAL).is_file() else f"its {EVAL} lacks them"
                print(
                    f"warning: {run_dir}: {why}: {', '.join(missing)} are empty for this run, and so for its "
                    f"setting in the leaderboard",
                    file=sys.stderr,
                )


def finished_runs(root: str | Path) -> list[Path]:
    """The run folders below ``root`` (itself included) that hold a ``done.json``."""
    root = Path(root)
    if not root.is_dir():
        raise SchemaError(f"{root}: no such folder")
    return sorted(p.parent for p in root.rglob(DONE))


def collect_runs(root) -> tuple[list[dict], int]:
    """Run rows of every finished run below ``root`` (a folder, or a list of folders: one leaderboard of several
    stores), and the number of unfinished runs left out.

    A run whose files cannot be read (torn ``done.json``, corrupt checkpoint, non-finite metric) is left out
    and reported; a run folder with the same config hash as one already read (a copied sweep) is counted once.
    """
    roots = [Path(r) for r in root] if isinstance(root, (list, tuple)) else [Path(root)]
    unfinished = sum(1 for r in roots for p in r.rglob("last.pt") if not (p.parent.parent / DONE).is_file())
    rows, used, seen, problems = [], [], {}, []
    for run_dir in (run for r in roots for run in finished_runs(r)):
        try:
            row = run_row(run_dir)
        except SchemaError as err:
            problems.append(f"skipped {run_dir}: {err}")
            continue
        digest = json.loads((run_dir / DONE).read_text()).get("config_hash")
        if digest in seen:
            problems.append(f"skipped {run_dir}: the same run (config {digest}) as {seen[digest]}")
            continue
        seen[digest] = run_dir
        rows.append(row)
        used.append(run_dir)
    if problems and not rows:
        raise SchemaError(f"{root}: no readable finished run; {problems[0]}")
    for line in problems:
        print(line, file=sys.stderr)
    warn_missing_evaluations(rows, used)
    return rows, unfinished


def group_key(row: dict) -> tuple:
    return tuple(row[c] for c in KEY)


def summarise(metric: metrics.Metric, column: str, rows: list[dict]) -> dict:
    """The leaderboard cells of one metric column over a setting's seeds (:class:`~algos.bench.metrics.Summary`):
    each statistic and its 95 % bootstrap CI where every seed has a number."""
    out: dict = {}
    for summary in metric.summaries:
        if summary.reached:  # NaN: not reached; counted among the seeds, not averaged
            if not all(column in r for r in rows):
                continue
            values = [r[column] for r in rows if not math.isnan(r[column])]
            out[summary.reached] = len(values)
        else:
            values = [r[column] for r in rows if column in r and not math.isnan(r[column])]
            if len(values) < len(rows):
                continue
        if not values:
            continue
        name, statistic = summary.column(column), metrics.STATISTICS[summary.statistic]
        out[name] = float(statistic(values))
        if summary.ci:
            out[ci_column(name, "lo")], out[ci_column(name, "hi")] = stats.bootstrap_ci(values, statistic)
    return out


def leaderboard(runs: list[dict]) -> list[dict]:
    """One row per key: seeds, every metric's summaries (:func:`summarise`), the descriptors and provenance."""
    groups: dict[tuple, list[dict]] = {}
    for row in runs:
        groups.setdefault(group_key(row), []).append(row)
    out = []
    for key, rows in sorted(groups.items(), key=lambda kv: tuple(str(k) for k in kv[0])):
        line = dict(zip(KEY, key), seeds=len(rows))
        seen = {c for r in rows for c in r}
        for m in metrics.METRICS:
            for column in metrics.displacement_columns(seen, m.column) if m.family else [m.column]:
                line.update(summarise(m, column, rows))
        for field in DESCRIPTORS + PROVENANCE:
            line[field] = ";".join(sorted({str(r.get(field, "")) for r in rows}))
        line["resamples"] = stats.RESAMPLES
        out.append(line)
    return out


def summary_columns(m: metrics.Metric, column: str) -> list[str]:
    """The leaderboard columns of one metric column, in order."""
    out = []
    for summary in m.summaries:
        name = summary.column(column)
        out += ([summary.reached] if summary.reached else []) + [name]
        out += [ci_column(name, "lo"), ci_column(name, "hi")] if summary.ci else []
    return out


def leaderboard_columns(rows: list[dict]) -> list[str]:
    """Column order of a leaderboard: the key, the seeds, the descriptors, the metrics summarised with a CI in
    table order, those without one, the provenance and the bootstrap's resamples."""
    seen = {c for r in rows for c in r}
    with_ci, without = [], []
    for m in metrics.METRICS:
        for column in metrics.displacement_columns(seen, m.column) if m.family else [m.column]:
            (with_ci if any(s.ci for s in m.summaries) else without).extend(summary_columns(m, column))
    order = KEY + ["seeds"] + DESCRIPTORS + with_ci + without + PROVENANCE + ["resamples"]
    return [c for c in order if c in seen or c in KEY + ["seeds"]]


def aggregate(root, out_dir: str | Path | None = None, name: str | None = None) -> tuple[Path, Path]:
    """Write ``<name>_runs.csv`` and ``<name>.csv`` (name: the run folder's) into ``out_dir`` (default: the sweep
    folder itself; :data:`LEADERBOARD` to publish); returns both paths. ``root`` may be a list of folders (one
    leaderboard of several stores), which needs ``out_dir`` and ``name``."""
    several = isinstance(root, (list, tuple))
    if several and len(root) == 1:
        root, several = root[0], False
    if several and (out_dir is None or name is None):
        raise SchemaError("aggregating several folders needs --name and --out (or --publish)")
    out_dir = Path(root) if out_dir is None else out_dir
    runs, unfinished = collect_runs(root)
    if not runs:
        raise SchemaError(f"{root}: no finished run (a folder with {DONE}) below it")
    name = safe_name(name or Path(root).resolve().name, "--name")
    board = leaderboard(runs)
    runs_path = write_csv(Path(out_dir) / f"{name}_runs.csv", runs, run_columns(runs))
    board_path = write_csv(Path(out_dir) / f"{name}.csv", board, leaderboard_columns(board))
    print(
        f"{len(runs)} finished runs, {len(board)} leaderboard rows"
        + (f"; {unfinished} unfinished runs left out" if unfinished else "")
    )
    for line in board:
        print(
            f"  {line['task']} {line['topology']} n={line['n_robots']} {line['policy']} {line['algo']} "
            f"frames={line['frames']} seeds={line['seeds']}: return IQM {line['return_iqm']:.2f} "
            f"[{line['return_iqm_lo']:.2f}, {line['return_iqm_hi']:.2f}]"
            + (f", success {line['success_rate']:.2f}" if "success_rate" in line else "")
        )
    print(f"runs:        {runs_path}\nleaderboard: {board_path}")
    return runs_path, board_path
