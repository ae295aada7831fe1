"""``python -m algos.bench figures RUN_DIR``: the paper's figures from a sweep, and those it could not show.

Writes into the sweep folder (``--out DIR`` elsewhere, ``--publish`` into the shipped ``benchmarks/figures/``;
``<name>_*.png``, name: the run folder's):

- ``curves``: return and training success vs env frames per policy, mean over seeds with its
  95 % bootstrap band (the paper's Figure 3), the two panels of each (task, n_robots, topology) side by
  side; a one-iteration run (the untrained law) as a dashed line;
- ``displacement``: success rate vs team displacement, a bar per policy with its 95 % bootstrap
  CI over seeds (Figure 4), for the mean law (a black mark on each bar: the rate of episodes that reached the
  goal without a collision) and, when evaluated, the noisy policy; the legend gives the seeds, the panels'
  titles the trials per seed;
- ``frames_to_threshold``: the fraction of seeds whose training success (its mean over the last 10
  iterations) stays >= 0.9 from each env-frame count on, per policy (seeds reaching it and their IQM in the
  legend);
- ``topology``: final success rate (mean, 95 % CI) and the sample efficiency
  ``return_auc`` (the return averaged over all of training, i.e. the normalised
  area under the learning curve) per policy, against the graph;
- ``robots``: success at d = 0 of the mean law and of the noisy policy, and frames
  to 0.9, per policy against the team size, a panel per (task, graph);
- ``lambda2``: success at d = 0 of the mean law per policy and cell against the cell's algebraic connectivity
  lambda_2 (log axis; a marker per graph, the mean over seeds with its 95 % CI), a panel per task;
- ``aggregate_scores``: marl-eval's aggregate-scores plot of the same runs (:func:`aggregate_scores`).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import matplotlib.lines
import matplotlib.ticker
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from algos.bench import marl_eval, stats  # noqa: E402
from algos.bench.aggregate import EVAL, finished_runs, logged_curve, run_config, run_row  # noqa: E402
from algos.bench.metrics import (  # noqa: E402
    COLLISION_FREE_AT,
    FRAMES_TO,
    STOCHASTIC_AT,
    SUCCESS_AT,
    SUCCESS_THRESHOLD,
    displacement_columns,
)
from algos.bench.metrics import label as metric_label  # noqa: E402
from algos.bench.schema import BUDGET_FREE, policy_rank  # noqa: E402
from algos.config import safe_name  # noqa: E402
from algos.config.validate import build_graph  # noqa: E402
from algos.files import SchemaError, read_csv  # noqa: E402

FIGURES = Path("benchmarks") / "figures"
TOPOLOGY_ORDER = ("complete", "ring", "path", "star", "random", "custom")


MILLIONS = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v / 1e6:g}M")  # env frames on an axis


def load(root) -> list[dict]:
    """Run rows with their learning curve (``curve``: steps, returns) and their evaluation's trials per
    displacement (``trials``, when it recorded them)."""
    rows = []
    for run_dir in finished_runs(root):
        row = run_row(run_dir)
        trials = (
            {cells.get("trials") for _, cells in read_csv(run_dir / EVAL, [])} if (run_dir / EVAL).is_file() else set()
        )
        if len(trials) == 1 and None not in trials and "" not in trials:
            row["trials"] = int(float(trials.pop()))
        row["lambda_2"] = lambda_2(run_config(run_dir)[0])
        for key, column in (("curve", "return"), ("success_curve", "success_rate")):
            curve = logged_curve(run_dir, column)
            if curve is not None:
                row[key] = np.asarray(curve, dtype=np.float64)
        rows.append(row)
    if not rows:
        raise SchemaError(f"{root}: no finished run (a folder with done.json) below it")
    return rows


def lambda_2(cfg: dict) -> float:
    """The algebraic connectivity of a run's graph, rebuilt from its config as training built it (a random graph
    from the run's seed); NaN where the config does not name one."""
    if not (cfg.get("topology") or {}).get("name"):
        return math.nan
    return build_graph(cfg).algebraic_connectivity()


