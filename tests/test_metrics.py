"""Adding a metric is one entry of the metric table (algos/bench/metrics.py) plus its producer: a made-up metric,
logged the way the trainer logs its scalars, reaches the run rows, their schema, the leaderboard in table order and
a figure's label; a made-up family of the evaluation reaches the claims' sections."""

import importlib.util
import sys
from pathlib import Path

import pytest
from test_bench import make_run, read_runs_loose

from algos.bench import figures, metrics
from algos.bench.aggregate import aggregate
from algos.bench.schema import read_runs
from algos.files import SchemaError
from algos.loggers import csv_logger, log_metrics

ROOT = Path(__file__).resolve().parents[1]
SPREAD = metrics.Metric(  # the straggler's final distance: an IQM over seeds with its CI
    "spread",
    "largest error at the end [m]",
    metrics.Logged("train/spread", metrics.final_value),
    (metrics.Summary("iqm", named=True),),
)
TOUCH = metrics.Metric(  # a family: episodes that never touched an item, per displacement
    "untouched@",
    "untouched at d = {d}",
    metrics.Evaluated("untouched_rate"),
    metrics.MEAN_CI,
    rate=True,
    claim=(3, "episodes that touched nothing"),
)


def sweep_with_producers(root: Path) -> Path:
    """icnn and fcnn, 3 seeds each; each run also logs ``train/spread`` (as the trainer logs its scalars) and its
    evaluation writes an ``untouched_rate`` column (as evaluate writes its rates)."""
    for policy, offset in (("icnn", 0.0), ("fcnn", 1.0)):
        for seed in range(3):
            run = make_run(root, policy, seed, returns=[offset + seed] * 2, evaluation=[(0, 1.0), (0.5, 0.5)])
            logger = [csv_logger(run)]
            for step, value in ((100, 9.0), (200, offset + 0.1 * seed)):
                log_metrics(logger, {"train/spread": value}, step)
            lines = (run / "eval" / "eval.csv").read_text().splitlines()
            rows = [f"{line},{0.5 if policy == 'icnn' else 0.25}" for line in lines[1:]]
            (run / "eval" / "eval.csv").write_text("\n".join([lines[0] + ",untouched_rate", *rows]) + "\n")
    return root


def test_a_new_metric_is_one_entry_plus_its_producer(tmp_path, monkeypatch, capsys):
    sweep = sweep_with_producers(tmp_path / "sweep")
    runs_csv, _ = aggregate(sweep, tmp_path / "before")
    assert "spread" not in runs_csv.read_text().splitlines()[0]  # not in the table: not read
    mine = tmp_path / "mine.csv"
    mine.write_text(
        "task,topology,n_robots,policy,algo,frames,seed,return,spread\nformation,complete,3,m,mappo,2,0,1,2\n"
    )
    with pytest.raises(SchemaError, match="column spread: unknown column"):
        read_runs(mine)

    table = list(metrics.METRICS)
    table.insert(2, SPREAD)  # after return_auc
    monkeypatch.setattr(metrics, "METRICS", (*table, TOUCH))
    runs_csv, board_csv = aggregate(sweep, tmp_path / "after", name="after")
    runs = read_runs(runs_csv)  # the schema takes the new columns
    icnn = sorted((r for r in runs if r["policy"] == "icnn"), key=lambda r: r["seed"])
    assert [r["spread"] for r in icnn] == [0.0, 0.1, 0.2]  # the final 10 %: the last of 2 iterations
    assert [r["untouched@0.5"] for r in icnn] == [0.5] * 3
    head = runs_csv.read_text().splitlines()[0].split(",")
    assert head.index("spread") == head.index("return_auc") + 1  # run rows in table order
    assert head[-5:-4] == ["untouched@0.5"]  # the last family, before the provenance
    assert read_runs(mine)[0]["spread"] == 2.0

    board = {r["policy"]: r for r in read_runs_loose(board_csv)}
    assert float(board["icnn"]["spread_iqm"]) == pytest.approx(0.1)  # IQM of 0, 0.1, 0.2 (n // 4 = 0 cut)
    assert (float(board["icnn"]["spread_iqm_lo"]), float(board["icnn"]["spread_iqm_hi"])) == pytest.approx((0, 0.2))
    assert float(board["fcnn"]["untouched@0"]) == 0.25 and board["fcnn"]["untouched_lo@0"] == "0.25"
    columns = list(board["icnn"])
    assert columns.index("spread_iqm") == columns.index("return_auc_iqm_hi") + 1  # the leaderboard in table order
    assert columns.index("untouched_hi@0.5") + 1 == columns.index("collisions")  # last with a CI, then without

    labels = []

    def save(fig, path):  # what the figure shows, instead of its PNG
        labels.extend(ax.get_ylabel() for ax in fig.axes)
        figures.plt.close(fig)

    monkeypatch.setattr(figures, "save", save)
    figures.against(figures.load(sweep), "topology", tmp_path / "unused.png", ("spread",))
    assert "largest error at the end [m]" in labels
    assert metrics.label("untouched@0.5") == "untouched at d = 0.5"

    spec = importlib.util.spec_from_file_location("claims", ROOT / "benchmarks" / "claims.py")
    claims = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(claims)
    monkeypatch.setattr(sys, "argv", ["claims.py", "after", "--dir", str(tmp_path / "after"), "--by", "task"])
    capsys.readouterr()
    claims.main()
    sections = [line for line in capsys.readouterr().out.splitlines() if line.startswith("## Claim (ii)")]
    assert sections == [
        "## Claim (ii): success versus displacement, deterministic (the mean law) (after)",
        "## Claim (ii): success versus displacement, episodes that touched nothing (after)",
    ]


def test_an_unknown_metric_names_the_valid_ones():
    with pytest.raises(KeyError, match=r"no metric 'spread'; valid: return, return_auc, .*success@<metres>"):
        metrics.metric("spread")
