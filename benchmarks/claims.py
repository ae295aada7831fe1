"""The paper's two claims, as Markdown tables, from a shipped leaderboard (the tables of ``benchmarks/README.md``).

(i) "ICNN learns faster": sample efficiency ``return_auc`` (the mean return over
the learning curve) per setting, IQM [95 % CI] over seeds for every policy, and
P(ICNN > baseline) [95 % CI] (:mod:`algos.bench.stats`). Then, in
env steps: how many seeds' training success came to stay >= 0.9 and their
frames-to-threshold IQM [95 % CI].

(ii) "ICNN keeps its success under displacement, the baselines collapse": the
deterministic success rate at each evaluated displacement d, mean over seeds,
averaged over the topologies for each (task, n_robots, policy), and the drop
from d = 0 to 0.5 m; then P(ICNN > baseline) [95 % CI] on that success at each
d, per setting.

Beside every P(improvement) [95 % CI] stand the exact two-sided Mann-Whitney p of the same two samples
(Mann & Whitney, 1947; :func:`algos.bench.stats.rank_test`) and, in brackets, that p Holm-adjusted (Holm, 1979)
over the P cells of its table: each table is one family. A comparison is a win when the CI of P lies above 1/2
and the Holm-adjusted p < ``ALPHA``, a loss when the CI lies below 1/2 and p < ``ALPHA``, a tie otherwise
(:func:`verdict`); the counts under claim (i) also give the CI rule alone.

The same table for the noisy policy (``stochastic_success@d``) and for the paper's 10-trial count
(``success10@d``) follows when the leaderboard has them; ``--reference`` names the method (the paper
protocol's is ``icnn_relu``) and ``--dir`` reads a leaderboard written elsewhere than the shipped one.
Last, the verdict on both claims per (setting, baseline) by the rules of :func:`verdicts`, on the mean law.

    python benchmarks/claims.py hard
    python benchmarks/claims.py paper --by task --reference icnn_relu --dir /tmp/paper   # a leaderboard aggregated there
    python benchmarks/claims.py hard --by setting --metric success@0   # ICNN against each policy per cell
    python benchmarks/claims.py paper --by task --reference icnn_relu --out benchmarks/leaderboard/paper_claims.md
"""

from __future__ import annotations

import argparse
import csv
import functools
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from algos.bench import metrics, stats
from algos.bench.compare import compare
from algos.bench.metrics import FRAMES_TO, REACHED, SUCCESS_AT, SUCCESS_THRESHOLD
from algos.bench.schema import policy_rank, read_runs
from algos.files import write_atomic

ROOT = Path(__file__).resolve().parents[1]

LEADERBOARD = ROOT / "benchmarks" / "leaderboard"
ALPHA = 0.05  # the family-wise level of the Holm-adjusted rank test
CI_ALONE = float("inf")  # a level every p is below: verdict() by the CI rule alone


@functools.cache
def compared(runs: Path, metric: str) -> list[dict]:
    """Every method of ``runs`` against every other on ``metric`` (:func:`algos.bench.compare.compare`), computed
    once per metric: the claim tables and the verdict read the same comparisons."""
    return compare(runs, [runs], metric)


def cell(value: float, lo: float, hi: float) -> str:
    return f"{value:.3g} [{lo:.3g}, {hi:.3g}]"


def family(rows: list[dict]) -> list[dict]:
    """Copies of the comparison ``rows`` of one table, ``p_holm`` Holm-adjusted over them (one family)."""
    return [{**r, "p_holm": float(q)} for r, q in zip(rows, stats.holm([r["p_value"] for r in rows]))]


def tested(r: dict) -> str:
    """``P [lo, hi]; p (Holm-adjusted p)``: P(improvement) with its CI and the rank test's p beside it."""
    p = cell(r["p_improvement"], r["p_improvement_lo"], r["p_improvement_hi"])
    return f"{p}; p {r['p_value']:.2g} ({r['p_holm']:.2g})"