def ci_bars(values) -> tuple[float, float, float]:
    """Mean and the distances to its 95 % bootstrap bounds (for ``errorbar``)."""
    lo, hi = stats.bootstrap_ci(values, stats.mean)
    m = float(np.mean(values))
    return m, m - lo, hi - m


def palette(rows) -> dict:
    """One colour per policy, the same in every panel of a figure (policies in :func:`policy_rank` order)."""
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    policies = sorted({r["policy"] for r in rows}, key=policy_rank)
    return {p: colours[i % len(colours)] for i, p in enumerate(policies)}


def legend(fig, colours: dict, labels: dict | None = None, extra: dict | None = None) -> None:
    """One legend for the whole figure, above its panels: every policy with its colour (under its ``labels``),
    and the ``extra`` marks (label -> (colour, marker))."""
    marks = [(c, "o") for c in colours.values()] + list((extra or {}).values())
    names = [(labels or {}).get(p, p) for p in colours] + list(extra or {})
    handles = [matplotlib.lines.Line2D([], [], color=c, marker=m, ls="none" if m == "_" else "-") for c, m in marks]
    fig.legend(handles, names, loc="upper center", ncol=min(len(names), 7), fontsize=8, frameon=False)


def panels(keys: list[tuple], title, cols: int = 4) -> tuple:
    cols = min(cols, len(keys))
    rows = math.ceil(len(keys) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3 * rows), squeeze=False)
    for ax in axes.flat[len(keys) :]:
        ax.axis("off")
    for ax, key in zip(axes.flat, keys):
        ax.set_title(title(key), fontsize=9)
        ax.grid(alpha=0.3)
    return fig, list(axes.flat)


def panel_order(value) -> tuple:
    """Sort key of one group value: topologies in ``TOPOLOGY_ORDER``, numbers numerically, policies in
    :func:`policy_rank` order, other text by name."""
    if value in TOPOLOGY_ORDER:
        return 0, TOPOLOGY_ORDER.index(value), ""
    if isinstance(value, (int, float)):
        return 1, value, ""
    return 2, *policy_rank(str(value))


def group(rows, by) -> dict:
    out: dict = {}
    for row in rows:
        out.setdefault(tuple(row[c] for c in by), []).append(row)
    return dict(sorted(out.items(), key=lambda kv: tuple(panel_order(k) for k in kv[0])))


def save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.35 / fig.get_figheight()) if fig.legends else None)  # room for it
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def band(values: np.ndarray, resamples: int = 1000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """95% percentile-bootstrap band of the mean over seeds of curves ``values`` ``[seeds, steps]``."""
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, len(values), (resamples, len(values)))].mean(axis=1)
    return np.percentile(means, 2.5, axis=0), np.percentile(means, 97.5, axis=0)


def at_threshold(seeds) -> str:
    """``k/N at 0.9 by <IQM>M``: how many seeds' training success came to stay >= 0.9, and the IQM of when."""
    reached = [r[FRAMES_TO] for r in seeds if not math.isnan(r[FRAMES_TO])]
    by = f" by {stats.iqm(reached) / 1e6:.2f}M (IQM)" if reached else ""
    return f"{len(reached)}/{len(seeds)} at {SUCCESS_THRESHOLD:g}{by}"


