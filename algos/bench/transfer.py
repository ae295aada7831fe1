"""Zero-shot transfer: a policy trained on one (n, graph) evaluated, without retraining, on others.

``python -m algos.bench transfer CHECKPOINT [CHECKPOINT ...] --n 3 5 9 17 33 --topologies complete ring star
path random --trials 100``: for each checkpoint and cell, the run's task is built at (n, topology), the policy
is rebuilt for that cell's observation layout and the trained weights are loaded into it. The consensus laws
(ICNN, linear) are defined on any graph and always load; a network whose input is sized by the graph's max
degree (the per-robot FCNN) or by n (the central FCNN) does not fit another graph, and its cell is written as
``N/A`` with the reason, not dropped. Each cell runs ``trials`` seeded episodes of the deterministic mean law
at d = 0; success carries a 95% bootstrap CI over the episodes. With ``--in-place RUNS_CSV`` (run rows of a
sweep, e.g. the ``standard`` one) each cell also gets the mean success of the policies trained in that very
cell, for the comparison. Writes ``transfer.csv`` and a heatmap per (task, policy, trained cell; the mean over
seeds) to ``--out``.

In a sweep, ``transfer.sources`` in the config (the ``standard`` experiment's) makes each run trained in one of
those cells evaluate itself so when it finishes (:func:`transfer_run`, before its rows go to the results store:
checkpoints are not kept there); ``python -m algos.bench transfer --stored DIR`` then gathers those rows.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from omegaconf import OmegaConf  # noqa: E402
from tqdm import tqdm  # noqa: E402

from algos import files  # noqa: E402
from algos.bench import stats  # noqa: E402
from algos.bench.schema import read_runs  # noqa: E402
from algos.bench.settings import transfer_grid  # noqa: E402
from algos.config import CONF_DIR, ConfigError, inside, label_of  # noqa: E402
from algos.envs import make_core  # noqa: E402
from algos.evaluate import EVAL_SEED_OFFSET, batched_config, core_policy, run_episodes  # noqa: E402

GRID = transfer_grid()  # the grid's defaults: algos/conf/sweep.yaml's transfer


def topology_yaml(topology: str) -> Path:
    """The config file of a named graph (``custom`` has no graph of its own to move a run to)."""
    path = CONF_DIR / "topology" / f"{topology}.yaml"
    if topology == "custom" or not path.is_file():
        raise ConfigError(f"unknown topology '{topology}'; valid: {', '.join(GRID.topologies)}")
    return path


def cell_config(cfg, n: int, topology: str):
    """The run's config moved to (n, topology), the topology's keywords from its YAML."""
    graph = OmegaConf.load(topology_yaml(topology))
    return OmegaConf.merge(cfg, {"n_robots": n, "topology": {"kwargs": {}, "adjacency": None, **graph}})


def transfer_cell(state: dict, cfg, n: int, topology: str, trials: int, seed: int) -> dict:
    """Success of the checkpoint's mean law at (n, topology); ``status`` says ``ok`` or why it is N/A."""
    cell = cell_config(cfg, n, topology)
    core = make_core(cell, trials, seed=seed)
    try:
        policy = core_policy(cell, core, core.graph.neighbor_table()[0])
        try:
            policy.load_state_dict(state["policy"])
        except RuntimeError as err:
            return {"status": f"N/A: {mismatch(err)}"}
        ep = run_episodes(core, policy.eval(), np.zeros(core.dim), seed)
    finally:
        core.close()
    lo, hi = stats.bootstrap_ci(ep.success.astype(np.float64), stats.mean)
    return {
        "status": "ok",
        "success": float(ep.success.mean()),
        "success_lo": lo,
        "success_hi": hi,
        "reached": float(ep.reached.mean()),
        "collision_free": float(ep.collision_free.mean()),
        "collisions": float(ep.collisions.mean()),
        "return": float(ep.returns.mean()),
    }


def mismatch(err: RuntimeError) -> str:
    """``mean_head.net.0.weight is [64, 20] trained, [64, 34] here`` from load_state_dict's size-mismatch error."""
    found = re.search(
        r"size mismatch for ([\w.]+): copying a param with shape torch.Size\((\[[^]]*\])\).*?"
        r"current model is torch.Size\((\[[^]]*\])\)",
        str(err),
    )
    if not found:
        return "the trained network does not fit this graph"
    name, trained, here = found.groups()
    return f"the network's input is sized by the graph ({name} is {trained} trained, {here} here)"