def markdown_row(cells) -> str:
    return "| " + " | ".join(map(str, cells)) + " |"


def verdict(r: dict, alpha: float = ALPHA) -> str:
    """``win``: P's CI above 1/2 and the Holm-adjusted p < ``alpha``; ``loss``: below and p < ``alpha``; ``tie``."""
    if r["p_holm"] >= alpha:
        return "tie"
    return "win" if r["p_improvement_lo"] > 0.5 else "loss" if r["p_improvement_hi"] < 0.5 else "tie"


def sample_efficiency(runs: Path, metric: str = "return_auc", reference: str = "icnn") -> str:
    """Claim (i): one row per setting, IQMs of every policy and P(reference > each baseline) with its rank test."""
    method = f"{reference}/mappo"
    rows = [r for r in compared(runs, metric) if r["method"] == method]
    rows = [r for r in rows if r["baseline"] == method] + family([r for r in rows if r["baseline"] != method])
    settings = sorted({(r["task"], r["topology"], r["n_robots"]) for r in rows}, key=lambda s: (s[0], s[2], s[1]))
    baselines = sorted({r["baseline"] for r in rows} - {method}, key=policy_rank)
    count = {b: defaultdict(int) for b in baselines}
    by_ci = {b: defaultdict(int) for b in baselines}
    head = (
        ["task", "topology", "n", reference]
        + [b.split("/")[0] for b in baselines]
        + [f"P({reference} > {b.split('/')[0]}); p (Holm)" for b in baselines]
    )
    lines = [markdown_row(head), "|" + "---|" * len(head)]
    for setting in settings:
        here = {r["baseline"]: r for r in rows if (r["task"], r["topology"], r["n_robots"]) == setting}
        ref = next(iter(here.values()))
        values = [cell(ref["method_iqm"], ref["method_iqm_lo"], ref["method_iqm_hi"])]
        values += [
            cell(here[b]["baseline_iqm"], here[b]["baseline_iqm_lo"], here[b]["baseline_iqm_hi"]) if b in here else "-"
            for b in baselines
        ]
        for b in baselines:
            if b in here:
                count[b][verdict(here[b])] += 1
                by_ci[b][verdict(here[b], CI_ALONE)] += 1
        values += [tested(here[b]) if b in here else "-" for b in baselines]
        lines.append(markdown_row([*setting, *values]))
    summary = "; ".join(
        f"vs {b.split('/')[0]}: {c['win']} wins, {c['tie']} ties, {c['loss']} losses "
        f"({by_ci[b]['win']}, {by_ci[b]['tie']}, {by_ci[b]['loss']} by the CI alone)"
        for b, c in count.items()
    )
    rule = f"CI above 1/2 and Holm p < {ALPHA:g} / neither / CI below 1/2 and Holm p < {ALPHA:g}"
    return "\n".join(lines) + f"\n\n{metric}, P({reference} > baseline) {rule} - {summary}\n"


def frames_to_threshold(board: Path) -> str:
    """Claim (i) in env steps: per leaderboard row, how many seeds' training success came to stay >= 0.9 and the
    IQM [95 % CI] of their frames-to-threshold (the seeds that never did are counted, not averaged)."""
    with open(board) as fh:
        rows = list(csv.DictReader(fh))
    head = ["task", "topology", "n", "policy", "seeds reaching 0.9", "frames to 0.9: IQM [95% CI]"]
    lines = [markdown_row(head), "|" + "---|" * len(head)]
    order = sorted(rows, key=lambda r: (r["task"], int(r["n_robots"]), r["topology"], policy_rank(r["policy"])))
    frames = f"{FRAMES_TO}_iqm"
    for r in order:
        when = (
            f"{float(r[frames]):,.0f} [{float(r[frames + '_lo']):,.0f}, {float(r[frames + '_hi']):,.0f}]"
            if r.get(frames)
            else "not reached"
        )
        reached = f"{r[REACHED]} of {r['seeds']}"
        lines.append(markdown_row([r["task"], r["topology"], r["n_robots"], r["policy"], reached, when]))
    return "\n".join(lines) + "\n"


