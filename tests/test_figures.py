"""Evaluation plots say how sure they are: a run's success.png and a sweep's displacement figure show 95 %
intervals and how many trials (and seeds) each bar stands on, with the collision-free rate beside success; the
aggregate-scores figure is marl-eval's plot of the same data."""

import json

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.collections import PathCollection
from matplotlib.container import BarContainer
from test_bench import make_run

from algos import plots
from algos.bench import figures, marl_eval, stats
from algos.bench.aggregate import LEADERBOARD


def test_wilson_interval_by_hand():
    lo, hi = plots.wilson_interval(0, 10)
    assert lo == pytest.approx(0.0, abs=1e-12) and hi == pytest.approx(0.27753, abs=1e-5)  # never below 0
    assert plots.wilson_interval(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    assert plots.wilson_interval(100, 100) == pytest.approx((0.96301, 1.0), abs=1e-5)


def eval_rows(mode: str, success: float, collision_free: float) -> list[dict]:
    """``eval.csv`` rows of one mode: d = 0 (one heading) and d = 0.5 (four), 40 trials each."""
    rows = [{"mode": mode, "displacement": 0.0, "success_rate": success, "collision_free_rate": collision_free}]
    rows += [
        {"mode": mode, "displacement": 0.5, "success_rate": success, "collision_free_rate": collision_free}
        for _ in range(4)
    ]
    return [{**r, "trials": 40} for r in rows]


def test_run_success_plot_shows_intervals_trials_and_the_collision_free_rate():
    fig = plots.success_figure(eval_rows("deterministic", 1.0, 0.55) + eval_rows("stochastic", 0.75, 0.5))
    ax = fig.axes[0]
    bars = [c for c in ax.containers if isinstance(c, BarContainer)]
    heights = [[round(p.get_height(), 3) for p in c.patches] for c in bars]
    assert heights == [[1.0, 1.0], [0.55, 0.55], [0.75, 0.75], [0.5, 0.5]]  # success, collision-free, per mode
    assert all(c.errorbar is not None for c in bars)  # every bar has its interval
    (low, high) = plots.wilson_interval(22, 40)  # 0.55 of the 40 trials (the headings share their starts)
    segments = bars[1].errorbar.lines[2][0].get_segments()
    assert [tuple(np.round(s[:, 1], 6)) for s in segments] == [(round(low, 6), round(high, 6))] * 2
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert ticks == ["0\n40 trials", "0.5\n40 trials x 4 headings"]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [
        "success (deterministic)",
        "reached, no collision (deterministic)",
        "success (stochastic)",
        "reached, no collision (stochastic)",
    ]
    plt.close(fig)


def test_sweep_displacement_figure_shows_seeds_trials_and_collision_free_marks(tmp_path, monkeypatch):
    for policy, seeds in (("icnn", (0, 1, 2)), ("fcnn", (0, 1))):
        for seed in seeds:
            run = make_run(tmp_path, policy, seed, evaluation=[(0, 1.0), (0.5, 0.5)])
            (run / "eval" / "eval.csv").write_text(
                "mode,displacement,success_rate,collision_free_rate,trials\n"
                "deterministic,0,1.0,0.25,10\ndeterministic,0.5,0.5,0.25,10\n"
            )
    drawn = {}
    monkeypatch.setattr(figures, "save", lambda fig, path: drawn.setdefault("fig", fig))
    figures.displacement(figures.load(tmp_path), tmp_path / "d.png")
    fig = drawn["fig"]
    ax = fig.axes[0]
    assert ax.get_title() == "formation n=3 complete (deterministic, 10 trials)"
    assert [t.get_text() for t in fig.legends[0].get_texts()] == [
        "icnn (3 seeds)",
        "fcnn (2 seeds)",
        "reached, no collision",
    ]
    marks = [c.get_offsets()[:, 1].tolist() for c in ax.collections if isinstance(c, PathCollection)]  # per bar
    assert marks == [[0.25, 0.25], [0.25, 0.25]]
    bars = [c for c in ax.containers if isinstance(c, BarContainer)]
    assert len(bars) == 2 and all(c.errorbar is not None for c in bars)
    plt.close(fig)


def test_aggregate_scores_by_hand():
    tasks = [np.array([0.0, 1.0, 0.5]), np.array([1.0, 1.0, 1.0])]  # two tasks (settings), three runs each
    median, iqm, mean, gap = stats.aggregate_scores(tasks)
    assert (median, mean) == (0.75, 0.75)  # of the task means 0.5 and 1
    assert iqm == 0.875  # pooled, floor(6/4) = 1 dropped at each end: mean(0.5, 1, 1, 1)
    assert gap == pytest.approx(0.25)  # 1 - mean(min(score, 1))
    lo, hi = stats.aggregate_cis(tasks)
    assert np.all(lo <= [median, iqm, mean, gap]) and np.all([median, iqm, mean, gap] <= hi)
    assert (lo[2], hi[2]) == (0.5, 1.0)  # the second task never varies: only the first's runs move the mean
    assert stats.aggregate_cis([np.full(4, 0.3)]) == (pytest.approx([0.3] * 3 + [0.7]),) * 2


def test_aggregate_scores_figure_reads_marl_evals_matrices():
    """The figure's scores are the matrices marl-eval's own pipeline builds from the shipped export."""
    pytest.importorskip("marl_eval", reason="install id-marl-eval --no-deps and colorama (README, Install)")
    from marl_eval.utils.data_processing_utils import create_matrices_for_rliable, data_process_pipeline

    raw = json.loads((LEADERBOARD / "hard_marl_eval.json").read_text())
    for metric, normalise in figures.AGGREGATED:
        ours = marl_eval.score_columns(raw, metric, normalise)
        for env in raw:
            processed = data_process_pipeline(raw_data={env: raw[env]}, metrics_to_normalize=["return"])
            matrices, _ = create_matrices_for_rliable(
                data_dictionary=processed, environment_name=env, metrics_to_normalize=["return"]
            )
            theirs = matrices[f"mean_norm_{metric}" if normalise else f"mean_{metric}"]
            assert set(theirs) == set(ours[env])
            for algorithm, matrix in theirs.items():  # [runs, tasks]
                np.testing.assert_allclose(np.stack(ours[env][algorithm], axis=1), matrix, rtol=1e-12)


def test_figures_draw_the_aggregate_scores(tmp_path):
    for policy in ("icnn", "fcnn"):
        for seed in (0, 1):
            make_run(tmp_path / "sweep", policy, seed, returns=(0.0, 1.0 + seed), success=(0.0, 0.5))
    paths = figures.figures(tmp_path / "sweep", tmp_path)
    assert paths[-1].name == "sweep_aggregate_scores.png" and paths[-1].stat().st_size > 1000