def in_place_success(runs_csv: Path | None) -> dict:
    """(task, policy, n, topology) -> mean success@0 of the runs trained there (a sweep's run rows)."""
    if runs_csv is None:
        return {}
    cells: dict[tuple, list[float]] = {}
    for r in read_runs(runs_csv):
        if not math.isnan(r.get("success@0", math.nan)):
            cells.setdefault((r["task"], r["policy"], r["n_robots"], r["topology"]), []).append(r["success@0"])
    return {k: float(np.mean(v)) for k, v in cells.items()}


COLUMNS = [
    "task",
    "policy",
    "trained_n",
    "trained_topology",
    "seed",
    "n_robots",
    "topology",
    "status",
    "success",
    "success_lo",
    "success_hi",
    "reached",
    "collision_free",
    "collisions",
    "return",
    "trials",
    "in_place",
    "trained_in_place_success",
]
STORED = (
    "eval/transfer.csv"  # a sweep run's own transfer rows (``transfer.sources`` in its config; the store keeps them)
)


def checkpoint_rows(
    path: Path, cells, trials: int, trained_in: dict | None = None, bar=None, task_module: str | None = None
) -> list[dict]:
    """One checkpoint on every ``(n, topology)`` of ``cells``: a row per cell (``status`` ``ok`` or why N/A); a
    user's task needs its module named again (``task_module``)."""
    state = files.load_checkpoint(path)
    cfg = batched_config(state, path, task_module)
    policy = label_of(cfg.policy)
    seed = cfg.seed + EVAL_SEED_OFFSET
    rows = []
    for n, topology in cells:
        row = {
            "task": cfg.task.name,
            "policy": policy,
            "trained_n": cfg.n_robots,
            "trained_topology": cfg.topology.name,
            "seed": cfg.seed,
            "n_robots": n,
            "topology": topology,
            "trials": trials,
            **transfer_cell(state, cfg, n, topology, trials, seed),
            "in_place": "yes" if (n, topology) == (cfg.n_robots, cfg.topology.name) else "",
        }
        row["trained_in_place_success"] = (trained_in or {}).get((cfg.task.name, policy, n, topology), math.nan)
        rows.append(row)
        if bar is not None:
            bar.update()
    return rows


def transfer(
    checkpoints,
    n_robots=tuple(GRID.n_robots),
    topologies=tuple(GRID.topologies),
    trials: int = GRID.trials,
    out: Path = Path("transfer"),
    in_place: Path | None = None,
    task_module: str | None = None,
) -> Path:
    """Every checkpoint on every (n, topology) cell: ``out/transfer.csv`` and the heatmaps; returns the CSV."""
    if trials < 1:
        raise ConfigError(f"trials must be >= 1, got {trials}")
    small = [n for n in n_robots if n < 2]
    if small:
        raise ConfigError(f"a team needs n >= 2 robots, got n = {', '.join(map(str, small))}")
    for topology in topologies:  # every argument checked before the first cell runs
        topology_yaml(topology)
    missing = [str(p) for p in checkpoints if not Path(p).is_file()]
    if missing:
        raise ConfigError(f"no checkpoint at {', '.join(missing)}")
    trained_in = in_place_success(in_place)
    cells = [(n, t) for t in topologies for n in n_robots]
    bar = tqdm(total=len(checkpoints) * len(cells), desc="transfer cells", unit="cell")
    rows = [row for path in checkpoints for row in checkpoint_rows(path, cells, trials, trained_in, bar, task_module)]
    bar.close()
    return write(rows, Path(out), list(n_robots), list(topologies))


def write(rows: list[dict], out: Path, n_robots: list[int], topologies: list[str]) -> Path:
    """``out/transfer.csv`` (atomically) and the heatmaps of ``rows``; returns the CSV's path."""
    csv_path = files.write_csv(out / "transfer.csv", rows, COLUMNS)
    for figure in heatmaps(rows, out, n_robots, topologies):
        print(f"figure: {figure}")
    print(f"results: {csv_path}")
    return csv_path


def is_source(spec, n_robots: int, topology: str) -> bool:
    """Whether the cell ``(n_robots, topology)`` is one of the transfer sources ``spec.sources``."""
    return [int(n_robots), str(topology)] in [[int(n), str(t)] for n, t in spec.sources]


