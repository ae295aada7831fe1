"""CPU time of an experiment sweep, extrapolated from the measured speeds in ``results/sweep_speed.csv``.

For every run of ``+experiment=<name>`` (its Hydra sweep grid), the estimate is

    cpu_s = overhead_s + frames / frames_per_s + eval_s,
    eval_s = evaluations * trials / 32 * collect_s,
    evaluations = (1 + (number of d > 0) * directions) * number of modes,

with ``overhead_s`` (process start, imports, env and model construction),
``frames_per_s`` and ``collect_s`` (one iteration's collection of 32 episodes)
measured by ``benchmarks/sweep_speed.py`` for the run's (task, n_robots,
policy); the topology is assumed not to change the speed. A run in one of
``transfer.sources``' cells adds its zero-shot transfer: ``trials`` episodes
on every (n, graph) cell of the transfer grid, each costing the run's episode
time scaled by that n over the run's (an approximation: collection grows about
linearly with the team). ``--speeds-from DIR``
takes the speeds from finished runs instead (a sweep folder or a results
store): their median frames/s, measured with the jobs side by side as a sweep
runs them, and as fixed cost their wall time beyond training, scaled by the
number of evaluation episodes (an upper bound: start-up counts as evaluation);
a (task, n_robots, policy) with no finished run yet is priced from
``results/sweep_speed.csv``, and the estimate says how many were.
``--hours H`` also solves for the frame budget that makes the whole sweep take
``H`` CPU-hours.

    python benchmarks/sweep_plan.py paper
    python benchmarks/sweep_plan.py hard --hours 6
    python benchmarks/sweep_plan.py hard n_robots=3,6 topology=complete,path
    python benchmarks/sweep_plan.py paper --speeds-from benchmarks/results/sweeps/fairness
    python benchmarks/sweep_plan.py paper --store benchmarks/results/sweeps/paper   # what is done, what is left

``--store DIR`` tells which of the runs a results store already holds (by the config hash the sweep itself
skips on) and prices the rest.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import sys
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from algos.bench.aggregate import SCALARS, finished_runs, read_metric, run_config, run_row
from algos.bench.identity import DONE, config_hash
from algos.bench.settings import SWEEP, compose_sweep, register_sweep_schema
from algos.bench.transfer import is_source
from algos.config import CONF_DIR, ConfigError, exit_on_config_error, fixed_overrides

ROOT = Path(__file__).resolve().parents[1]
SPEEDS = ROOT / "benchmarks" / "results" / "sweep_speed.csv"


def grid(experiment: str, overrides: list[str]):
    """The composed config of an experiment (plus command-line ``overrides``) and its runs as dicts of the swept keys."""
    cfg = compose_sweep([f"+experiment={experiment}", *fixed_overrides(overrides)], return_hydra_config=True)
    params = [f"{k}={v}" for k, v in cfg.hydra.sweeper.params.items()] + overrides
    swept = {
        o.get_key_element(): list(o.sweep_string_iterator())
        if o.is_sweep_override()
        else [o.get_value_element_as_str()]
        for o in OverridesParser.create().parse_overrides(params)
    }
    runs = [dict(zip(swept, values)) for values in itertools.product(*swept.values())]
    return cfg, runs


def stored(experiment: str, overrides: list[str], runs: list[dict], store: Path) -> list[dict | None]:
    """Each run's stored ``done.json`` in ``store`` (None when it holds none): found by the config hash the run
    would run with (the sweep's own identity, :func:`algos.bench.identity.config_hash`)."""
    if not Path(store).is_dir():
        raise ConfigError(f"--store {store}: no such folder")
    done = {d.get("config_hash"): d for d in (json.loads(p.read_text()) for p in Path(store).glob(f"*/{DONE}"))}
    plain = fixed_overrides(overrides)
    register_sweep_schema()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return [
            done.get(
                config_hash(
                    compose(
                        SWEEP,
                        overrides=[
                            f"+experiment={experiment}",
                            *plain,
                            *(f"{k}={v}" for k, v in run.items()),
                            "run_dir=.",
                        ],
                    )
                )
            )
            for run in runs
        ]


def measured_hours(held: list[dict | None]) -> str:
    """What the stored runs took: their ``done.json`` wall times summed (job-hours), and their CPU times where
    recorded (``cpu_s``: runs finished by a sweep from 2026-12-17 on); a resumed run counts its last process only."""
    found = [d for d in held if d is not None]
    text = f"which took {sum(d['wall_s'] for d in found) / 3600:.2f} job-hours (wall times summed)"
    cpu = [d["cpu_s"] for d in found if d.get("cpu_s") is not None]
    if cpu:
        text += f", {sum(cpu) / 3600:.2f} CPU-hours in the {len(cpu)} that record their CPU time"
    return text


def evaluation_episodes(eval_cfg) -> int:
    """Episodes of a run's displacement evaluation: every d > 0 along each direction, d = 0 once, per mode."""
    moved = sum(1 for d in eval_cfg.displacements if float(d) != 0)
    zero = len(eval_cfg.displacements) - moved
    modes = eval_cfg.get("modes") or ["mode"]  # runs from before eval.modes evaluated one mode
    return (zero + moved * eval_cfg.get("directions", 1)) * len(modes) * eval_cfg.trials


def transfer_s(cfg, run: dict, key: tuple, row: dict) -> float:
    """Seconds of a run's zero-shot transfer (a ``transfer.sources`` cell): its trials on every cell of the grid,
    each 32 episodes costing the run's own collection time scaled by the cell's team size over the run's."""
    n, topology = key[1], run.get("topology", cfg.topology.name)
    if not is_source(cfg.transfer, n, topology):
        return 0.0
    per_episode = row["fixed_s_per_episode"] if "fixed_s_per_episode" in row else float(row["collect_s"]) / 32
    return transfer_episodes(cfg.transfer, n) * per_episode


def transfer_episodes(spec, n: int) -> float:
    """A source run's transfer in episodes of its own team size (a cell of m robots counts m / n of one)."""
    return len(spec.topologies) * sum(m / n for m in spec.n_robots) * spec.trials


def training_seconds(run_dir: Path) -> float:
    """A run's seconds in training: each iteration's frames over its own frames/s, summed (not the frames over the
    median frames/s, which a few iterations slowed by other jobs leave far off)."""
    fps = read_metric(run_dir / SCALARS / "perf" / "fps.csv")
    frames = np.diff([0] + [step for step, _ in fps])
    return float(sum(f / v for f, (_, v) in zip(frames, fps)))


def measured_speeds(root: Path) -> dict:
    """(task, n_robots, policy) -> median frames/s and fixed seconds per evaluation episode of finished runs (a
    transferring run's transfer counted in episodes of its team size)."""
    found: dict[tuple, list] = {}
    for run_dir in finished_runs(root):
        row, (cfg, _) = run_row(run_dir), run_config(run_dir)
        wall = json.loads((run_dir / "done.json").read_text())["wall_s"]
        done = evaluation_episodes(OmegaConf.create(cfg["eval"]))
        if (run_dir / "eval" / "transfer.csv").is_file():  # its wall time holds its transfer too
            done += transfer_episodes(OmegaConf.create(cfg["transfer"]), int(row["n_robots"]))
        training_s = training_seconds(run_dir)
        fixed = max(wall - training_s, 0.0) / max(done, 1)
        found.setdefault((row["task"], int(row["n_robots"]), row["policy"]), []).append(
            (row["frames"] / training_s, fixed)
        )
    return {
        k: {
            "frames_per_s": float(np.median([f for f, _ in v])),
            "fixed_s_per_episode": float(np.median([x for _, x in v])),
        }
        for k, v in found.items()
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("experiment", help="an algos/conf/experiment config, e.g. standard")
    parser.add_argument("overrides", nargs="*", help="as on the sweep's command line, e.g. n_robots=3,6")
    parser.add_argument("--hours", type=float, help="solve for the frame budget of this many CPU-hours")
    parser.add_argument("--speeds", type=Path, default=SPEEDS)
    parser.add_argument("--speeds-from", type=Path, help="finished runs (a sweep folder or a results store)")
    parser.add_argument("--store", type=Path, help="a results store: also say which runs it holds and what is left")
    args = parser.parse_args()
    cfg, runs = grid(args.experiment, args.overrides)
    episodes = evaluation_episodes(cfg.eval) if cfg.evaluate else 0
    with open(args.speeds) as fh:
        quiet = {(r["task"], int(r["n_robots"]), r["policy"]): r for r in csv.DictReader(fh)}
    measured = measured_speeds(args.speeds_from) if args.speeds_from else {}
    held = stored(args.experiment, args.overrides, runs, args.store) if args.store else [None] * len(runs)
    fixed, per_frame, left_s = 0.0, 0.0, 0.0
    from_quiet = set()
    for run, done in zip(runs, held):
        key = (
            run.get("task", cfg.task.name),
            int(run.get("n_robots", cfg.n_robots)),
            run.get("policy", cfg.policy.name),
        )
        if key not in measured and key not in quiet:
            sys.exit(
                f"error: no speed measured for {key}; run benchmarks/sweep_speed.py --cases {':'.join(map(str, key))}"
            )
        row = measured.get(key) or quiet[key]
        if key in measured:
            run_fixed = row["fixed_s_per_episode"] * max(episodes, 1)
        else:
            from_quiet.add(key)
            run_fixed = float(row["overhead_s"]) + episodes / 32 * float(row["collect_s"])
        run_fixed += transfer_s(cfg, run, key, row)
        fixed += run_fixed
        per_frame += 1.0 / float(row["frames_per_s"])
        if done is None:
            left_s += run_fixed + cfg.total_frames / float(row["frames_per_s"])
    frames = cfg.total_frames
    cpu_h = (fixed + frames * per_frame) / 3600
    print(
        f"{' '.join([args.experiment, *args.overrides])}: {len(runs)} runs x {frames} frames: {cpu_h:.1f} CPU-hours "
        f"({fixed / 3600:.1f} h fixed costs, {frames * per_frame / 3600:.1f} h training); "
        f"{cpu_h / 2:.2f} h wall with 2 jobs side by side"
    )
    if args.speeds_from and from_quiet:
        print(
            f"  priced from finished runs in {args.speeds_from}, except {len(from_quiet)} (task, n, policy) case(s) "
            f"with none yet, from {args.speeds.name} (one job alone: a lower bound)"
        )
    if args.store:
        count = sum(d is not None for d in held)
        print(
            f"{args.store}: {count} of these {len(runs)} runs stored, {measured_hours(held)}; "
            f"the other {len(runs) - count}: {left_s / 3600:.1f} CPU-hours"
        )
    if args.hours:
        budget = (args.hours * 3600 - fixed) / per_frame
        print(
            f"{args.hours:g} CPU-hours: {budget:.0f} frames per run"
            if budget > 0
            else f"{args.hours:g} CPU-hours do not cover the fixed costs ({fixed / 3600:.1f} h)"
        )


if __name__ == "__main__":
    exit_on_config_error(main)