def curves(rows, path: Path) -> Path:
    """Return and training success vs env frames per policy: mean over seeds and its 95% CI band (Figure 3).

    A setting's return and success panels sit side by side; the success panel's legend gives how many seeds came
    to stay at 0.9 and by when (IQM), its dotted line the threshold. A policy with one iteration (the untrained
    linear law, ``total_frames=1``) has no curve: its mean over seeds is a dashed line across the panel."""
    settings = group(rows, ("task", "n_robots", "topology"))
    metrics = [m for m in ("curve", "success_curve") if all(m in r for r in rows)]
    keys = [(setting, metric) for setting in settings for metric in metrics]
    fig, axes = panels(keys, lambda k: f"{k[0][0]} n={k[0][1]} {k[0][2]}")
    colours = palette(rows)
    for ax, (setting, metric) in zip(axes, keys):
        for (policy,), seeds in group(settings[setting], ("policy",)).items():
            length = min(len(r[metric]) for r in seeds)
            steps = seeds[0][metric][:length, 0]
            values = np.stack([r[metric][:length, 1] for r in seeds])
            if length == 1:
                ax.axhline(values.mean(), color=colours[policy], ls="--", label=f"{policy} ({len(seeds)}, untrained)")
                continue
            label = f"{policy} ({len(seeds)})"
            if metric == "success_curve" and all(FRAMES_TO in r for r in seeds):
                label += f", {at_threshold(seeds)}"
            ax.plot(steps, values.mean(0), color=colours[policy], label=label)
            lo, hi = band(values)
            ax.fill_between(steps, lo, hi, color=colours[policy], alpha=0.2)
        ax.legend(fontsize=7)  # per panel: its seed counts
        ax.xaxis.set_major_formatter(MILLIONS)
        ax.set_xlabel("env frames")
        ax.set_ylabel("return" if metric == "curve" else "training success")
        if metric == "success_curve":
            ax.axhline(SUCCESS_THRESHOLD, color="grey", ls=":", lw=0.8)  # the frames-to-threshold line
            ax.set_ylim(-0.03, 1.03)
    return save(fig, path)


def trials_text(runs) -> str:
    """``100 trials`` (or ``32-100 trials``) per seed of ``runs``' evaluations; empty when none recorded them."""
    found = sorted({r["trials"] for r in runs if "trials" in r})
    return "" if not found else f"{found[0]} trials" if len(found) == 1 else f"{found[0]}-{found[-1]} trials"


def seeds_text(rows, policy: str, by=("task", "n_robots", "topology")) -> str:
    """``10 seeds`` (or ``5-10 seeds``): the seeds behind each of ``policy``'s bars, over the settings ``by``."""
    found = sorted({len(s) for s in group([r for r in rows if r["policy"] == policy], by).values()})
    return f"{found[0]} seeds" if len(found) == 1 else f"{found[0]}-{found[-1]} seeds"


def displacement(rows, path: Path) -> Path:
    """Success vs team displacement, a bar per policy with its 95% CI over seeds (Figure 4); a panel per mode
    present (the mean law; with the trained noise), a setting's side by side. On each success bar of the mean
    law a black mark: the rate of episodes that reached the goal without a collision (``collision_free@d``,
    mean over seeds). The legend gives each policy's seeds, a panel's title the trials per seed."""
    settings = group([r for r in rows if displacement_columns(r)], ("task", "n_robots", "topology"))
    modes = [(SUCCESS_AT, "deterministic")] + (
        [(STOCHASTIC_AT, "stochastic")] if any(displacement_columns(r, STOCHASTIC_AT) for r in rows) else []
    )
    keys = [(setting, mode) for setting in settings for mode in modes]

    def heading(key) -> str:
        (task, n, topology), (_, mode) = key
        trials = trials_text(settings[key[0]])
        return f"{task} n={n} {topology} ({mode}{', ' + trials if trials else ''})"

    fig, axes = panels(keys, heading)
    colours = palette(rows)
    marked = False
    for ax, (setting, (prefix, _)) in zip(axes, keys):
        policies = group(settings[setting], ("policy",))
        width = 0.8 / max(1, len(policies))
        for k, ((policy,), seeds) in enumerate(policies.items()):
            columns = [c for c in displacement_columns(seeds[0], prefix) if all(c in r for r in seeds)]
            if not columns:
                continue
            ds = [c[len(prefix) :] for c in columns]
            bars = np.array([ci_bars([r[c] for r in seeds]) for c in columns])
            x = np.arange(len(columns)) + (k - (len(policies) - 1) / 2) * width
            ax.bar(x, bars[:, 0], width, yerr=bars[:, 1:].T, capsize=2, color=colours[policy])
            for xi, (value, _, up) in zip(x, bars):  # a zero bar is otherwise not told from a missing one
                ax.text(
                    xi, value + up + 0.02, f"{value:.2f}", ha="center", fontsize=6, rotation=90 * (len(policies) > 3)
                )
            free = [f"{COLLISION_FREE_AT}{d}" for d in ds]
            if prefix == SUCCESS_AT and all(c in r for c in free for r in seeds):
                ax.scatter(x, [np.mean([r[c] for r in seeds]) for c in free], marker="_", s=90, color="k", zorder=3)
                marked = True
            ax.set_xticks(np.arange(len(columns)), ds)
        ax.set_xlabel("displacement [m]")
        ax.set_ylabel("success rate")
        ax.set_ylim(0, 1.05)
    labels = {p: f"{p} ({seeds_text(rows, p)})" for p in colours}
    legend(fig, colours, labels, extra={"reached, no collision": ("k", "_")} if marked else None)
    return save(fig, path)


