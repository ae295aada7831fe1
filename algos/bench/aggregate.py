"""``python -m algos.bench aggregate RUN_DIR``: finished runs -> a run CSV and a leaderboard CSV.

Every folder below ``RUN_DIR`` with a ``done.json`` is one run. Its row holds
the key (task, topology, n_robots, policy, algo, frames trained), the seed, and
its final performance: return, success rate and collisions of the training
episodes averaged over the last ``FINAL_FRACTION`` of the iterations (at least
one), its sample efficiency ``return_auc`` (the return averaged over all
iterations: the normalised area under the learning curve), the median frames/s, the success rate at each evaluated displacement
(``eval/eval.csv``, deterministic policy) and the version and commit of
``done.json``. Runs without ``done.json`` are unfinished and left out.

The leaderboard has one row per key: the number of seeds, IQM and mean of the
return with 95 % bootstrap CIs (:mod:`algos.bench.stats`), the IQM of
``return_auc`` with its CI, the mean success
rate with its CI, mean success at each displacement, mean collisions, median
frames/s, and the versions and commits that produced the seeds.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from algos import files
from algos.bench import stats
from algos.bench.identity import DONE
from algos.bench.schema import (
    COLLISION_FREE_AT,
    FIRST10_AT,
    FRAMES_TO,
    KEY,
    PROVENANCE,
    STOCHASTIC_AT,
    all_displacement_columns,
    ci_column,
    run_columns,
    success_column,
)
from algos.config import safe_name
from algos.files import MissingColumns, SchemaError, parse_float, read_csv, write_csv
from marl_consensus import decentralisable

FINAL_FRACTION = 0.1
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


SUCCESS_THRESHOLD = 0.9  # of frames-to-threshold (the sample-efficiency measure of benchmarks/RULES.md)
SUCCESS_WINDOW = 10  # iterations in the trailing mean of the training success that frames-to-threshold reads


def frames_to_threshold(
    curve: list[tuple[int, float]], threshold: float = SUCCESS_THRESHOLD, window: int = SUCCESS_WINDOW
) -> float:
    """The frames of the first logged iteration after which the training success, as the mean of the last
    ``window`` iterations (fewer at the start), stays >= ``threshold`` to the end of training; NaN when it never
    does ("not reached"). One iteration's success is a few dozen episodes (32 on the paper's tasks): a policy
    at 0.93 falls below 0.9 in about one iteration of five by chance (binomial), so without the mean the measure
    would read the last such dip, not when the policy got there."""
    reached = math.nan
    for k, (step, _) in enumerate(curve):
        recent = [value for _, value in curve[max(0, k + 1 - window) : k + 1]]
        if sum(recent) / len(recent) >= threshold:
            reached = step if math.isnan(reached) else reached
        else:
            reached = math.nan
    return float(reached)


def final_value(values: list[float]) -> float:
    """Mean of the last ``FINAL_FRACTION`` of a metric's values (at least one)."""
    return float(np.mean(values[-max(1, math.ceil(FINAL_FRACTION * len(values))) :]))


def values(path: Path) -> list[float]:
    return [v for _, v in read_metric(path)]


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
    """The run row of a finished run folder."""
    try:
        done = json.loads((run_dir / DONE).read_text())
    except json.JSONDecodeError as err:
        raise SchemaError(f"{run_dir / DONE}: not JSON ({err})") from None
    cfg, source = run_config(run_dir)
    scalars = run_dir / SCALARS
    returns = values(scalars / "train" / "return.csv")
    row = {
        "task": lookup(cfg, "task.name", source),
        "topology": lookup(cfg, "topology.name", source),
        "n_robots": lookup(cfg, "n_robots", source),
        "policy": cfg["policy"].get("label") or lookup(cfg, "policy.name", source),
        "decentralised": "yes" if decentralisable(lookup(cfg, "policy.name", source)) else "no",
        "algo": lookup(cfg, "algo.name", source),
        "frames": lookup(done, "frames", run_dir / DONE),
        "seed": lookup(cfg, "seed", source),
        "return": final_value(returns),
        "return_auc": float(np.mean(returns)),
        "fps": float(np.median(values(scalars / "perf" / "fps.csv"))),
    }
    if (scalars / "train" / "success.csv").is_file():
        row["success_rate"] = final_value(values(scalars / "train" / "success.csv"))
        row[FRAMES_TO] = frames_to_threshold(read_metric(scalars / "train" / "success.csv"))
        row["collisions"] = final_value(values(scalars / "train" / "collisions.csv"))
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


