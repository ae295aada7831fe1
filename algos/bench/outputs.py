"""Where a ``benchmarks/*.py`` script writes: never over a shipped, git-tracked result unless asked.

A script whose result ships in the repository (``benchmarks/results/*.csv``, ``benchmarks/figures/*.png``) adds
``--out PATH`` and ``--publish`` with :func:`add_output_options` and asks :func:`output_path` where to write:

* ``--publish``: the shipped file;
* ``--out PATH``: ``PATH``;
* neither: a file of the shipped file's name in the current folder (one line says so);
* both: an argparse error (exit 2).

``python -m algos.bench aggregate`` and ``figures`` follow the same rule with their own options.
"""

from __future__ import annotations

import argparse
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def shown(path: str | Path) -> str:
    """``path`` relative to the repository when it is inside it, else as given."""
    full = Path(path).resolve()
    return str(full.relative_to(ROOT)) if full.is_relative_to(ROOT) else str(path)


def add_output_options(parser: argparse.ArgumentParser, shipped: str | Path, **more: str | Path) -> None:
    """``--out PATH`` for the output shipped as ``shipped``; each ``name=shipped`` of ``more`` another such option
    (``figure=...`` adds ``--figure PATH``); ``--publish`` for all of them."""
    outputs = {"out": shipped, **more}
    for dest, path in outputs.items():
        parser.add_argument(
            f"--{dest.replace('_', '-')}",
            dest=dest,
            type=Path,
            metavar="PATH",
            help=f"write here (default: {Path(path).name} in the current folder; --publish: {shown(path)})",
        )
    parser.add_argument(
        "--publish",
        action="store_true",
        help=f"write the shipped, tracked file(s): {', '.join(shown(p) for p in outputs.values())}",
    )


def output_path(parser: argparse.ArgumentParser, args: argparse.Namespace, shipped: str | Path, option="out") -> Path:
    """The file to write for option ``option`` (``"out"``: ``--out``) whose shipped copy is ``shipped``."""
    flag = f"--{option.replace('_', '-')}"
    given = getattr(args, option)
    if args.publish and given is not None:
        parser.error(f"{flag} {given} and --publish together: --publish writes {shown(shipped)}; give one of them")
    if args.publish:
        return Path(shipped)
    if given is not None:
        return Path(given)
    path = Path.cwd() / Path(shipped).name
    if path.resolve() == Path(shipped).resolve():
        parser.error(f"the current folder holds the shipped {shown(shipped)}: give --publish to overwrite it, or --out")
    print(f"writing {path} (not the shipped {shown(shipped)}: --publish writes that)", flush=True)
    return path
