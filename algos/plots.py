"""Figures: a run's learning curves and the displacement success bar chart (with intervals and episode counts)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from algos.loggers import read_scalars  # noqa: E402


def learning_curves(run_dir: str | Path, out: str | Path) -> Path:
    """Return and success rate vs env frames of one run, as a PNG."""
    scalars = read_scalars(run_dir)
    names = [n for n in ("train/return", "train/success") if n in scalars]
    fig, axes = plt.subplots(1, max(len(names), 1), figsize=(5 * max(len(names), 1), 3.5), squeeze=False)
    for ax, name in zip(axes[0], names):
        rows = scalars[name]
        ax.plot([s for s, _ in rows], [v for _, v in rows])
        ax.set_xlabel("env frames")
        ax.set_ylabel(name.split("/")[1])
        ax.grid(alpha=0.3)
    fig.suptitle(Path(run_dir).name, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


WILSON_Z = 1.959964  # the 95 % normal quantile of the Wilson score interval


def wilson_interval(successes: float, n: int) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate of ``successes`` in ``n`` episodes."""
    p, z2 = successes / n, WILSON_Z**2
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = WILSON_Z * np.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return float(centre - half), float(centre + half)


RATES = {"success_rate": "success", "collision_free_rate": "reached, no collision"}  # the bars beside each other


def success_bars(rows: list[dict], out: str | Path, title: str = "") -> Path:
    """:func:`success_figure` of a run's evaluation rows as a PNG."""
    fig = success_figure(rows, title)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


def success_figure(rows: list[dict], title: str = ""):
    """The paper's Figure 4 protocol for one run, from its evaluation rows (``eval.csv``): per team displacement,
    the success rate and beside it the rate of episodes that reached the goal without a collision, a pair per
    mode, each with its 95 % Wilson interval over the trials (the rate averaged over a displacement's headings,
    whose episodes start from the same trials' starts, so the interval counts the trials once); under each
    displacement the trials behind its bars, and the headings."""
    modes = list(dict.fromkeys(r["mode"] for r in rows))
    ds = list(dict.fromkeys(r["displacement"] for r in rows))
    series = [(mode, rate) for mode in modes for rate in RATES]
    fig, ax = plt.subplots(figsize=(3.2 + 1.1 * len(ds) * len(modes), 3.4))
    width = 0.8 / len(series)
    x = np.arange(len(ds))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    counts = {}
    for k, (mode, rate) in enumerate(series):
        values, errors = [], []
        for d in ds:
            at = [r for r in rows if r["mode"] == mode and r["displacement"] == d]
            trials, value = int(at[0]["trials"]), float(np.mean([r[rate] for r in at]))
            lo, hi = wilson_interval(value * trials, trials)
            values.append(value)
            errors.append((max(value - lo, 0.0), max(hi - value, 0.0)))  # a rate of 0 or 1: its bound, to rounding
            counts[d] = f"{trials} trials" + (f" x {len(at)} headings" if len(at) > 1 else "")
        offset = x + (k - (len(series) - 1) / 2) * width
        ax.bar(
            offset,
            values,
            width,
            yerr=np.array(errors).T,
            capsize=2,
            color=colours[modes.index(mode) % len(colours)],
            alpha=1.0 if rate == "success_rate" else 0.45,
            hatch=None if rate == "success_rate" else "//",
            label=f"{RATES[rate]} ({mode})" if len(modes) > 1 else RATES[rate],
        )
        for xi, value, (_, up) in zip(offset, values, errors):  # a zero bar is otherwise not told from a missing one
            ax.text(xi, value + up + 0.02, f"{value:.2f}", ha="center", fontsize=6)
    ax.set_xticks(x, [f"{d:g}\n{counts[d]}" for d in ds], fontsize=8)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_ylim(0, 1.12)
    ax.set_xlabel("displacement [m]")
    ax.set_ylabel("rate (95 % Wilson interval)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig
