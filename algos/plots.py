"""Figures: a run's learning curves and the displacement success bar chart."""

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


def success_bars(displacements, rates: dict[str, list[float]], out: str | Path, title: str = "") -> Path:
    """Success rate per team displacement, a bar per mode (``{"deterministic": [...], ...}``; the paper's
    Figure 4 protocol)."""
    fig, ax = plt.subplots(figsize=(4.5, 3.2))
    width = 0.8 / len(rates)
    x = np.arange(len(displacements))
    for k, (mode, values) in enumerate(rates.items()):
        ax.bar(x + (k - (len(rates) - 1) / 2) * width, values, width, label=mode)
    ax.set_xticks(x, [f"{d:g}" for d in displacements])
    if len(rates) > 1:
        ax.legend(fontsize=7)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("displacement [m]")
    ax.set_ylabel("success rate")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)
