"""``python -m algos.bench export RUN_DIR``: finished runs in marl-eval's raw-data JSON layout.

``{env: {task: {algorithm: {run_<seed>: {step_<k>: {step_count, return: [..], success_rate: [..]},
absolute_metrics: {...}}}}}}`` with marl-eval's env our task (``multi_insertion``), its task our setting
``<topology>_n<n>_f<frames>`` and algorithm ``<policy>_<algo>``: marl-eval wants every run of an env to log
the same number of steps, and tasks differ in frames per iteration. Each ``step_<k>`` is one PPO iteration
(the mean over its training episodes, a one-element list); ``absolute_metrics`` holds the final return and
success rate of the run row (the same metrics as the steps, as marl-eval's ``DiagnoseData`` requires; success
per displacement is in the leaderboard CSVs). A run with fewer than two logged iterations (an evaluation-only
reference such as the ``standard`` sweep's ``policy=linear total_frames=1``) has no learning curve and is left
out, with a note. marl-eval also wants every task of an env to hold the same algorithms with the same number of
runs: a setting that does not (a sweep still running) is left out, with a line naming it and its run counts.
``tests/test_plugins.py`` loads an export with marl-eval's ``data_process_pipeline``, checks
it with ``DiagnoseData`` and builds ``create_matrices_for_rliable`` for return and success.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from algos.bench.aggregate import finished_runs, logged_curve, run_row
from algos.files import SchemaError, write_atomic

MIN_STEPS = 2  # points of a learning curve


def run_entry(run_dir: Path, row: dict) -> dict:
    curves = {m: curve for m in ("return", "success_rate") if (curve := logged_curve(run_dir, m)) is not None}
    entry = {}
    for k, (step, _) in enumerate(curves["return"]):
        entry[f"step_{k}"] = {"step_count": step, **{m: [c[k][1]] for m, c in curves.items() if k < len(c)}}
    # marl-eval wants the same metrics in every step and in absolute_metrics (DiagnoseData), so the success per
    # displacement stays in the leaderboard CSVs
    entry["absolute_metrics"] = {m: [row[m]] for m in curves if m in row}
    return entry


def drop_unbalanced(data: dict) -> list[tuple[str, str, dict, int]]:
    """Remove, in place, each setting of a task that lacks one of the task's algorithms or holds fewer runs of one
    than the task's fullest setting (marl-eval's ``DiagnoseData``: the same algorithms and run counts per env);
    return ``(task, setting, runs per algorithm, the runs wanted)`` of each one removed. A task left with no setting
    is removed."""
    dropped = []
    for task, settings in list(data.items()):
        algorithms = set().union(*settings.values())
        runs = max(len(seeds) for entries in settings.values() for seeds in entries.values())
        for setting, entries in list(settings.items()):
            counts = {a: len(entries.get(a, {})) for a in sorted(algorithms)}
            if set(counts.values()) != {runs}:
                dropped.append((task, setting, counts, runs))
                del settings[setting]
        if not settings:
            del data[task]
    return dropped


def raw_data(root: str | Path) -> tuple[dict, list[str], list[tuple]]:
    """marl-eval's raw data of the finished runs below ``root``; also the runs left out for want of a learning
    curve and the settings left out by :func:`drop_unbalanced`."""
    runs = finished_runs(root)
    if not runs:
        raise SchemaError(f"{root}: no finished run (a folder with done.json) below it")
    data: dict = {}
    skipped = []
    for run_dir in runs:
        row = run_row(run_dir)
        entry = run_entry(run_dir, row)
        if sum(k.startswith("step_") for k in entry) < MIN_STEPS:
            skipped.append(run_dir.name)
            continue
        setting = f"{row['topology']}_n{row['n_robots']}_f{row['frames']}"
        algorithm = f"{row['policy']}_{row['algo']}"
        data.setdefault(row["task"], {}).setdefault(setting, {}).setdefault(algorithm, {})[f"run_{row['seed']}"] = entry
    if not data:
        raise SchemaError(f"{root}: no finished run with a learning curve ({MIN_STEPS}+ logged iterations)")
    incomplete = drop_unbalanced(data)
    if not data:
        found = "; ".join(f"{task} {setting} {counts}" for task, setting, counts, _ in incomplete)
        raise SchemaError(
            f"{root}: no setting has every policy of its task with the same number of runs (runs per policy: {found})"
        )
    return data, skipped, incomplete


def export(root: str | Path, out: str | Path | None = None) -> Path:
    """Write the marl-eval JSON of the finished runs below ``root`` (default ``<root>/marl_eval.json``)."""
    data, skipped, incomplete = raw_data(root)
    path = write_atomic(Path(out) if out else Path(root) / "marl_eval.json", json.dumps(data, indent=1) + "\n")
    if skipped:
        print(
            f"left out {len(skipped)} run(s) with fewer than {MIN_STEPS} logged iterations (no learning curve), e.g. {skipped[0]}"
        )
    for task, setting, counts, wanted in incomplete:
        print(f"left out {task} {setting}: runs per policy {counts}; marl-eval wants {wanted} of each in every setting")
    kept = sum(len(r) for settings in data.values() for algorithms in settings.values() for r in algorithms.values())
    print(f"marl-eval JSON of {kept} runs: {path}")
    return path


NORM_EPS = 1e-6  # marl-eval's data_process_pipeline: (x - min) / (max - min + 1e-6)


def score_columns(data: dict, metric: str, normalise: bool) -> dict[str, dict[str, list[np.ndarray]]]:
    """``{env: {algorithm: [scores of its runs, one array per task]}}`` of ``metric``'s absolute values, the matrix
    marl-eval's ``create_matrices_for_rliable`` hands to rliable (``mean_<metric>``); with ``normalise``,
    ``mean_norm_<metric>``: min-max normalised per task over every value that task's runs logged, all
    algorithms, all steps and the absolute metrics, as marl-eval's ``data_process_pipeline`` does."""
    out: dict = {}
    for env, tasks in data.items():
        for algorithms in tasks.values():
            runs = [run for seeds in algorithms.values() for run in seeds.values()]
            logged = [v for run in runs for step in run.values() for v in step.get(metric, [])]
            for algorithm, seeds in algorithms.items():
                column = np.array([np.mean(run["absolute_metrics"][metric]) for run in seeds.values()])
                if normalise:
                    column = (column - min(logged)) / (max(logged) - min(logged) + NORM_EPS)
                out.setdefault(env, {}).setdefault(algorithm, []).append(column)
    return out