def reached_by(frames_to: list[float], grid: np.ndarray) -> np.ndarray:
    """Fraction of the seeds whose training success has come to stay >= 0.9 by each env-frame count of ``grid``
    (a seed that never got there counts in the denominator only)."""
    reached = np.sort([f for f in frames_to if not math.isnan(f)])
    return np.searchsorted(reached, grid, side="right") / len(frames_to)


def frames_to_threshold(rows, path: Path) -> Path:
    """Per policy, the fraction of seeds whose training success stays >= 0.9 from each env-frame count on (a step
    curve from 0 to the budget: where it rises is how fast, where it ends how many), ``k/N`` and the IQM over the
    seeds that got there in the legend."""
    settings = group([r for r in rows if FRAMES_TO in r], ("task", "n_robots", "topology"))
    fig, axes = panels(list(settings), lambda k: f"{k[0]} n={k[1]} {k[2]}")
    colours = palette(rows)
    for ax, runs in zip(axes, settings.values()):
        budget = max(r["frames"] for r in runs)
        grid = np.linspace(0, budget, 501)
        for (policy,), seeds in group(runs, ("policy",)).items():
            reached = reached_by([r[FRAMES_TO] for r in seeds], grid)
            ax.step(grid, reached, where="post", color=colours[policy], label=f"{policy}: {at_threshold(seeds)}")
        ax.set_xlim(0, budget)
        ax.set_ylim(-0.03, 1.03)
        ax.xaxis.set_major_formatter(MILLIONS)
        ax.set_xlabel("env frames")
        ax.set_ylabel(f"fraction of seeds at {SUCCESS_THRESHOLD:g} to the end")
        ax.legend(fontsize=7, loc="best")
    legend(fig, colours)
    return save(fig, path)


AGAINST = {  # the metrics of each ``against`` figure, a column of panels each
    "topology": ("success_rate", "return_auc"),
    "n_robots": (f"{SUCCESS_AT}0", f"{STOCHASTIC_AT}0", FRAMES_TO),
}


