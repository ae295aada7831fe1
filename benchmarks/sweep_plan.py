"""CPU time of an experiment sweep, extrapolated from the measured speeds in ``results/sweep_speed.csv``.

For every run of ``+experiment=<name>`` (its Hydra sweep grid), the estimate is

    cpu_s = overhead_s + frames / frames_per_s + eval_s,
    eval_s = len(displacements) * trials / 32 * collect_s,

with ``overhead_s`` (process start, imports, env and model construction),
``frames_per_s`` and ``collect_s`` (one iteration's collection of 32 episodes)
measured by ``benchmarks/sweep_speed.py`` for the run's (task, n_robots,
policy); the topology is assumed not to change the speed. ``--hours H``
also solves for the frame budget that makes the whole sweep take ``H`` CPU-hours.

    python benchmarks/sweep_plan.py paper
    python benchmarks/sweep_plan.py standard --hours 6
    python benchmarks/sweep_plan.py standard n_robots=3,6 topology=complete,path
"""

from __future__ import annotations

import argparse
import csv
import itertools
import sys
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra.core.override_parser.overrides_parser import OverridesParser

from algos.config import CONF_DIR, register_schema

ROOT = Path(__file__).resolve().parents[1]
SPEEDS = ROOT / "benchmarks" / "results" / "sweep_speed.csv"


def grid(experiment: str, overrides: list[str]):
    """The composed config of an experiment (plus command-line ``overrides``) and its runs as dicts of the swept keys."""
    register_schema()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        plain = [o for o in overrides if "," not in o]
        cfg = compose("config", overrides=[f"+experiment={experiment}", *plain], return_hydra_config=True)
    params = [f"{k}={v}" for k, v in cfg.hydra.sweeper.params.items()] + overrides
    swept = {
        o.get_key_element(): list(o.sweep_string_iterator())
        if o.is_sweep_override()
        else [o.get_value_element_as_str()]
        for o in OverridesParser.create().parse_overrides(params)
    }
    runs = [dict(zip(swept, values)) for values in itertools.product(*swept.values())]
    return cfg, runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("experiment", help="an algos/conf/experiment config, e.g. standard")
    parser.add_argument("overrides", nargs="*", help="as on the sweep's command line, e.g. n_robots=3,6")
    parser.add_argument("--hours", type=float, help="solve for the frame budget of this many CPU-hours")
    parser.add_argument("--speeds", type=Path, default=SPEEDS)
    args = parser.parse_args()
    with open(args.speeds) as fh:
        speeds = {(r["task"], int(r["n_robots"]), r["policy"]): r for r in csv.DictReader(fh)}
    cfg, runs = grid(args.experiment, args.overrides)
    fixed, per_frame = 0.0, 0.0
    for run in runs:
        key = (
            run.get("task", cfg.task.name),
            int(run.get("n_robots", cfg.n_robots)),
            run.get("policy", cfg.policy.name),
        )
        if key not in speeds:
            sys.exit(
                f"error: no speed measured for {key}; run benchmarks/sweep_speed.py --cases {':'.join(map(str, key))}"
            )
        row = speeds[key]
        evals = len(cfg.eval.displacements) * cfg.eval.trials / 32 * float(row["collect_s"]) if cfg.evaluate else 0.0
        fixed += float(row["overhead_s"]) + evals
        per_frame += 1.0 / float(row["frames_per_s"])
    frames = cfg.total_frames
    cpu_h = (fixed + frames * per_frame) / 3600
    print(
        f"{' '.join([args.experiment, *args.overrides])}: {len(runs)} runs x {frames} frames: {cpu_h:.1f} CPU-hours "
        f"({fixed / 3600:.1f} h fixed costs, {frames * per_frame / 3600:.1f} h training); "
        f"{cpu_h / 2:.2f} h wall with 2 jobs side by side"
    )
    if args.hours:
        budget = (args.hours * 3600 - fixed) / per_frame
        print(
            f"{args.hours:g} CPU-hours: {budget:.0f} frames per run"
            if budget > 0
            else f"{args.hours:g} CPU-hours do not cover the fixed costs ({fixed / 3600:.1f} h)"
        )


if __name__ == "__main__":
    main()