def transfer_run(cfg, run_dir: Path) -> Path | None:
    """In a sweep: a finished run whose cell ``[n_robots, topology]`` is one of ``cfg.transfer.sources`` is
    evaluated on the grid of ``cfg.transfer`` into ``run_dir/eval/transfer.csv`` (kept by the results store)."""
    spec = cfg.transfer
    if not is_source(spec, cfg.n_robots, cfg.topology.name):
        return None
    cells = [(n, t) for t in spec.topologies for n in spec.n_robots]
    rows = checkpoint_rows(run_dir / "checkpoints" / files.LAST, cells, spec.trials, task_module=cfg.task.module)
    return files.write_csv(run_dir / STORED, rows, COLUMNS)


def from_store(store: Path, out: Path | None = None, in_place: Path | None = None) -> Path:
    """The transfer rows of every run in a results store (or sweep folder): one CSV and the heatmaps, each
    trained cell's success averaged over its seeds, into ``out`` (default: the store folder itself);
    ``in_place``: run rows to compare with, as in ``transfer``."""
    paths = sorted(Path(store).glob(f"*/{STORED}"))
    if not paths:
        raise files.SchemaError(f"{store}: no run holds {STORED} (a sweep run of a transfer.sources cell writes it)")
    trained_in = in_place_success(in_place)
    rows = []
    for path in paths:
        for _, r in files.read_csv(path, COLUMNS[:8]):
            r = {**r, "trained_n": int(r["trained_n"]), "n_robots": int(r["n_robots"]), "seed": int(r["seed"])}
            for key in ("success", "success_lo", "success_hi"):
                r[key] = float(r[key]) if r.get(key) else math.nan
            r["trained_in_place_success"] = trained_in.get(
                (r["task"], r["policy"], r["n_robots"], r["topology"]), math.nan
            )
            rows.append(r)
    n_robots = sorted({r["n_robots"] for r in rows})
    topologies = [t for t in GRID.topologies if any(r["topology"] == t for r in rows)]
    return write(rows, Path(store if out is None else out), n_robots, topologies)


def heatmaps(rows: list[dict], out: Path, n_robots: list[int], topologies: list[str]) -> list[Path]:
    """One success heatmap (topology x n) per (task, policy, trained cell), the mean over its seeds; N/A cells
    grey and labelled; under a cell's value, in brackets, the success of the policies trained in that cell when
    ``in_place`` rows gave it."""
    paths = []
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["task"], r["policy"], r["trained_n"], r["trained_topology"]), []).append(r)
    for (task, policy, tn, tt), group in groups.items():
        seeds = sorted({r["seed"] for r in group})
        grid = np.full((len(topologies), len(n_robots)), np.nan)
        labels = [["N/A"] * len(n_robots) for _ in topologies]
        for i, topology in enumerate(topologies):
            for j, n in enumerate(n_robots):
                cell = [r for r in group if (r["topology"], r["n_robots"]) == (topology, n) and r["status"] == "ok"]
                if cell:
                    grid[i, j] = np.mean([r["success"] for r in cell])
                    labels[i][j] = f"{grid[i, j]:.2f}" + ("*" if cell[0]["in_place"] else "")
                    here = cell[0]["trained_in_place_success"]  # NaN where no policy was trained in that cell
                    if not cell[0]["in_place"] and not math.isnan(here):
                        labels[i][j] += f"\n({here:.2f})"
        fig, ax = plt.subplots(figsize=(1.1 * len(n_robots) + 2, 0.6 * len(topologies) + 1.6))
        ax.imshow(np.zeros_like(grid), cmap="Greys", vmin=0, vmax=4)  # N/A cells stay light grey
        image = ax.imshow(np.ma.masked_invalid(grid), cmap="viridis", vmin=0, vmax=1)
        for i in range(len(topologies)):
            for j in range(len(n_robots)):
                ax.text(
                    j,
                    i,
                    labels[i][j],
                    ha="center",
                    va="center",
                    fontsize=8,
                    color="black" if np.isnan(grid[i, j]) or grid[i, j] > 0.5 else "white",
                )
        ax.set_xticks(range(len(n_robots)), [str(n) for n in n_robots])
        ax.set_yticks(range(len(topologies)), topologies)
        ax.set_xlabel("robots n")
        seed_text = f"seed {seeds[0]}" if len(seeds) == 1 else f"mean of seeds {', '.join(map(str, seeds))}"
        ax.set_title(
            f"{task} {policy}\ntrained at n={tn} {tt}, {seed_text} (* = trained here; (x) = trained in that cell)",
            fontsize=9,
        )
        fig.colorbar(image, ax=ax, label="success (deterministic)")
        fig.tight_layout()
        path = inside(out, f"transfer_{task}_{policy}_n{tn}_{tt}.png", "a heatmap's name (task, policy, graph)")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