def against(rows, axis: str, path: Path, columns: tuple[str, ...] | None = None) -> Path:
    """Per policy vs ``axis``: final success rate and sample efficiency against the graph (``topology``); success of
    the mean law and of the noisy policy at d = 0 and frames to 0.9 (the mean over the seeds that reached it, ``k/N``
    written beside) against the team size (``n_robots``), a panel per (task, graph); ``columns``: other run-row
    columns instead (:data:`AGAINST`'s by default), each labelled as the metric table says."""
    fixed = ("task", "n_robots") if axis == "topology" else ("task", "topology")
    settings = group(rows, fixed)
    wanted = AGAINST[axis] if columns is None else columns
    metrics = [m for m in wanted if any(not math.isnan(r.get(m, math.nan)) for r in rows)] or ["success_rate"]
    keys = [(k, metric) for k in settings for metric in metrics]  # a row of panels per setting, a column per metric

    fig, axes = panels(keys, lambda k: f"{k[0][0]} {fixed[1]}={k[0][1]}", cols=len(metrics))
    colours = palette(rows)
    for ax, (setting, metric) in zip(axes, keys):
        runs = settings[setting]
        values = sorted({r[axis] for r in runs}, key=lambda v: TOPOLOGY_ORDER.index(v) if axis == "topology" else v)
        policies = group(runs, ("policy",))
        for k, ((policy,), seeds) in enumerate(policies.items()):
            if metric == FRAMES_TO and policy in BUDGET_FREE:  # an untrained law has no frames to anything
                continue
            dodge = (k - (len(policies) - 1) / 2) * 0.08  # side by side where policies tie (all at 0, say)
            xs, bars = [], []
            for i, v in enumerate(values):
                runs_at = [r for r in seeds if r[axis] == v]
                scores = [r[metric] for r in runs_at if not math.isnan(r.get(metric, math.nan))]
                if scores:
                    xs.append(i + dodge)
                    bars.append(ci_bars(scores))
                    if metric == FRAMES_TO:
                        ax.annotate(f"{len(scores)}/{len(runs_at)}", (i + dodge, bars[-1][0]), fontsize=7)
                elif metric == FRAMES_TO and runs_at and any(FRAMES_TO in r for r in runs_at):  # not reached
                    ax.plot(i + dodge, 0, "x", color=colours[policy])
                    ax.annotate(f"0/{len(runs_at)}", (i + dodge, 0), fontsize=7, color=colours[policy])
            if bars:
                bars = np.array(bars)
                ax.errorbar(xs, bars[:, 0], yerr=bars[:, 1:].T, marker="o", capsize=3, color=colours[policy])
        ax.set_xticks(range(len(values)), [str(v) for v in values])
        ax.set_xlim(-0.5, len(values) - 0.5)  # the side-by-side offsets stay small beside one value too
        ax.set_xlabel(axis)
        ax.set_ylabel(metric_label(metric))
        if "success" in metric:
            ax.set_ylim(-0.05, 1.05)
        elif metric == FRAMES_TO:  # up to the largest training budget of the panel
            trained = [r["frames"] for r in runs if r["policy"] not in BUDGET_FREE]
            if trained:
                ax.set_ylim(0, 1.05 * max(trained))
            else:
                ax.text(0.5, 0.5, "no trained policy", transform=ax.transAxes, ha="center", fontsize=8)
                ax.set_yticks([])
            ax.yaxis.set_major_formatter(MILLIONS)
    legend(fig, colours)
    return save(fig, path)


GRAPH_MARKERS = {"complete": "o", "ring": "s", "path": "^", "star": "*", "random": "D", "custom": "P"}


def against_lambda2(rows, path: Path, metric: str = f"{SUCCESS_AT}0") -> Path:
    """Per task, ``metric`` (the mean law's success at d = 0) of every policy in every (n, graph) cell against the
    cell's lambda_2 (the mean over its seeds' graphs: a random graph differs per seed), the mean over seeds with
    its 95 % CI, a marker per graph, the policies a little apart; lambda_2 on a log axis (consensus time ~ 1 /
    lambda_2)."""
    tasks = group(rows, ("task",))
    fig, axes = panels(list(tasks), lambda k: f"{k[0]}: {metric_label(metric)} vs lambda_2", cols=min(len(tasks), 3))
    colours = palette(rows)
    order = {p: k for k, p in enumerate(colours)}
    for ax, (task,) in zip(axes, tasks):
        for (policy, n, topology), seeds in group(tasks[(task,)], ("policy", "n_robots", "topology")).items():
            scores = [r[metric] for r in seeds if not math.isnan(r.get(metric, math.nan))]
            if not scores:
                continue
            mean, lo, hi = ci_bars(scores)
            dodge = 1.0 + 0.06 * (order[policy] - (len(order) - 1) / 2)  # side by side where policies tie
            x = float(np.mean([r["lambda_2"] for r in seeds])) * dodge
            marker = GRAPH_MARKERS.get(topology, "o")
            ax.errorbar(x, mean, yerr=[[lo], [hi]], marker=marker, color=colours[policy], capsize=2, ms=5, alpha=0.85)
            ax.annotate(f"{n}", (x, mean), textcoords="offset points", xytext=(4, 3), fontsize=6)
        ax.set_xscale("log")
        ax.set_xlabel("lambda_2 of the cell's graph (label: n)")
        ax.set_ylabel(metric_label(metric))
        ax.set_ylim(-0.05, 1.05)
    legend(
        fig, colours, extra={g: ("grey", m) for g, m in GRAPH_MARKERS.items() if any(r["topology"] == g for r in rows)}
    )
    return save(fig, path)


