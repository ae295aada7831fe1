"""The metrics of a run, one entry each: the table that run rows, their schema, the leaderboard, column order,
figures and claims are made from.

A :class:`Metric` names its run-row column, where its producer writes it (:class:`Logged`: a scalar the trainer
logs every iteration, ``csv/scalars/<scalar>.csv``; :class:`Evaluated`: a column of the evaluation's
``eval/eval.csv``, a *family* of run-row columns, one per displacement d: ``success@0.5``), how a run row reduces it
to one number per run, how the leaderboard summarises it over a setting's seeds (:class:`Summary`) and what a
figure calls it. Adding a metric is one entry of :data:`METRICS` plus its producer (``tests/test_metrics.py`` adds
one and follows it to the run row, the schema, the leaderboard and a figure).

Order: run rows list the required metrics, then the others in table order; the leaderboard lists the metrics
summarised with a 95 % CI in table order, then those without one (collisions, frames/s).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from algos.bench import stats

FINAL_FRACTION = 0.1  # a run's final value: the mean over the last 10 % of its iterations (at least one)
SUCCESS_THRESHOLD = 0.9  # of frames-to-threshold (the sample-efficiency measure of benchmarks/RULES.md)
SUCCESS_WINDOW = 10  # iterations in the trailing mean of the training success that frames-to-threshold reads

Curve = list[tuple[int, float]]  # (env frames, value) per logged iteration


def final_value(curve: Curve) -> float:
    """Mean of the last ``FINAL_FRACTION`` of a curve's values (at least one)."""
    values = [v for _, v in curve]
    return float(np.mean(values[-max(1, math.ceil(FINAL_FRACTION * len(values))) :]))


def curve_mean(curve: Curve) -> float:
    """Mean over every iteration: of the return, the normalised area under the learning curve (``return_auc``)."""
    return float(np.mean([v for _, v in curve]))


def curve_median(curve: Curve) -> float:
    return float(np.median([v for _, v in curve]))


def frames_to_threshold(curve: Curve, threshold: float = SUCCESS_THRESHOLD, window: int = SUCCESS_WINDOW) -> float:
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


@dataclass(frozen=True)
class Logged:
    """A scalar the trainer logs every iteration (``csv/scalars/<scalar>.csv``), reduced to one number per run;
    a run whose trainer did not log it has no value."""

    scalar: str  # e.g. train/return
    reduce: Callable[[Curve], float]


@dataclass(frozen=True)
class Evaluated:
    """A column of ``eval/eval.csv`` (a row per mode, displacement and direction) in one ``mode``: one run-row
    column per displacement, the mean over the directions. ``required``: every evaluation writes it (an
    ``eval.csv`` without it is reported and left out); another is read where a row has it."""

    column: str
    mode: str = "deterministic"
    required: bool = False


STATISTICS = {"iqm": stats.iqm, "mean": stats.mean, "median": np.median}


@dataclass(frozen=True)
class Summary:
    """A leaderboard statistic of a metric over a setting's seeds, computed when every seed has a number.

    ``statistic``: a key of :data:`STATISTICS`; ``ci``: with its 95 % bootstrap interval (``<column>_lo``,
    ``<column>_hi``); ``named``: in the column ``<metric>_<statistic>`` (``return_iqm``), else in the metric's own
    (``success_rate``). ``reached``: NaN means "not reached" (frames to a threshold): the seeds that reached it are
    counted in the column of that name and the statistic is over them."""

    statistic: str
    ci: bool = True
    named: bool = False
    reached: str | None = None

    def column(self, metric_column: str) -> str:
        return f"{metric_column}_{self.statistic}" if self.named else metric_column


@dataclass(frozen=True)
class Metric:
    """One metric: ``column`` (a family's ends in ``@``: ``success@`` -> ``success@0.5``), its ``source``, its
    leaderboard ``summaries``, its figure ``label`` (a family's with ``{d}``), whether it is a ``rate`` in [0, 1],
    whether every run row must have it (``required``), and ``claim``: the place and words of its section among
    ``benchmarks/claims.py``'s success-versus-displacement tables (families; None: no section)."""

    column: str
    label: str
    source: Logged | Evaluated
    summaries: tuple[Summary, ...]
    rate: bool = False
    required: bool = False
    claim: tuple[int, str] | None = None

    @property
    def family(self) -> bool:
        return self.column.endswith("@")


