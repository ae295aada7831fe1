"""``python -m algos.bench {aggregate,check,compare,export,figures,transfer}``; sweeps run with ``python -m algos.bench.sweep``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from algos.bench.aggregate import LEADERBOARD, aggregate
from algos.bench.compare import run_compare
from algos.bench.figures import FIGURES, figures
from algos.bench.marl_eval import export
from algos.bench.reproduce import check
from algos.bench.transfer import GRID, from_store, transfer
from algos.config import exit_on_config_error
from algos.files import SchemaError


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog="ic-bench", description=__doc__.split(";")[0].strip("`"))
    sub = top.add_subparsers(dest="command", required=True)
    agg = sub.add_parser("aggregate", help="finished runs -> <name>_runs.csv and <name>.csv leaderboard")
    agg.add_argument("run_dir", type=Path, nargs="+", help="sweep folder(s), e.g. multirun/smoke")
    agg.add_argument("--out", type=Path, help="output folder (default: the sweep folder)")
    agg.add_argument(
        "--publish", action="store_true", help="write into the shipped leaderboard (benchmarks/leaderboard)"
    )
    agg.add_argument("--name", help="file name stem (default: the run folder's name)")
    chk = sub.add_parser("check", help="a results store's runs that the current code would no longer run as stored")
    chk.add_argument("store", type=Path, help="e.g. benchmarks/results/sweeps/hard")
    chk.add_argument("--experiment", help="the store's experiment (default: the store folder's name)")
    cmp = sub.add_parser("compare", help="your run rows against the leaderboard: IQM CIs, P(improvement)")
    cmp.add_argument("mine", type=Path, help="CSV of run rows (schema: benchmarks/README.md)")
    cmp.add_argument("--leaderboard", type=Path, nargs="+", help=f"run CSVs (default {LEADERBOARD}/*_runs.csv)")
    cmp.add_argument("--metric", default="return", help="numeric run column, e.g. return, success_rate, success@0.2")
    cmp.add_argument("--out", type=Path, help="output CSV (default <MY>_compare.csv beside MY.csv)")
    exp = sub.add_parser("export", help="finished runs -> marl-eval raw-data JSON")
    exp.add_argument("run_dir", type=Path)
    exp.add_argument("--out", type=Path, help="output JSON (default <run_dir>/marl_eval.json)")
    fig = sub.add_parser("figures", help="learning curves, success vs displacement, vs topology, vs robot count")
    fig.add_argument("run_dir", type=Path)
    fig.add_argument("--out", type=Path, help="output folder (default: the sweep folder)")
    fig.add_argument("--publish", action="store_true", help=f"write into the shipped figures ({FIGURES})")
    fig.add_argument("--name", help="file name stem (default: the run folder's name)")
    tra = sub.add_parser("transfer", help="trained policies on other team sizes and graphs, without retraining")
    tra.add_argument("checkpoints", type=Path, nargs="*", help="runs/<run>/checkpoints/last.pt ...")
    tra.add_argument("--stored", type=Path, help="instead: the transfer rows a sweep's runs wrote (a results store)")
    tra.add_argument("--n", type=int, nargs="+", default=list(GRID.n_robots), help="team sizes")
    tra.add_argument("--topologies", nargs="+", default=list(GRID.topologies))
    tra.add_argument("--trials", type=int, default=GRID.trials, help="seeded episodes per cell")
    tra.add_argument("--in-place", type=Path, help="run rows (CSV) of policies trained in the cells, to compare")
    tra.add_argument("--out", type=Path, help="output folder (default: transfer/, or with --stored that folder)")
    tra.add_argument("--task-module", help="a user's task: its module, as the checkpoints record it")
    return top


def main(argv: list[str]) -> None:
    args = parser().parse_args(argv)
    if getattr(args, "publish", False) and args.out is not None:
        shipped = {"aggregate": LEADERBOARD, "figures": FIGURES}[args.command]
        raise SchemaError(f"--publish writes into {shipped}; give --out or --publish, not both")
    if args.command == "aggregate":
        aggregate(args.run_dir, LEADERBOARD if args.publish else args.out, args.name)
    elif args.command == "compare":
        boards = args.leaderboard or sorted(LEADERBOARD.glob("*_runs.csv"))
        if not boards:
            raise SchemaError(f"no leaderboard run CSVs in {LEADERBOARD}; pass --leaderboard PATH")
        run_compare(args.mine, boards, args.metric, args.out)
    elif args.command == "export":
        export(args.run_dir, args.out)
    elif args.command == "check":
        sys.exit(1 if check(args.store, args.experiment) else 0)
    elif args.command == "transfer":
        if bool(args.checkpoints) == bool(args.stored):
            raise SchemaError("transfer takes checkpoints or --stored DIR (one of them)")
        if args.stored:
            from_store(args.stored, args.out, args.in_place)
        else:
            out = Path("transfer") if args.out is None else args.out
            transfer(args.checkpoints, args.n, args.topologies, args.trials, out, args.in_place, args.task_module)
    else:
        figures(args.run_dir, FIGURES if args.publish else args.out, args.name)


def cli() -> None:
    """The ``ic-bench`` command."""
    exit_on_config_error(lambda: main(sys.argv[1:]))


if __name__ == "__main__":
    cli()