AGGREGATED = (("return", True), ("success_rate", False))  # marl-eval's metrics: (name, min-max normalised)


def aggregate_scores(root, path: Path) -> Path:
    """marl-eval's ``aggregate_scores`` plot, drawn from the same data (the JSON of ``algos.bench export``,
    :func:`algos.bench.marl_eval.score_columns`): per task (marl-eval's environment) and metric - the final return
    min-max normalised per setting as marl-eval normalises it, and the final training success rate - the median,
    IQM, mean and optimality gap over the settings' runs (:func:`algos.bench.stats.aggregate_scores`), a bar
    spanning each policy's 95 % stratified-bootstrap interval with a tick at its estimate; beside each row the
    settings and runs it aggregates."""
    data, _, _ = marl_eval.raw_data(root)
    rows = [
        (env, metric, columns)
        for metric, norm in AGGREGATED
        for env, columns in marl_eval.score_columns(data, metric, norm).items()
    ]
    height = sum(0.8 + 0.35 * len(columns) for *_, columns in rows)
    fig, axes = plt.subplots(len(rows), len(stats.AGGREGATES), figsize=(13, height), squeeze=False)
    colours = palette([{"policy": a} for *_, columns in rows for a in columns])
    for axes_row, (env, metric, columns) in zip(axes, rows):
        algorithms = sorted(columns, key=policy_rank)
        estimates = {a: stats.aggregate_scores(columns[a]) for a in algorithms}
        intervals = {a: stats.aggregate_cis(columns[a]) for a in algorithms}
        for k, ax in enumerate(axes_row):
            for y, algorithm in enumerate(algorithms):
                lo, hi = intervals[algorithm]
                ax.barh(y, hi[k] - lo[k], left=lo[k], height=0.6, color=colours[algorithm], alpha=0.75)
                ax.vlines(estimates[algorithm][k], y - 0.35, y + 0.35, color="k", lw=1.5)
            ax.set_yticks(range(len(algorithms)), algorithms if k == 0 else [""] * len(algorithms), fontsize=7)
            ax.set_title(stats.AGGREGATES[k], fontsize=9)
            ax.grid(alpha=0.3, axis="x")
        label = "normalised return" if dict(AGGREGATED)[metric] else metric.replace("_", " ")
        axes_row[0].set_ylabel(f"{env}\n{label}", fontsize=8)
        settings = columns[algorithms[0]]
        counted = f"{len(settings)} settings x {len(settings[0])} runs"
        axes_row[-1].text(1.03, 0.5, counted, transform=axes_row[-1].transAxes, fontsize=7, va="center")
    return save(fig, path)


def figures(root, out_dir=None, name: str | None = None) -> list[Path]:
    """Write the figures of the finished runs below ``root`` into ``out_dir`` (default: ``root`` itself;
    :data:`FIGURES` to publish); returns their paths."""
    rows = load(root)
    name = safe_name(name or Path(root).resolve().name, "--name")
    out = Path(root if out_dir is None else out_dir)
    paths = [curves(rows, out / f"{name}_curves.png")]
    if any(displacement_columns(r) for r in rows):  # runs that were evaluated
        paths.append(displacement(rows, out / f"{name}_displacement.png"))
    if any(FRAMES_TO in r for r in rows):
        paths.append(frames_to_threshold(rows, out / f"{name}_frames_to_threshold.png"))
    for axis, stem in (("topology", "topology"), ("n_robots", "robots")):
        if len({r[axis] for r in rows}) > 1:
            paths.append(against(rows, axis, out / f"{name}_{stem}.png"))
    cells = {(r["n_robots"], r["topology"]) for r in rows if not math.isnan(r.get(f"{SUCCESS_AT}0", math.nan))}
    if len(cells) > 1:
        paths.append(against_lambda2(rows, out / f"{name}_lambda2.png"))
    try:
        paths.append(aggregate_scores(root, out / f"{name}_aggregate_scores.png"))
    except SchemaError as err:  # marl-eval's layout wants learning curves and the same runs per policy
        print(f"no aggregate-scores figure: {err}")
    for path in paths:
        print(f"figure: {path}")
    return paths