def displacement(board: Path, by: str, prefix: str = SUCCESS_AT) -> str:
    """Claim (ii): success at each displacement (the ``prefix`` family), mean over seeds, averaged over the
    topologies (``--by n_robots``); with one topology per row (``--by task``, ``--by setting``: one (n, graph)
    per row) each mean carries its 95% CI over seeds."""
    with open(board) as fh:
        rows = list(csv.DictReader(fh))
    ds = [c for c in rows[0] if c.startswith(prefix)]
    stem = prefix[:-1]
    groups: dict[tuple, list[dict]] = defaultdict(list)
    key_of = {
        "n_robots": lambda r: (r["task"], int(r["n_robots"]), r["policy"]),
        "task": lambda r: (r["task"], r["topology"], r["policy"]),
        "setting": lambda r: (r["task"], int(r["n_robots"]), r["topology"], r["policy"]),
    }[by]
    for r in rows:
        groups[key_of(r)].append(r)
    names = {"n_robots": ["n"], "task": ["topology"], "setting": ["n", "topology"]}[by]
    head = ["task", *names, "policy", "settings"] + [f"d = {d[len(prefix) :]}" for d in ds]
    far = f"{prefix}0.5" if f"{prefix}0.5" in ds else ds[-1]  # the drop to 0.5 m (the paper's), else to the largest d
    head.append(f"drop 0 -> {far[len(prefix) :]}")
    lines = [markdown_row(head), "|" + "---|" * len(head)]
    for key in sorted(groups, key=lambda k: (*k[:-1], policy_rank(k[-1]))):
        success = np.array([[float(r[d]) for d in ds] for r in groups[key]]).mean(axis=0)
        zero = f"{prefix}0"
        drop = success[ds.index(zero)] - success[ds.index(far)] if zero in ds else float("nan")
        one = groups[key][0] if len(groups[key]) == 1 else None
        cells = [
            f"{s:.2f}"
            + (
                f" [{float(one[f'{stem}_lo@{d[len(prefix) :]}']):.2f}, "
                f"{float(one[f'{stem}_hi@{d[len(prefix) :]}']):.2f}]"
                if one is not None and one.get(f"{stem}_lo@{d[len(prefix) :]}")
                else ""
            )
            for s, d in zip(success, ds)
        ]
        lines.append(markdown_row([*key, len(groups[key]), *cells, f"{drop:+.2f}"]))
    return "\n".join(lines) + "\n"


def improvement(runs: Path, prefix: str, reference: str) -> str:
    """Claim (ii) as a comparison: P(reference > baseline) [95 % CI] and the rank test on the ``prefix`` family's
    success at each displacement d, one row per (setting, baseline) (:func:`algos.bench.compare.compare` on the run
    rows); the table's cells are one Holm family."""
    with open(runs) as fh:
        ds = [c[len(prefix) :] for c in next(csv.reader(fh)) if c.startswith(prefix)]
    method = f"{reference}/mappo"
    cells = [
        (d, r) for d in ds for r in compared(runs, f"{prefix}{d}") if r["method"] == method and r["baseline"] != method
    ]
    found: dict[tuple, dict] = defaultdict(dict)
    for (d, _), r in zip(cells, family([r for _, r in cells])):
        found[(r["task"], r["topology"], r["n_robots"], r["baseline"].split("/")[0])][d] = tested(r)
    head = ["task", "topology", "n", "baseline"] + [f"d = {d}" for d in ds]
    what = f"P({reference} > baseline) [95% CI]; the rank test's p (Holm-adjusted over this table) on this success"
    lines = [f"{what}:\n", markdown_row(head), "|" + "---|" * len(head)]
    for key in sorted(found, key=lambda k: (k[0], k[2], k[1], policy_rank(k[3]))):
        lines.append(markdown_row([*key, *(found[key].get(d, "-") for d in ds)]))
    return "\n".join(lines) + "\n"


