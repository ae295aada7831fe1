"""Statistics across seeds, after rliable (Agarwal et al., 2021) and marl-eval: IQM, bootstrap CIs, P(improvement).

- IQM: the mean of the middle 50 % of the runs, dropping ``floor(n/4)`` from each
  end of the sorted scores (``scipy.stats.trim_mean(x, 0.25)``; with fewer than 4
  seeds nothing is dropped and the IQM is the mean).
- Confidence intervals: percentile bootstrap over seeds, ``RESAMPLES`` resamples
  from ``numpy.random.default_rng(SEED)``, 95 % (2.5th and 97.5th percentiles).
- Probability of improvement P(X > Y): the Mann-Whitney statistic over all pairs of
  runs, ties counting one half; its CI resamples the seeds of X and of Y
  independently (rliable's stratified bootstrap on one task).
- Rank test of the same two samples: the two-sided Mann-Whitney U test (Mann & Whitney, 1947), exact, on the
  statistic P(X > Y) m n; and Holm's (1979) step-down adjustment of a family of p-values.
- Aggregate scores over several tasks (rliable's ``aggregate_*``, what marl-eval's ``aggregate_scores`` plots):
  the median and the mean of the per-task means, the IQM of all runs' scores pooled, and the optimality gap
  ``1 - mean(min(score, 1))``; their CIs resample the runs of each task independently (stratified bootstrap).
"""

from __future__ import annotations

import numpy as np

RESAMPLES = 10_000
SEED = 0
LEVEL = 0.95


def iqm(x, axis: int = -1) -> np.ndarray:
    """Interquartile mean along ``axis``."""
    x = np.sort(np.asarray(x, dtype=np.float64), axis=axis)
    n = x.shape[axis]
    cut = n // 4
    return np.take(x, np.arange(cut, n - cut), axis=axis).mean(axis=axis)


def mean(x, axis: int = -1) -> np.ndarray:
    return np.asarray(x, dtype=np.float64).mean(axis=axis)


STATISTICS = {"iqm": iqm, "mean": mean}


def bootstrap_ci(x, statistic=iqm, resamples: int = RESAMPLES, seed: int = SEED) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of ``statistic`` over the seeds in ``x``."""
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        raise ValueError("bootstrap_ci needs at least one score")
    rng = np.random.default_rng(seed)
    stats = statistic(x[rng.integers(0, x.size, size=(resamples, x.size))], axis=-1)
    lo, hi = np.percentile(stats, [50 * (1 - LEVEL), 50 * (1 + LEVEL)])
    return float(lo), float(hi)


def probability_of_improvement(x, y) -> np.ndarray:
    """P(X > Y) + P(X = Y)/2 over all pairs; batched over leading axes of ``x`` and ``y``."""
    x = np.asarray(x, dtype=np.float64)[..., :, None]
    y = np.asarray(y, dtype=np.float64)[..., None, :]
    return ((x > y) + 0.5 * (x == y)).mean(axis=(-2, -1))


def improvement_ci(x, y, resamples: int = RESAMPLES, seed: int = SEED) -> tuple[float, float]:
    """95 % bootstrap interval of :func:`probability_of_improvement`, seeds of X and Y resampled independently."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    rng = np.random.default_rng(seed)
    xs = x[rng.integers(0, x.size, size=(resamples, x.size))]
    ys = y[rng.integers(0, y.size, size=(resamples, y.size))]
    lo, hi = np.percentile(probability_of_improvement(xs, ys), [50 * (1 - LEVEL), 50 * (1 + LEVEL)])
    return float(lo), float(hi)


def rank_test(x, y) -> float:
    """Two-sided p-value of the Mann-Whitney U test (Mann & Whitney, 1947) of X against Y, exact.

    U = P(X > Y) m n is the statistic :func:`probability_of_improvement` reports. Its null distribution is the
    permutation one: every split of the pooled midranks into m and n values is equally likely (the conditional
    test given the ties), counted exactly over all C(m + n, m) splits by a recursion on the rank sum. Exact
    because our samples are 3-10 seeds, where the normal approximation is poor and ties are common (a success
    of 0 in every seed); scipy's exact method assumes no ties, and a Monte-Carlo permutation test would add
    noise to a p-value that can be counted. p = P(|U - m n / 2| >= |u - m n / 2|); its smallest value is
    2 / C(m + n, m) (0.1 for 3 seeds a side, 6.7e-4 for 10 and 5, 1.1e-5 for 10 and 10). The count costs
    (m + n)^3 min(m, n) steps: 0.2 s for 50 seeds a side.
    """
    x, y = np.ravel(np.asarray(x, dtype=np.float64)), np.ravel(np.asarray(y, dtype=np.float64))
    if x.size > y.size:  # count splits of the smaller sample: |R - E| is the same for either
        x, y = y, x
    _, which, ties = np.unique(np.concatenate([x, y]), return_inverse=True, return_counts=True)
    ends = np.cumsum(ties)
    ranks = (2 * ends - ties + 1)[which]  # twice the midranks: integers, so rank sums compare exactly
    size, total = x.size, int(ranks.sum())
    ways = np.zeros((size + 1, total + 1))  # ways[k, s]: subsets of k of the ranks seen so far, doubled sum s
    ways[0, 0] = 1.0
    for r in ranks:
        ways[1:, r:] = ways[1:, r:] + ways[:-1, : total + 1 - r]
    expected = size * (ranks.size + 1)  # twice size (m + n + 1) / 2
    extreme = np.abs(np.arange(total + 1) - expected) >= abs(int(ranks[:size].sum()) - expected)
    return float(ways[size, extreme].sum() / ways[size].sum())


def holm(p) -> np.ndarray:
    """Holm's (1979) step-down adjusted p-values of one family: the i-th smallest of m is multiplied by
    m - i + 1, made non-decreasing in that order and capped at 1; reject where the adjusted p < alpha (the
    family-wise error rate stays <= alpha under any dependence)."""
    p = np.asarray(p, dtype=np.float64)
    order = np.argsort(p, kind="stable")
    steps = np.minimum(1.0, np.maximum.accumulate(p[order] * np.arange(p.size, 0, -1)))
    out = np.empty_like(p)
    out[order] = steps
    return out


AGGREGATES = ("Median", "IQM", "Mean", "Optimality gap")


def aggregate_scores(tasks: list[np.ndarray]) -> np.ndarray:
    """:data:`AGGREGATES` of the scores ``tasks`` (one array of runs per task), batched over leading axes."""
    means = np.stack([t.mean(axis=-1) for t in tasks], axis=-1)
    pooled = np.concatenate(tasks, axis=-1)
    gap = 1.0 - np.minimum(pooled, 1.0).mean(axis=-1)
    return np.stack([np.median(means, axis=-1), iqm(pooled), means.mean(axis=-1), gap], axis=-1)


def aggregate_cis(
    tasks: list[np.ndarray], resamples: int = RESAMPLES, seed: int = SEED
) -> tuple[np.ndarray, np.ndarray]:
    """95 % stratified-bootstrap intervals of :func:`aggregate_scores`: each task's runs resampled on their own."""
    rng = np.random.default_rng(seed)
    tasks = [np.asarray(t, dtype=np.float64) for t in tasks]
    draws = [t[rng.integers(0, t.size, size=(resamples, t.size))] for t in tasks]
    lo, hi = np.percentile(aggregate_scores(draws), [50 * (1 - LEVEL), 50 * (1 + LEVEL)], axis=0)
    return lo, hi