FRAMES_TO = f"frames_to_{SUCCESS_THRESHOLD:g}"  # env steps until the training success first stays >= 0.9
REACHED = f"seeds_reaching_{SUCCESS_THRESHOLD:g}"  # the leaderboard's count of the seeds that got there
SUCCESS_AT = "success@"  # the mean law's success at displacement d (the paper's Figure 4)
STOCHASTIC_AT = "stochastic_success@"  # the same with the trained exploration noise
COLLISION_FREE_AT = "collision_free@"  # the goal reached with no collision in the episode (the mean law)
MEAN_CI = (Summary("mean"),)

METRICS: tuple[Metric, ...] = (
    Metric(
        "return",
        "return",
        Logged("train/return", final_value),
        tuple(Summary(name, named=True) for name in stats.STATISTICS),
        required=True,
    ),
    Metric(
        "return_auc",
        "sample efficiency (return_auc)",
        Logged("train/return", curve_mean),
        (Summary("iqm", named=True),),
    ),
    Metric("success_rate", "final success rate", Logged("train/success", final_value), MEAN_CI, rate=True),
    Metric(
        FRAMES_TO,
        f"frames to {SUCCESS_THRESHOLD:g} (seeds reaching it)",
        Logged("train/success", frames_to_threshold),
        (Summary("iqm", named=True, reached=REACHED),),
    ),
    Metric(
        "collisions", "collisions per episode", Logged("train/collisions", final_value), (Summary("mean", ci=False),)
    ),
    Metric("fps", "frames/s", Logged("perf/fps", curve_median), (Summary("median", ci=False),)),
    Metric(
        SUCCESS_AT,
        "success at d = {d}, mean law",
        Evaluated("success_rate", required=True),
        MEAN_CI,
        rate=True,
        claim=(0, "deterministic (the mean law)"),
    ),
    Metric(
        "success10@",
        "success at d = {d}, first 10 trials",
        Evaluated("success_rate_10"),
        MEAN_CI,
        rate=True,
        claim=(2, "deterministic, the first 10 trials (the paper's count)"),
    ),
    Metric(
        STOCHASTIC_AT,
        "success at d = {d}, noisy policy",
        Evaluated("success_rate", mode="stochastic"),
        MEAN_CI,
        rate=True,
        claim=(1, "stochastic (the trained noise)"),
    ),
    Metric(
        COLLISION_FREE_AT,
        "reached with no collision at d = {d}, mean law",
        Evaluated("collision_free_rate"),
        MEAN_CI,
        rate=True,
    ),
)


def metric(column: str) -> Metric:
    """The entry of a run-row column (``success@0.5``: its family's), or a ``KeyError`` naming the valid ones."""
    for m in METRICS:
        if column == m.column or (m.family and column.startswith(m.column)):
            return m
    raise KeyError(f"no metric '{column}'; valid: {', '.join(names())}")


def names() -> list[str]:
    """Every metric's column, a family's as ``<prefix><metres>``."""
    return [f"{m.column}<metres>" if m.family else m.column for m in METRICS]


def scalars() -> list[Metric]:
    return [m for m in METRICS if not m.family]


def families() -> list[Metric]:
    return [m for m in METRICS if m.family]


def at(prefix: str, d: float) -> str:
    """A family's column at displacement ``d`` (metres): ``at("success@", 0.2)`` -> ``success@0.2``."""
    return f"{prefix}{d:g}"


def displacement_columns(columns, prefix: str = SUCCESS_AT) -> list[str]:
    """The ``<prefix>d`` columns of ``columns`` (default ``success@d``), sorted by ``d``."""
    return sorted((c for c in columns if c.startswith(prefix)), key=lambda c: float(c[len(prefix) :]))


def all_displacement_columns(columns) -> list[str]:
    """Every family's columns among ``columns``: family by family in table order, each sorted by ``d``."""
    return [c for m in families() for c in displacement_columns(columns, m.column)]


def label(column: str) -> str:
    """What a figure calls a run-row column: its metric's label, a family's at the column's displacement."""
    m = metric(column)
    return m.label.format(d=column[len(m.column) :]) if m.family else m.label


def ci_column(column: str, bound: str) -> str:
    """A leaderboard column's 95 % CI bound (``bound``: lo | hi): ``success@0.2`` -> ``success_lo@0.2``,
    ``return_iqm`` -> ``return_iqm_lo``."""
    stem, at_sign, d = column.partition("@")
    return f"{stem}_{bound}@{d}" if at_sign else f"{column}_{bound}"


def claimed() -> list[Metric]:
    """The families with a section in the claims, in the order of their sections."""
    return sorted((m for m in families() if m.claim), key=lambda m: m.claim[0])
