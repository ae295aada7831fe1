"""``python -m algos.bench figures RUN_DIR``: the paper's figures from a sweep, and those it could not show.

Writes into ``benchmarks/figures/`` (``<name>_*.png``, name: the run folder's):

- ``curves``: return vs env frames per policy, mean over seeds with the min-max band
  (the paper's Figure 3), one panel per (task, n_robots, topology);
- ``displacement``: success rate vs team displacement per policy, mean over seeds with
  95 % bootstrap CIs (Figure 4);
- ``topology`` and ``robots``: final success rate (mean, 95 % CI) and the sample
  efficiency ``return_auc`` (the return averaged over all of training, i.e. the
  normalised area under the learning curve) per policy, against the graph and
  against the team size.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from algos.bench import stats  # noqa: E402
from algos.bench.aggregate import SCALARS, finished_runs, read_metric, run_row  # noqa: E402
from algos.bench.schema import SUCCESS_AT, displacement_columns  # noqa: E402
from algos.files import SchemaError  # noqa: E402

FIGURES = Path("benchmarks") / "figures"
TOPOLOGY_ORDER = ("complete", "ring", "path", "star", "random", "custom")


def load(root) -> list[dict]:
    """Run rows with their learning curve (``curve``: steps, returns)."""
    rows = []
    for run_dir in finished_runs(root):
        row = run_row(run_dir)
        curve = read_metric(run_dir / SCALARS / "train" / "return.csv")
        row["curve"] = np.asarray(curve, dtype=np.float64)
        rows.append(row)
    if not rows:
        raise SchemaError(f"{root}: no finished run (a folder with done.json) below it")
    return rows


def ci_bars(values) -> tuple[float, float, float]:
    """Mean and the distances to its 95 % bootstrap bounds (for ``errorbar``)."""
    lo, hi = stats.bootstrap_ci(values, stats.mean)
    m = float(np.mean(values))
    return m, m - lo, hi - m


def panels(keys: list[tuple], title) -> tuple:
    cols = min(4, len(keys))
    rows = math.ceil(len(keys) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3 * rows), squeeze=False)
    for ax in axes.flat[len(keys) :]:
        ax.axis("off")
    for ax, key in zip(axes.flat, keys):
        ax.set_title(title(key), fontsize=9)
        ax.grid(alpha=0.3)
    return fig, list(axes.flat)


def panel_order(value) -> tuple:
    """Sort key of one group value: topologies in ``TOPOLOGY_ORDER``, numbers numerically, other text by name."""
    if value in TOPOLOGY_ORDER:
        return 0, TOPOLOGY_ORDER.index(value), ""
    if isinstance(value, (int, float)):
        return 1, value, ""
    return 2, 0, str(value)


def group(rows, by) -> dict:
    out: dict = {}
    for row in rows:
        out.setdefault(tuple(row[c] for c in by), []).append(row)
    return dict(sorted(out.items(), key=lambda kv: tuple(panel_order(k) for k in kv[0])))


def save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def curves(rows, path: Path) -> Path:
    settings = group(rows, ("task", "n_robots", "topology"))
    fig, axes = panels(list(settings), lambda k: f"{k[0]} n={k[1]} {k[2]}")
    for ax, runs in zip(axes, settings.values()):
        for (policy,), seeds in group(runs, ("policy",)).items():
            length = min(len(r["curve"]) for r in seeds)
            steps = seeds[0]["curve"][:length, 0]
            values = np.stack([r["curve"][:length, 1] for r in seeds])
            (line,) = ax.plot(steps, values.mean(0), label=f"{policy} ({len(seeds)})")
            ax.fill_between(steps, values.min(0), values.max(0), color=line.get_color(), alpha=0.2)
        ax.set_xlabel("env frames")
        ax.set_ylabel("return")
    axes[0].legend(fontsize=8)
    return save(fig, path)


def displacement(rows, path: Path) -> Path:
    settings = group([r for r in rows if displacement_columns(r)], ("task", "n_robots", "topology"))
    fig, axes = panels(list(settings), lambda k: f"{k[0]} n={k[1]} {k[2]}")
    for ax, runs in zip(axes, settings.values()):
        for (policy,), seeds in group(runs, ("policy",)).items():
            columns = displacement_columns(seeds[0])
            d = [float(c[len(SUCCESS_AT) :]) for c in columns]
            bars = np.array([ci_bars([r[c] for r in seeds]) for c in columns])
            ax.errorbar(d, bars[:, 0], yerr=bars[:, 1:].T, marker="o", capsize=3, label=policy)
        ax.set_xlabel("displacement [m]")
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.05, 1.05)
    axes[0].legend(fontsize=8)
    return save(fig, path)


def against(rows, axis: str, path: Path) -> Path:
    """Final success rate and sample efficiency per policy vs ``axis`` (``topology`` or ``n_robots``)."""
    fixed = ("task", "n_robots") if axis == "topology" else ("task", "topology")
    settings = group(rows, fixed)
    keys = [(k, metric) for k in settings for metric in ("success_rate", "return_auc")]
    label = {"success_rate": "final success rate", "return_auc": "sample efficiency (return_auc)"}
    fig, axes = panels(keys, lambda k: f"{k[0][0]} {fixed[1]}={k[0][1]}")
    for ax, (setting, metric) in zip(axes, keys):
        runs = settings[setting]
        values = sorted({r[axis] for r in runs}, key=lambda v: TOPOLOGY_ORDER.index(v) if axis == "topology" else v)
        for (policy,), seeds in group(runs, ("policy",)).items():
            xs, bars = [], []
            for i, v in enumerate(values):
                scores = [r[metric] for r in seeds if r[axis] == v and not math.isnan(r.get(metric, math.nan))]
                if scores:
                    xs.append(i)
                    bars.append(ci_bars(scores))
            if bars:
                bars = np.array(bars)
                ax.errorbar(xs, bars[:, 0], yerr=bars[:, 1:].T, marker="o", capsize=3, label=policy)
        ax.set_xticks(range(len(values)), [str(v) for v in values])
        ax.set_xlabel(axis)
        ax.set_ylabel(label[metric])
    axes[0].legend(fontsize=8)
    return save(fig, path)


def figures(root, out_dir=FIGURES, name: str | None = None) -> list[Path]:
    """Write the figures of the finished runs below ``root``; returns their paths."""
    rows = load(root)
    name = name or Path(root).resolve().name
    out = Path(out_dir)
    paths = [curves(rows, out / f"{name}_curves.png"), displacement(rows, out / f"{name}_displacement.png")]
    for axis, stem in (("topology", "topology"), ("n_robots", "robots")):
        if len({r[axis] for r in rows}) > 1:
            paths.append(against(rows, axis, out / f"{name}_{stem}.png"))
    for path in paths:
        print(f"figure: {path}")
    return paths