def drop(rows: list[dict], prefix: str, far: str) -> tuple[str, float]:
    """``"s0 -> s: drop [95% CI]"``: the success at d = 0 and at ``far``, means over seeds, and the mean of each
    run's drop between them (paired by run) with its CI; and the CI's lower end."""
    at0, there = (np.array([r[f"{prefix}{d}"] for r in rows]) for d in ("0", far))
    lo, hi = stats.bootstrap_ci(at0 - there, stats.mean)
    return f"{at0.mean():.2f} -> {there.mean():.2f}: {(at0 - there).mean():+.2f} [{lo:+.2f}, {hi:+.2f}]", lo


def reaching(runs: list[dict]) -> str:
    """``k of N``: how many of the runs' training success came to stay >= the threshold."""
    return f"{sum(not np.isnan(r[FRAMES_TO]) for r in runs)} of {len(runs)}"


def verdicts(runs: Path, reference: str, prefix: str = SUCCESS_AT) -> str:
    """Both claims judged per (setting, baseline), by these rules:

    (i) learns faster: yes when P(reference > baseline) on ``return_auc`` is a win by :func:`verdict` (its 95% CI
    above 1/2 and the Holm-adjusted rank test's p < ``ALPHA``; ``reversed``: a loss; ``tie`` otherwise); the seeds
    whose training success came to stay >= 0.9 are shown beside it.
    (ii) keeps its success under displacement while the baseline loses it: the drop is a run's success at d = 0
    minus at the largest d, mean over seeds [95% CI]. ``yes`` when the reference's drop CI reaches 0 (no loss
    measured), the baseline's lies above 0 (a loss) and P(reference > baseline) at the largest d is a win;
    ``ahead, no drop`` when the baseline shows no loss to see but the reference is ahead there (a win); ``no``
    otherwise, with the part that fails. The table's P cells, (i) and (ii) of every row, are one Holm family; where
    the CI rule alone would judge otherwise the verdict says so (``tie (yes by the CI alone)``, ``no: ahead at
    1 m by the CI alone``)."""
    rows = read_runs(runs)
    far = max((c[len(prefix) :] for c in rows[0] if c.startswith(prefix)), key=float)
    method = f"{reference}/mappo"
    faster = {
        (r["task"], r["topology"], r["n_robots"], r["baseline"]): r
        for r in compared(runs, "return_auc")
        if r["method"] == method and r["baseline"] != method
    }
    ahead = {
        (r["task"], r["topology"], r["n_robots"], r["baseline"]): r
        for r in compared(runs, f"{prefix}{far}")
        if r["method"] == method
    }
    keys = sorted(faster, key=lambda k: (k[0], k[2], k[1], policy_rank(k[3])))
    judged = family([faster[k] for k in keys] + [ahead[k] for k in keys])
    faster, ahead = dict(zip(keys, judged[: len(keys)])), dict(zip(keys, judged[len(keys) :]))
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        groups[(r["task"], r["topology"], r["n_robots"], f"{r['policy']}/{r['algo']}")].append(r)
    head = [
        "task",
        "topology",
        "n",
        "baseline",
        f"(i) P({reference} > baseline), return_auc; p (Holm)",
        f"(i) seeds at {SUCCESS_THRESHOLD:g}: {reference} / baseline",
        "(i)",
        f"(ii) success at 0 -> {far} m, drop [95% CI]: {reference}",
        "(ii) the same: baseline",
        f"(ii) P({reference} > baseline) at {far} m; p (Holm)",
        "(ii)",
    ]
    lines = [markdown_row(head), "|" + "---|" * len(head)]
    claim = {"win": "yes", "tie": "tie", "loss": "reversed"}
    for key in keys:
        setting, f, a = key[:3], faster[key], ahead[key]
        ours, theirs = groups[(*setting, method)], groups[key]
        kept, lost = drop(ours, prefix, far), drop(theirs, prefix, far)
        if kept[1] > 0:
            second = f"no: {reference} drops"
        elif a["p_improvement_lo"] <= 0.5:
            second = f"no: not ahead at {far} m"
        elif verdict(a) != "win":
            second = f"no: ahead at {far} m by the CI alone"
        elif lost[1] > 0:
            second = "yes"
        else:
            second = "ahead, no drop"
        first, by_ci = (claim[verdict(f, alpha)] for alpha in (ALPHA, CI_ALONE))
        if first != by_ci:
            first += f" ({by_ci} by the CI alone)"
        lines.append(
            markdown_row(
                [
                    *setting,
                    key[3].split("/")[0],
                    tested(f),
                    f"{reaching(ours)} / {reaching(theirs)}",
                    first,
                    kept[0],
                    lost[0],
                    tested(a),
                    second,
                ]
            )
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("name", help="leaderboard stem: benchmarks/leaderboard/<name>.csv and <name>_runs.csv")
    parser.add_argument(
        "--by",
        choices=["n_robots", "task", "setting"],
        default="n_robots",
        help="claim (ii) rows: average over topologies per n_robots, one row per task (paper), or per (n, graph)",
    )
    parser.add_argument("--metric", default="return_auc", help="claim (i) metric (a run-row column)")
    parser.add_argument("--reference", default="icnn", help="the method compared against the others")
    parser.add_argument("--dir", type=Path, default=LEADERBOARD, help="folder of <name>.csv and <name>_runs.csv")
    parser.add_argument("--out", type=Path, help="also write the tables to this Markdown file (atomically)")
    args = parser.parse_args()
    board, runs = args.dir / f"{args.name}.csv", args.dir / f"{args.name}_runs.csv"
    for path in (board, runs):
        if not path.exists():
            sys.exit(
                f"error: {path} not found; run python -m algos.bench aggregate <sweep dir> --name {args.name} --publish"
            )
    out: list[str] = []

    def emit(text: str) -> None:
        print(text)
        out.append(text)

    what = "sample efficiency" if args.metric == "return_auc" else args.metric
    emit(f"## Claim (i): {what}, {args.reference} against every other policy ({args.name})\n")
    emit(sample_efficiency(runs, args.metric, args.reference))
    with open(board) as fh:
        columns = next(csv.reader(fh))
    if f"{FRAMES_TO}_iqm" in columns:
        emit(f"## Claim (i): env steps until the training success stays >= {SUCCESS_THRESHOLD:g} ({args.name})\n")
        emit(frames_to_threshold(board))
    for family in metrics.claimed():  # the metric table's families with a claims section, in its order
        prefix, what = family.column, family.claim[1]
        if any(c.startswith(prefix) for c in columns):
            emit(f"## Claim (ii): success versus displacement, {what} ({args.name})\n")
            emit(displacement(board, args.by, prefix))
            emit(improvement(runs, prefix, args.reference))
    with open(runs) as fh:
        run_columns = next(csv.reader(fh))
    if {"return_auc", FRAMES_TO} <= set(run_columns) and any(c.startswith(SUCCESS_AT) for c in run_columns):
        emit(f"## Verdict, the mean law ({args.name}; the rules: benchmarks/claims.py, verdicts)\n")
        emit(verdicts(runs, args.reference))
    if args.out:
        command = " ".join(["python benchmarks/claims.py", *sys.argv[1:]])
        write_atomic(args.out, f"<!-- made by: {command} -->\n\n" + "\n".join(out) + "\n")
        print(f"tables: {args.out}")


if __name__ == "__main__":
    main()