def eval_columns(evaluation: Path) -> dict[str, float]:
    """``success@d`` (and its variants) of an ``eval.csv``: a row per (mode, displacement, direction), averaged
    over the directions."""
    by_column: dict[str, list[float]] = {}
    for line, cells in read_csv(evaluation, ["displacement", "success_rate"]):
        d = parse_float(evaluation, line, "displacement", cells["displacement"])
        rate = parse_float(evaluation, line, "success_rate", cells["success_rate"])
        if cells.get("mode", "deterministic") == "stochastic":
            by_column.setdefault(success_column(d, STOCHASTIC_AT), []).append(rate)
            continue
        by_column.setdefault(success_column(d), []).append(rate)
        for column, prefix in (("success_rate_10", FIRST10_AT), ("collision_free_rate", COLLISION_FREE_AT)):
            if cells.get(column):  # absent from evaluations written before they were recorded
                by_column.setdefault(success_column(d, prefix), []).append(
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


def collect_runs(root: str | Path) -> tuple[list[dict], int]:
    """Run rows of every finished run below ``root``, and the number of unfinished runs left out.

    A run whose files cannot be read (torn ``done.json``, corrupt checkpoint, non-finite metric) is left out
    and reported; a run folder with the same config hash as one already read (a copied sweep) is counted once.
    """
    unfinished = sum(1 for p in Path(root).rglob("last.pt") if not (p.parent.parent / DONE).is_file())
    rows, used, seen, problems = [], [], {}, []
    for run_dir in finished_runs(root):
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


def leaderboard(runs: list[dict]) -> list[dict]:
    """One row per key: seeds, return IQM/mean with bootstrap CIs, success, collisions, frames/s, provenance."""
    groups: dict[tuple, list[dict]] = {}
    for row in runs:
        groups.setdefault(group_key(row), []).append(row)
    out = []
    for key, rows in sorted(groups.items(), key=lambda kv: tuple(str(k) for k in kv[0])):
        ret = np.array([r["return"] for r in rows])
        line = dict(zip(KEY, key), seeds=len(rows))
        for name, fn in stats.STATISTICS.items():
            lo, hi = stats.bootstrap_ci(ret, fn)
            line.update({f"return_{name}": float(fn(ret)), f"return_{name}_lo": lo, f"return_{name}_hi": hi})
        auc = [r["return_auc"] for r in rows if not math.isnan(r.get("return_auc", math.nan))]
        if len(auc) == len(rows):
            lo, hi = stats.bootstrap_ci(auc)
            line.update(return_auc_iqm=float(stats.iqm(auc)), return_auc_iqm_lo=lo, return_auc_iqm_hi=hi)
        success = [r["success_rate"] for r in rows if not math.isnan(r.get("success_rate", math.nan))]
        if len(success) == len(rows):
            lo, hi = stats.bootstrap_ci(success, stats.mean)
            line.update(
                success_rate=float(np.mean(success)),
                success_rate_lo=lo,
                success_rate_hi=hi,
                collisions=float(np.mean([r["collisions"] for r in rows])),
            )
        if all(FRAMES_TO in r for r in rows):  # sample efficiency: over the seeds that got there, and how many did
            reached = [r[FRAMES_TO] for r in rows if not math.isnan(r[FRAMES_TO])]
            line[f"seeds_reaching_{SUCCESS_THRESHOLD:g}"] = len(reached)
            if reached:
                lo, hi = stats.bootstrap_ci(reached)
                line.update(
                    {
                        f"{FRAMES_TO}_iqm": float(stats.iqm(reached)),
                        f"{FRAMES_TO}_iqm_lo": lo,
                        f"{FRAMES_TO}_iqm_hi": hi,
                    }
                )
        for column in all_displacement_columns({c for r in rows for c in r}):  # mean over seeds, 95% CI
            values = [r[column] for r in rows if column in r and not math.isnan(r[column])]
            if len(values) == len(rows):
                lo, hi = stats.bootstrap_ci(values, stats.mean)
                line.update({column: float(np.mean(values)), ci_column(column, "lo"): lo, ci_column(column, "hi"): hi})
        line["decentralised"] = ";".join(sorted({str(r.get("decentralised", "")) for r in rows}))
        line["fps"] = (
            float(np.median([r["fps"] for r in rows if "fps" in r])) if all("fps" in r for r in rows) else math.nan
        )
        for key in PROVENANCE:
            line[key] = ";".join(sorted({str(r.get(key, "")) for r in rows}))
        line["resamples"] = stats.RESAMPLES
        out.append(line)
    return out


def leaderboard_columns(rows: list[dict]) -> list[str]:
    seen = {c for r in rows for c in r}
    head = (
        KEY
        + ["seeds"]
        + (["decentralised"] if "decentralised" in seen else [])
        + [f"return_{s}{b}" for s in stats.STATISTICS for b in ("", "_lo", "_hi")]
    )
    tail = [
        c
        for c in (
            "return_auc_iqm",
            "return_auc_iqm_lo",
            "return_auc_iqm_hi",
            "success_rate",
            "success_rate_lo",
            "success_rate_hi",
            f"seeds_reaching_{SUCCESS_THRESHOLD:g}",
            f"{FRAMES_TO}_iqm",
            f"{FRAMES_TO}_iqm_lo",
            f"{FRAMES_TO}_iqm_hi",
        )
        if c in seen
    ]
    tail += [
        c
        for column in all_displacement_columns(seen)
        for c in (column, ci_column(column, "lo"), ci_column(column, "hi"))
        if c in seen
    ]
    tail += [c for c in ["collisions", "fps", *PROVENANCE, "resamples"] if c in seen]
    return head + tail


def aggregate(root: str | Path, out_dir: str | Path | None = None, name: str | None = None) -> tuple[Path, Path]:
    """Write ``<name>_runs.csv`` and ``<name>.csv`` (name: the run folder's) into ``out_dir`` (default: the sweep
    folder itself; :data:`LEADERBOARD` to publish); returns both paths."""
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
