"""Benchmark runner: statistics by hand, aggregation and compare on synthetic run folders, schema errors, sweep skip/resume."""

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from algos_helpers import TINY, sweep_config, tiny_config

from algos.bench import stats
from algos.bench.aggregate import aggregate
from algos.bench.compare import COLUMNS, compare, run_compare
from algos.bench.identity import config_hash, read_done
from algos.bench.marl_eval import export
from algos.bench.schema import read_runs
from algos.files import SchemaError

ROOT = Path(__file__).resolve().parents[1]


def write_metric(path: Path, values, step: int = 100):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{step * (i + 1)},{v}\n" for i, v in enumerate(values)))


def make_run(
    root: Path,
    policy="icnn",
    seed=0,
    returns=(0.0, 1.0),
    success=(0.0, 1.0),
    collisions=(0.0, 0.0),
    fps=(1000.0,),
    evaluation=None,
    topology="complete",
    done=True,
    commit="abc123",
    n_robots=3,
) -> Path:
    """A run folder as ``python -m algos.bench.sweep`` leaves it (config, scalars, eval, done.json)."""
    run = root / f"formation_{policy}_mappo_n{n_robots}_{topology}_s{seed}"
    (run / ".hydra").mkdir(parents=True)
    (run / ".hydra" / "config.yaml").write_text(
        f"task: {{name: formation}}\ntopology: {{name: {topology}}}\nn_robots: {n_robots}\npolicy: {{name: {policy}}}\n"
        f"algo: {{name: mappo}}\nseed: {seed}\nrun_dir: ${{hydra:runtime.output_dir}}\n"
    )
    scalars = run / "csv" / "scalars"
    write_metric(scalars / "train" / "return.csv", returns)
    write_metric(scalars / "train" / "success.csv", success)
    write_metric(scalars / "train" / "collisions.csv", collisions)
    write_metric(scalars / "perf" / "fps.csv", fps)
    (run / "checkpoints").mkdir()
    (run / "checkpoints" / "last.pt").write_bytes(b"")
    if evaluation is not None:
        (run / "eval").mkdir()
        (run / "eval" / "eval.csv").write_text(
            "displacement,success_rate,return,collisions,trials\n"
            + "".join(f"{d},{s},0.0,0.0,10\n" for d, s in evaluation)
        )
    if done:
        (run / "done.json").write_text(
            json.dumps(
                {
                    "config_hash": run.name,
                    "frames": 100 * len(returns),
                    "version": "0.1.0",
                    "commit": commit,
                    "wall_s": 1.0,
                }
            )
        )
    return run


def write_runs_csv(path: Path, rows: list[tuple], policy: str = "mine"):
    path.write_text(
        "task,topology,n_robots,policy,algo,frames,seed,return\n"
        + "".join(f"formation,complete,3,{policy},mappo,2000,{seed},{ret}\n" for seed, ret in rows)
    )
    return path


# --- statistics against hand computations ---------------------------------------------------------------------


def test_iqm_by_hand():
    assert stats.iqm([4, 1, 3, 2]) == 2.5  # drop 1 and 4: mean(2, 3)
    assert stats.iqm([1, 2, 3, 4, 100]) == 3.0  # floor(5/4) = 1 from each end: mean(2, 3, 4)
    assert stats.iqm([1, 2, 3]) == 2.0  # fewer than 4 seeds: the mean
    assert stats.iqm(list(range(8))) == 3.5  # drop 0, 1 and 6, 7


def test_bootstrap_ci_by_hand():
    # mean of 4 draws from {0, 1, 2, 3}: P(sum <= 1) = 5/256 = 2.0 %, P(sum <= 2) = 15/256 = 5.9 %,
    # so the 2.5th percentile is sum 2 (mean 0.5) and, by symmetry, the 97.5th is sum 10 (mean 2.5).
    assert stats.bootstrap_ci([0, 1, 2, 3], stats.mean) == (0.5, 2.5)
    assert stats.bootstrap_ci([0, 1], stats.mean) == (0.0, 1.0)  # all-0 and all-1 resamples have 25 % each
    assert stats.bootstrap_ci([7.0], stats.iqm) == (7.0, 7.0)
    assert stats.bootstrap_ci([0, 1, 2, 3], seed=1) == stats.bootstrap_ci([0, 1, 2, 3], seed=1)


def test_probability_of_improvement_by_hand():
    assert stats.probability_of_improvement([3, 4], [1, 3.5]) == 0.75  # 3 of the 4 pairs
    assert stats.probability_of_improvement([1, 2], [2, 2]) == 0.25  # two ties count one half each
    lo, hi = stats.improvement_ci([3, 4], [1, 3.5])
    assert 0.0 <= lo <= 0.75 <= hi <= 1.0
    assert stats.improvement_ci([5, 6], [1, 2]) == (1.0, 1.0)


def test_rank_test_by_hand():
    # x = 1, 2, 4 against y = 3, 5, 6: x's rank sum 7, its mean 10.5; of the C(6, 3) = 20 splits of the ranks 1-6
    # those 3.5 or more from 10.5 are {1, 2, 3} = 6, {1, 2, 4} = 7, {3, 5, 6} = 14 and {4, 5, 6} = 15: p = 4/20
    assert stats.rank_test([1, 2, 4], [3, 5, 6]) == pytest.approx(0.2)
    # ties: x = 0, 1, 1 against y = 0, 0, 0 pool to midranks 2.5 (four 0s) and 5.5 (two 1s); x's sum 13.5 is 3
    # from 10.5; a split of k 5.5s sums 7.5 + 3k: k = 0 (4 splits) and k = 2 (4) are 3 away, k = 1 (12) is not
    assert stats.rank_test([0, 1, 1], [0, 0, 0]) == pytest.approx(8 / 20)
    assert stats.rank_test([0, 0, 0], [0, 1, 1]) == stats.rank_test([0, 1, 1], [0, 0, 0])  # two-sided
    assert stats.rank_test([4, 5, 6], [1, 2, 3]) == pytest.approx(2 / 20)  # complete separation: the smallest p
    assert stats.rank_test(np.arange(10) + 10, np.arange(5)) == pytest.approx(2 / 3003)  # C(15, 5) = 3003
    assert stats.rank_test([1, 1, 1], [1, 1]) == 1.0  # every split is as far as the one seen


def test_holm_by_hand():
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1: 0.02, 0.03, 0.06, 0.04 -> non-decreasing 0.02, 0.03, 0.06, 0.06
    assert stats.holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert stats.holm([0.5, 0.4]) == pytest.approx([0.8, 0.8])  # 0.4 x 2 = 0.8, then 0.5 x 1 raised to it
    assert stats.holm([0.6, 0.8]) == pytest.approx([1.0, 1.0])  # 0.6 x 2 = 1.2 capped at 1, and 0.8 raised to it
    assert stats.holm([0.2]) == pytest.approx([0.2])  # a family of one is not adjusted


# --- aggregation ---------------------------------------------------------------------------------------------


def test_aggregate_by_hand(tmp_path):
    sweep = tmp_path / "sweep"
    ramp = list(np.linspace(-5, 0, 18))
    for seed, final in enumerate([1.0, 2.0, 3.0, 4.0]):
        # 20 iterations: the final value is the mean of the last 2 (10 %), here final - 1 and final + 1
        make_run(
            sweep,
            "icnn",
            seed,
            returns=ramp + [final - 1, final + 1],
            success=[0.0] * 18 + [0.5 * (seed % 2)] * 2,
            collisions=[1.0] * 20,
            fps=[900.0, 1000.0, 1100.0],
            evaluation=[(0, 1.0), (0.5, 0.25 * seed)],
        )
    make_run(sweep, "fcnn", 0, returns=[2.0, 5.0], commit="def456")
    make_run(sweep, "fcnn", 1, done=False)  # killed: no done.json, left out
    runs_csv, board_csv = aggregate(sweep, tmp_path / "leaderboard")
    runs = read_runs(runs_csv)
    assert len(runs) == 5 and sorted(r["return"] for r in runs if r["policy"] == "icnn") == [1, 2, 3, 4]
    board = {row["policy"]: row for row in read_runs_loose(board_csv)}
    icnn, fcnn = board["icnn"], board["fcnn"]
    assert icnn["seeds"] == "4" and icnn["frames"] == "2000"
    assert float(icnn["return_iqm"]) == 2.5 and float(icnn["return_mean"]) == 2.5
    assert (float(icnn["return_mean_lo"]), float(icnn["return_mean_hi"])) == (1.5, 3.5)  # the hand CI above, + 1
    assert float(icnn["return_auc_iqm"]) == pytest.approx(-2.5 * 18 / 20 + 2.5 * 2 / 20, rel=1e-5)  # ramp mean -2.5
    assert float(icnn["success_rate"]) == 0.25 and float(icnn["collisions"]) == 1.0
    assert float(icnn["success@0"]) == 1.0 and float(icnn["success@0.5"]) == 0.375  # mean of 0, .25, .5, .75
    assert float(icnn["fps"]) == 1000.0 and icnn["commit"] == "abc123" and icnn["resamples"] == str(stats.RESAMPLES)
    assert fcnn["seeds"] == "1" and float(fcnn["return_iqm"]) == float(fcnn["return_iqm_lo"]) == 5.0
    assert fcnn["frames"] == "200" and fcnn["success@0"] == ""


def test_one_leaderboard_of_several_stores(tmp_path):
    """aggregate of several folders (the paper store and its ablation store): every run of each, once; a run
    copied into both counts once; several folders need a name and an output folder."""
    for seed in range(2):
        make_run(tmp_path / "paper", "icnn", seed, evaluation=[(0, 1.0)])
        make_run(tmp_path / "ablation", "icnn_paper", seed, evaluation=[(0, 0.0)])
    make_run(tmp_path / "ablation", "icnn", 0, evaluation=[(0, 1.0)])  # the same run (config hash) as the paper's
    runs_csv, _ = aggregate([tmp_path / "paper", tmp_path / "ablation"], tmp_path / "out", "both")
    assert sorted((r["policy"], r["seed"]) for r in read_runs(runs_csv)) == [
        ("icnn", 0),
        ("icnn", 1),
        ("icnn_paper", 0),
        ("icnn_paper", 1),
    ]
    with pytest.raises(SchemaError, match="aggregating several folders needs --name and --out"):
        aggregate([tmp_path / "paper", tmp_path / "ablation"])


def read_runs_loose(path):
    import csv

    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_marl_eval_export(tmp_path):
    make_run(tmp_path, "icnn", 3, returns=[1.0, 2.0], evaluation=[(0.2, 0.5)])
    make_run(tmp_path, "linear", 0, returns=[1.0], success=[0.0])  # evaluation-only: no learning curve
    data = json.loads(export(tmp_path, tmp_path / "out.json").read_text())
    assert [list(algos) for algos in data["formation"].values()] == [["icnn_mappo"]]  # the one-iteration run left out
    run = data["formation"]["complete_n3_f200"]["icnn_mappo"]["run_3"]
    assert run["step_1"] == {"step_count": 200, "return": [2.0], "success_rate": [1.0]}
    # marl-eval's DiagnoseData wants the steps' metrics in absolute_metrics, no others (tests/test_plugins.py)
    assert run["absolute_metrics"] == {"return": [2.0], "success_rate": [1.0]}


@pytest.mark.slow
def test_figures(tmp_path):
    from algos.bench.figures import figures

    for policy in ("icnn", "fcnn"):
        for topology in ("complete", "path"):
            for seed in (0, 1):
                make_run(tmp_path / "sweep", policy, seed, topology=topology, evaluation=[(0, 1.0), (0.5, 0.5 * seed)])
    for seed in (0, 1):  # the untrained law: one iteration, no curve (a dashed line in the curves figure)
        make_run(tmp_path / "sweep", "linear", seed, returns=(0.5,), success=(0.0,), evaluation=[(0, 0.0), (0.5, 0.0)])
    paths = figures(tmp_path / "sweep", tmp_path / "figures")
    assert [p.name for p in paths] == [
        "sweep_curves.png",
        "sweep_displacement.png",
        "sweep_frames_to_threshold.png",
        "sweep_topology.png",
        "sweep_lambda2.png",
        "sweep_aggregate_scores.png",
    ]
    assert all(p.stat().st_size > 1000 for p in paths)
    for seed in (0, 1):  # the same grid at n = 5 too: the figure against the team size
        make_run(tmp_path / "sweep", "icnn", seed, n_robots=5, success=(0.0, 0.95), evaluation=[(0, 0.5)])
    paths = figures(tmp_path / "sweep", tmp_path / "figures")
    assert [p.name for p in paths][-4:] == [
        "sweep_topology.png",
        "sweep_robots.png",
        "sweep_lambda2.png",
        "sweep_aggregate_scores.png",
    ]
    from algos.bench.figures import lambda_2

    assert lambda_2({"topology": {"name": "path"}, "n_robots": 5, "seed": 0}) == pytest.approx(
        2 - 2 * math.cos(math.pi / 5)
    )
    assert lambda_2({"topology": {"name": "complete"}, "n_robots": 5, "seed": 0}) == pytest.approx(5.0)


# --- compare -------------------------------------------------------------------------------------------------


def test_compare_by_hand(tmp_path, capsys):
    board = write_runs_csv(tmp_path / "board_runs.csv", [(0, 4.0), (1, 5.5), (2, 6.0)], policy="icnn")
    mine = write_runs_csv(tmp_path / "mine.csv", [(0, 5.0), (1, 6.0)])
    rows = compare(mine, [board])
    assert len(rows) == 1 and rows[0]["method"] == "mine/mappo" and rows[0]["baseline"] == "icnn/mappo"
    assert rows[0]["p_improvement"] == pytest.approx(3.5 / 6)  # 5>4, 6>4, 6>5.5, 6=6 (1/2) of 6 pairs
    assert rows[0]["baseline_iqm"] == pytest.approx(15.5 / 3) and rows[0]["method_iqm"] == 5.5  # < 4 seeds: means
    out = run_compare(mine, [board], "return", None)
    assert "P(method > baseline)" in capsys.readouterr().out
    with pytest.raises(SchemaError, match=r"mine\.csv: no column 'success@7'; its metric columns: return$"):
        compare(mine, [board], "success@7")
    assert out.read_text().splitlines()[0].split(",") == COLUMNS


def test_compare_holm_counts_each_test_once(tmp_path):
    """A leaderboard against itself lists each pair in both orders and each method against itself: Holm's family
    is the distinct tests, here icnn against fcnn on two graphs (exact p 2/20 each, so 0.2 adjusted)."""
    board = tmp_path / "board_runs.csv"
    board.write_text(
        "task,topology,n_robots,policy,algo,frames,seed,return\n"
        + "".join(
            f"formation,{graph},3,{policy},mappo,2000,{s},{base + s}\n"
            for graph in ("complete", "ring")
            for policy, base in (("icnn", 10.0), ("fcnn", 0.0))
            for s in range(3)
        )
    )
    rows = {(r["topology"], r["method"], r["baseline"]): r for r in compare(board, [board])}
    for graph in ("complete", "ring"):
        for pair in (("icnn/mappo", "fcnn/mappo"), ("fcnn/mappo", "icnn/mappo")):
            assert rows[(graph, *pair)]["p_value"] == pytest.approx(0.1)
            assert rows[(graph, *pair)]["p_holm"] == pytest.approx(0.2)
        itself = rows[(graph, "icnn/mappo", "icnn/mappo")]
        assert itself["p_value"] == itself["p_holm"] == 1.0  # no test: outside the family


def test_compare_meets_the_untrained_law_at_every_budget(tmp_path):
    """The linear law's mean has no trainable parameter: its one-iteration rows stand for every budget of their
    (task, topology, n), unless it has rows at that budget."""
    board = tmp_path / "board_runs.csv"
    board.write_text(
        "task,topology,n_robots,policy,algo,frames,seed,return\n"
        + "".join(f"formation,ring,3,icnn,mappo,6000,{s},{2.0 + s}\n" for s in range(3))
        + "".join(f"formation,ring,3,linear,mappo,100,{s},1.0\n" for s in range(3))
        + "formation,path,3,icnn,mappo,6000,0,1.0\n"  # another graph: no linear row to meet
    )
    rows = compare(board, [board])
    pairs = {(r["topology"], r["frames"], r["method"], r["baseline"]): r for r in rows}
    assert pairs[("ring", 6000, "icnn/mappo", "linear/mappo")]["p_improvement"] == 1.0
    assert ("path", 6000, "icnn/mappo", "linear/mappo") not in pairs
    assert ("ring", 100, "linear/mappo", "icnn/mappo") not in pairs  # trained rows stand for their own budget only


def test_compare_needs_a_shared_setting(tmp_path):
    board = write_runs_csv(tmp_path / "board_runs.csv", [(0, 1.0)], policy="icnn")
    mine = tmp_path / "mine.csv"
    mine.write_text("task,topology,n_robots,policy,algo,frames,seed,return\nformation,ring,6,mine,mappo,2000,0,1.0\n")
    with pytest.raises(SchemaError, match="no setting .* in common.*formation ring 6 2000.*formation complete 3 2000"):
        compare(mine, [board])


# --- schema errors -------------------------------------------------------------------------------------------

HEADER = "task,topology,n_robots,policy,algo,frames,seed,return"


@pytest.mark.parametrize(
    "text,message",
    [
        (
            "task,topology,n_robots,policy,algo,frames,seed\nformation,ring,3,icnn,mappo,100,0\n",
            "missing column.*return",
        ),
        (f"{HEADER}\nformation,ring,3,icnn,mappo,100,0,high\n", r"row 2, column return: expected a number, got 'high'"),
        (f"{HEADER}\nformation,ring,3,icnn,mappo,100,0,1\nformation,ring,3,icnn,mappo,100,x,1\n", "row 3, column seed"),
        (f"{HEADER},success_rate\nformation,ring,3,icnn,mappo,100,0,1,1.5\n", r"row 2, column success_rate: a rate"),
        (f"{HEADER},score\nformation,ring,3,icnn,mappo,100,0,1,2\n", "column score: unknown column; valid: task"),
        (
            f"{HEADER}\nformation,ring,3,icnn,mappo,100,0,1\nformation,ring,3,icnn,mappo,100,0,2\n",
            "row 3, column seed: seed 0 repeats row 2",
        ),
        (f"{HEADER}\nformation,ring,3,icnn,mappo,100,0\n", "row 2: 7 fields, header has 8"),
        (f"{HEADER}\n,ring,3,icnn,mappo,100,0,1\n", "row 2, column task: empty"),
    ],
)
def test_run_csv_errors_name_file_row_column(tmp_path, text, message):
    path = tmp_path / "mine.csv"
    path.write_text(text)
    with pytest.raises(SchemaError, match=message) as err:
        read_runs(path)
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)


def test_run_folder_errors_name_file_row_column(tmp_path):
    run = make_run(tmp_path / "a", evaluation=[(0, 1.0), (0.5, 0.5)])
    (run / "eval" / "eval.csv").write_text("displacement,success_rate\n0,1.0\n0.5,lots\n")
    with pytest.raises(SchemaError, match=r"eval\.csv, row 3, column success_rate: expected a number, got 'lots'"):
        aggregate(tmp_path / "a", tmp_path / "out")
    run = make_run(tmp_path / "b")
    (run / "csv" / "scalars" / "train" / "return.csv").write_text("100,1.0\n200,nan?\n")
    with pytest.raises(SchemaError, match=r"return\.csv, row 2, column value"):
        aggregate(tmp_path / "b", tmp_path / "out")
    run = make_run(tmp_path / "c")
    (run / "done.json").write_text('{"config_hash": "x"}')
    with pytest.raises(SchemaError, match=r"done\.json: missing key frames"):
        aggregate(tmp_path / "c", tmp_path / "out")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_cli_error_is_one_line(tmp_path):
    bad = tmp_path / "mine.csv"
    bad.write_text("task\nformation\n")
    out = subprocess.run(
        [sys.executable, "-m", "algos.bench", "compare", str(bad), "--leaderboard", str(bad)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        f"error: {bad}: missing column(s) topology, n_robots, policy, algo, frames, seed, return; header is task"
    ]


# --- the sweep runner ----------------------------------------------------------------------------------------


def test_run_or_skip_skips_resumes_and_refuses_another_config(tmp_path, capsys):
    from algos.bench.sweep import run_or_skip
    from algos.config import ConfigError

    cfg = sweep_config(tmp_path, "total_frames=200")
    assert run_or_skip(cfg)["action"] == "trained"
    done = read_done(tmp_path)
    assert done["config_hash"] == config_hash(cfg) and done["frames"] == 200
    last = tmp_path / "checkpoints" / "last.pt"
    stamp = last.stat().st_mtime_ns
    assert run_or_skip(sweep_config(tmp_path, "total_frames=200", "progress=true"))["action"] == "skipped"
    assert last.stat().st_mtime_ns == stamp  # execution-only keys do not change the hash
    (tmp_path / "done.json").unlink()  # as if killed after its last checkpoint
    assert run_or_skip(sweep_config(tmp_path, "total_frames=200"))["action"] == "resumed"
    assert read_done(tmp_path)["config_hash"] == done["config_hash"]
    finished = read_done(tmp_path)
    bigger = sweep_config(tmp_path, "total_frames=300")  # another config: another run, never trained over this one
    with pytest.raises(ConfigError, match=rf"holds a run of another config \({done['config_hash']}; this job's is"):
        run_or_skip(bigger)
    assert read_done(tmp_path) == finished


@pytest.mark.slow
def test_multirun_sweep_skips_finished_runs(tmp_path):
    cmd = [
        sys.executable,
        "-m",
        "algos.bench.sweep",
        "+experiment=smoke",
        "hydra/launcher=basic",
        *TINY,
        "total_frames=100",
        "algo.epochs=1",
        "evaluate=false",
        "policy=icnn,fcnn",
        "topology=complete",
        "seed=0",
        f"hydra.sweep.dir={tmp_path}",
    ]
    first = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr[-2000:]
    assert "[sweep] 2/2 jobs ended" in first.stdout and first.stdout.count(": trained in") == 2
    # the time left: the other job at the first's wall time (one side by side: the basic launcher), then none
    assert re.search(r"\[sweep\] 1/2 jobs ended \| .*: trained in [\d.]+ s \| ~[\d.]+ (s|min|h) left\n", first.stdout)
    assert re.search(r"\[sweep\] 2/2 jobs ended \| .*: trained in [\d.]+ s\n", first.stdout)
    stamps = {p: p.stat().st_mtime_ns for p in tmp_path.glob("*/checkpoints/last.pt")}
    assert len(stamps) == 2
    done = [json.loads(p.read_text()) for p in tmp_path.glob("*/done.json")]
    assert len(done) == 2 and all(d["cpu_s"] > 0 and d["wall_s"] > 0 for d in done)  # the budget's CPU time
    second = subprocess.run(
        [c if c != "policy=icnn,fcnn" else "policy=icnn" for c in cmd], cwd=ROOT, capture_output=True, text=True
    )
    assert second.returncode == 0, second.stderr[-2000:]
    assert second.stdout.count(": skipped in") == 1
    assert "[sweep] 1/1 jobs ended" in second.stdout  # its own count: the first session's files are gone
    # the closing line counts this sweep's jobs, and the folder's runs apart
    assert "1/1 jobs of this sweep done, 0 failed, 2 runs with a done.json in the folder" in second.stdout
    assert len(list(tmp_path.glob("progress-*.log"))) == len(list(tmp_path.glob("sweep-*.json"))) == 1
    assert stamps == {p: p.stat().st_mtime_ns for p in tmp_path.glob("*/checkpoints/last.pt")}


# --- the README's claim tables (benchmarks/claims.py) -----------------------------------------------------------


def test_claims_tables_by_hand(tmp_path, monkeypatch):
    import importlib.util

    spec = importlib.util.spec_from_file_location("claims", ROOT / "benchmarks" / "claims.py")
    claims = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(claims)
    sweep = tmp_path / "sweep"
    for seed in range(3):  # complete: icnn above fcnn in every seed; path: the same returns (a tie)
        make_run(sweep, "icnn", seed, returns=[10.0 + seed] * 2, success=[1.0, 1.0], evaluation=[(0, 1.0), (0.5, 0.5)])
        make_run(sweep, "fcnn", seed, returns=[float(seed)] * 2, evaluation=[(0, 0.5), (0.5, 0.0)])
        make_run(sweep, "icnn", seed, returns=[float(seed)] * 2, topology="path", evaluation=[(0, 0.5), (0.5, 0.5)])
        make_run(
            sweep,
            "fcnn",
            seed,
            returns=[float(seed)] * 2,
            success=[0.0, 0.0],
            topology="path",
            evaluation=[(0, 0.5), (0.5, 0.5)],
        )
    runs_csv, board_csv = aggregate(sweep, tmp_path / "leaderboard")
    table = claims.sample_efficiency(runs_csv)
    assert table.startswith("| task | topology | n | icnn | fcnn | P(icnn > fcnn); p (Holm) |")
    # 3 seeds a side: the exact rank test's smallest p is 2/20, Holm over the table's two cells doubles it
    assert "| formation | complete | 3 | 11 [10, 12] | 1 [0, 2] | 1 [1, 1]; p 0.1 (0.2) |" in table
    assert "| formation | path | 3 | 1 [0, 2] | 1 [0, 2] | 0.5 [0.0556, 0.944]; p 1 (1) |" in table
    assert "vs fcnn: 0 wins, 2 ties, 0 losses (1, 1, 0 by the CI alone)" in table
    rows = claims.displacement(board_csv, "n_robots")
    assert "| formation | 3 | icnn | 2 | 0.75 | 0.50 | +0.25 |" in rows  # (1 + 0.5) / 2 and (0.5 + 0.5) / 2
    assert "| formation | 3 | fcnn | 2 | 0.50 | 0.25 | +0.25 |" in rows
    assert rows.index("| icnn |") < rows.index("| fcnn |")
    better = claims.improvement(runs_csv, "success@", "icnn")  # icnn's success above fcnn's in every seed
    assert "| formation | complete | 3 | fcnn | 1 [1, 1]; p 0.1 (0.4) | 1 [1, 1]; p 0.1 (0.4) |" in better  # 4 cells
    assert "| formation | path | 3 | fcnn | 0.5 [0.5, 0.5]; p 1 (1) | 0.5 [0.5, 0.5]; p 1 (1) |" in better
    frames = claims.frames_to_threshold(board_csv)  # icnn on the complete graph at 0.9 from its first iteration
    assert "| formation | complete | 3 | icnn | 3 of 3 | 100 [100, 100] |" in frames
    assert "| formation | path | 3 | fcnn | 0 of 3 | not reached |" in frames
    judged = claims.verdicts(runs_csv, "icnn")  # icnn drops 1.0 -> 0.5 on the complete graph; a tie on the path
    assert "| (i) P(icnn > baseline), return_auc; p (Holm) |" in judged and "at 0.5 m; p (Holm) | (ii) |" in judged
    assert "| 1 [1, 1]; p 0.1 (0.4) | 3 of 3 / 0 of 3 | tie (yes by the CI alone) | 1.00 -> 0.50: +0.50" in judged
    assert judged.rstrip().endswith("| 0.5 [0.5, 0.5]; p 1 (1) | no: not ahead at 0.5 m |")
    assert "| 1 [1, 1]; p 0.1 (0.4) | no: icnn drops |" in judged
    for seeds, p, first, second, third in (  # 4 tests in the family: 5 seeds a side pass Holm (4 x 2/252), 3 do not
        (5, "0.0079 (0.032)", "yes", "yes", "ahead, no drop"),
        (
            3,
            "0.1 (0.4)",
            "tie (yes by the CI alone)",
            "no: ahead at 1 m by the CI alone",
            "no: ahead at 1 m by the CI alone",
        ),
    ):
        sweep = tmp_path / f"verdicts{seeds}"
        for seed in range(seeds):  # complete: icnn keeps 1.0, fcnn falls 0.8 -> 0.2; path: fcnn fails at d = 0 already
            make_run(sweep, "icnn", seed, returns=[5.0 + seed] * 2, evaluation=[(0, 1.0), (1, 1.0)])
            make_run(sweep, "fcnn", seed, returns=[float(seed)] * 2, evaluation=[(0, 0.8), (1, 0.2)])
            make_run(sweep, "icnn", seed, returns=[float(seed)] * 2, topology="path", evaluation=[(0, 1.0), (1, 1.0)])
            make_run(sweep, "fcnn", seed, returns=[9.0 + seed] * 2, topology="path", evaluation=[(0, 0.0), (1, 0.0)])
        aggregate(sweep, tmp_path / f"verdicts{seeds}_board", name="v")
        judged = claims.verdicts(tmp_path / f"verdicts{seeds}_board" / "v_runs.csv", "icnn")
        none = f"0 of {seeds} / 0 of {seeds}"
        assert (
            f"| formation | complete | 3 | fcnn | 1 [1, 1]; p {p} | {none} | {first} | 1.00 -> 1.00: +0.00 [+0.00, +0.00] "
            f"| 0.80 -> 0.20: +0.60 [+0.60, +0.60] | 1 [1, 1]; p {p} | {second} |" in judged
        )
        assert (
            f"| formation | path | 3 | fcnn | 0 [0, 0]; p {p} | {none} | {first.replace('yes', 'reversed')} |" in judged
        )
        assert judged.rstrip().endswith(f"| 0.00 -> 0.00: +0.00 [+0.00, +0.00] | 1 [1, 1]; p {p} | {third} |")
    out = tmp_path / "claims.md"  # the command writes what it prints, under the line that made it
    argv = ["v", "--dir", str(tmp_path / "verdicts3_board"), "--by", "task", "--out", str(out)]
    monkeypatch.setattr(sys, "argv", ["claims.py", *argv])
    claims.main()
    text = out.read_text()
    assert text.startswith(f"<!-- made by: python benchmarks/claims.py {' '.join(argv)} -->\n\n## Claim (i)")
    assert judged in text and text.count("## ") == 3  # (i), (ii) for the mean law (no other family), the verdict


def test_frames_to_threshold_by_hand(tmp_path):
    """Frames until the training success (the mean of the last ``window`` iterations) first stays >= 0.9 to the
    end; a chance dip inside the window does not reset it; seeds that never get there are counted."""
    import csv as csv_module

    from algos.bench.metrics import frames_to_threshold

    steps = [100, 200, 300, 400, 500, 600]
    dip = list(zip(steps, [0.0, 1.0, 1.0, 0.84, 1.0, 1.0]))
    assert frames_to_threshold(dip, window=1) == 500  # one iteration: the dip at 400 resets it
    assert frames_to_threshold(dip, window=3) == 400  # (1 + 1 + 0.84) / 3 = 0.95 at 400, and after
    big = list(zip([*steps, 700], [0.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0]))  # a dip the mean does not hide
    assert frames_to_threshold(big, window=3) == 700  # 0.83 from 400 to 600: the window must pass it
    assert math.isnan(frames_to_threshold(list(zip(steps, [0.95, 0.95, 0.95, 0.95, 0.95, 0.0])), window=3))
    for seed, success in enumerate(([1.0, 1.0, 1.0], [0.0, 0.0, 0.0])):
        make_run(tmp_path / "sweep", "icnn", seed, returns=[1.0, 2.0, 3.0], success=list(success))
    runs_csv, board_csv = aggregate(tmp_path / "sweep", tmp_path / "out")
    runs = {r["seed"]: r for r in read_runs(runs_csv)}
    assert runs[0]["frames_to_0.9"] == 100 and math.isnan(runs[1]["frames_to_0.9"])
    board = next(csv_module.DictReader(open(board_csv)))
    assert board["seeds_reaching_0.9"] == "1" and float(board["frames_to_0.9_iqm"]) == 100.0
    from algos.bench.figures import reached_by  # the figure's curve: a seed that never got there stays out

    grid = np.array([0, 99, 100, 299, 300, 10_000])
    assert reached_by([100.0, 300.0, math.nan, 300.0], grid).tolist() == [0, 0, 0.25, 0.25, 0.75, 0.75]


def test_success_at_d_averages_directions(tmp_path):
    run = make_run(tmp_path / "sweep", "icnn", 0, evaluation=[(0, 1.0)])
    (run / "eval" / "eval.csv").write_text(
        "displacement,direction_deg,success_rate\n0,0,1.0\n0.5,0,1.0\n0.5,90,0.5\n0.5,180,0.0\n0.5,270,0.5\n"
    )
    runs_csv, _ = aggregate(tmp_path / "sweep", tmp_path / "out")
    row = read_runs(runs_csv)[0]
    assert row["success@0"] == 1.0 and row["success@0.5"] == 0.5


def test_modes_first_ten_trials_and_success_cis(tmp_path):
    """eval.csv rows per mode: success@d from the mean law, success10@d from its first 10 trials,
    stochastic_success@d from the noisy policy; the leaderboard gives each a mean over seeds with a 95% CI."""
    for seed, (det, first10, noisy) in enumerate([(1.0, 1.0, 0.5), (0.6, 0.4, 0.3), (0.8, 0.9, 0.1)]):
        run = make_run(tmp_path / "sweep", "icnn", seed, evaluation=[(0, 1.0)])
        (run / "eval" / "eval.csv").write_text(
            "mode,displacement,direction_deg,success_rate,success_rate_10\n"
            f"deterministic,0.5,0,{det},{first10}\ndeterministic,0.5,180,{det},{first10}\n"
            f"stochastic,0.5,0,{noisy},{noisy}\nstochastic,0.5,180,{noisy},{noisy}\n"
        )
    runs_csv, board_csv = aggregate(tmp_path / "sweep", tmp_path / "out")
    rows = sorted(read_runs(runs_csv), key=lambda r: r["seed"])
    assert [(r["success@0.5"], r["success10@0.5"], r["stochastic_success@0.5"]) for r in rows] == [
        (1.0, 1.0, 0.5),
        (0.6, 0.4, 0.3),
        (0.8, 0.9, 0.1),
    ]
    import csv

    line = next(csv.DictReader(board_csv.open()))
    assert math.isclose(float(line["success@0.5"]), 0.8) and math.isclose(float(line["stochastic_success@0.5"]), 0.3)
    assert float(line["success_lo@0.5"]) <= 0.8 <= float(line["success_hi@0.5"])
    assert 0.6 <= float(line["success_lo@0.5"]) and float(line["success_hi@0.5"]) <= 1.0  # within the seeds' range
    assert float(line["stochastic_success_lo@0.5"]) <= 0.3 <= float(line["stochastic_success_hi@0.5"])


def test_transfer_across_team_size_and_graph(tmp_path):
    """The consensus law loads on every (n, graph); the per-robot FCNN, sized by the max degree, is N/A where
    that differs (said, not dropped); in the trained cell transfer gives the displacement evaluation's d = 0."""
    import csv

    from algos.bench.transfer import transfer
    from algos.config import ConfigError
    from algos.evaluate import evaluate_checkpoint
    from algos.trainer import Trainer

    paths = {}
    for policy in ("icnn", "fcnn"):
        Trainer(tiny_config(tmp_path / policy, f"policy={policy}", "total_frames=100")).train()
        paths[policy] = tmp_path / policy / "checkpoints" / "last.pt"
    out = transfer(list(paths.values()), n_robots=[3, 4], topologies=["complete", "ring"], trials=4, out=tmp_path / "t")
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 8
    icnn = [r for r in rows if r["policy"] == "icnn"]
    assert all(
        r["status"] == "ok" and float(r["success_lo"]) <= float(r["success"]) <= float(r["success_hi"]) for r in icnn
    )
    na = [(r["n_robots"], r["topology"]) for r in rows if r["policy"] == "fcnn" and r["status"].startswith("N/A")]
    assert na == [("4", "complete")]  # max degree 3 instead of 2; the 4-ring keeps 2
    here = next(r for r in icnn if r["in_place"] == "yes")
    assert (here["n_robots"], here["topology"]) == ("3", "complete")
    evaluated = evaluate_checkpoint(paths["icnn"], [0.0], 4, tmp_path / "e", video=False)[0]
    assert float(here["success"]) == evaluated["success_rate"] and math.isclose(
        float(here["return"]), evaluated["return"], rel_tol=1e-5
    )
    assert len(list((tmp_path / "t").glob("transfer_*.png"))) == 2
    for bad, message in (  # every argument is checked before the first cell runs: nothing is written
        ({"n_robots": [3, 1]}, r"a team needs n >= 2 robots, got n = 1$"),
        ({"topologies": ["ring", "hex"]}, r"unknown topology 'hex'; valid: complete, ring, star, path, random$"),
        ({"checkpoints": [paths["icnn"], tmp_path / "none.pt"]}, r"no checkpoint at .*none\.pt$"),
    ):
        args = {"checkpoints": [paths["icnn"]], "n_robots": [3], "topologies": ["ring"], "out": tmp_path / "bad"}
        with pytest.raises(ConfigError, match=message):
            transfer(**{**args, **bad})
        assert not (tmp_path / "bad").exists()


def test_sweep_runs_of_source_cells_transfer_and_the_store_keeps_it(tmp_path):
    """``transfer.sources``: a run trained in a source cell evaluates itself on the transfer grid before it is
    marked done, a run elsewhere does not; the store keeps the rows, ``--stored`` gathers them, the seeds of a
    trained cell averaged in one heatmap; unset, the key leaves the config hash as it was."""
    import csv

    from omegaconf import OmegaConf

    from algos.bench.settings import validate_sweep
    from algos.bench.sweep import run_or_skip
    from algos.bench.transfer import from_store
    from algos.config import ConfigError

    spec = "transfer={sources:[[3,complete]],n_robots:[3,4],topologies:[%s],trials:3}"
    grid = [
        spec % "complete,star",
        f"store={tmp_path / 'store'}",
        "total_frames=100",
        "evaluate=false",
    ]
    for name, extra in (("s0", ["seed=0"]), ("s1", ["seed=1"]), ("ring", ["topology=ring", "n_robots=4"])):
        assert run_or_skip(sweep_config(tmp_path / "runs" / name, *grid, *extra))["action"] == "trained"
    stored = sorted(p.parent.parent.name for p in (tmp_path / "store").glob("*/eval/transfer.csv"))
    assert stored == ["s0", "s1"]  # (4, ring) is no source cell
    rows = list(csv.DictReader((tmp_path / "store" / "s0" / "eval" / "transfer.csv").open()))
    assert [(r["n_robots"], r["topology"], r["status"]) for r in rows] == [
        ("3", "complete", "ok"),
        ("4", "complete", "ok"),
        ("3", "star", "ok"),
        ("4", "star", "ok"),
    ]
    out = from_store(tmp_path / "store", tmp_path / "t")
    assert len(list(csv.DictReader(out.open()))) == 8
    assert [p.name for p in (tmp_path / "t").glob("transfer_*.png")] == ["transfer_formation_icnn_n3_complete.png"]
    plain = OmegaConf.to_container(sweep_config(tmp_path), resolve=True)
    assert config_hash(plain) == config_hash({k: v for k, v in plain.items() if k != "transfer"})
    with pytest.raises(ConfigError, match="unknown transfer.topologies entry 'grid'; valid: complete"):
        validate_sweep(sweep_config(tmp_path / "bad", spec % "complete,grid"))


def test_fairness_choice_by_hand(tmp_path, monkeypatch):
    """benchmarks/fairness.py: per policy the (init_std, lr) with the best success@0 averaged over the tasks,
    ties broken by return_auc over each task's best; a setting missing a task is not a candidate."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("fairness", ROOT / "benchmarks" / "fairness.py")
    fairness = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "fairness", fairness)  # its dataclass looks its module up
    spec.loader.exec_module(fairness)
    cases = [  # policy, task, init_std, lr, success@0, return
        ("icnn", "a", 0.1, 3e-3, 1.0, 5.0),
        ("icnn", "b", 0.1, 3e-3, 0.5, 5.0),  # mean 0.75
        ("icnn", "a", 0.3, 3e-3, 1.0, 9.0),
        ("icnn", "b", 0.3, 3e-3, 0.5, 9.0),  # mean 0.75, higher auc: chosen
        ("icnn", "a", 1.0, 3e-3, 1.0, 1.0),  # only one task: not a candidate
        ("fcnn", "a", 0.1, 3e-4, 0.2, 1.0),
        ("fcnn", "b", 0.1, 3e-4, 0.4, 1.0),  # mean 0.3: chosen
        ("fcnn", "a", 0.3, 3e-4, 0.0, 9.0),
        ("fcnn", "b", 0.3, 3e-4, 0.5, 9.0),  # mean 0.25
    ]
    for k, (policy, task, std, lr, success, ret) in enumerate(cases):
        run = make_run(tmp_path / "search", policy, k, returns=[ret, ret], evaluation=[(0, success)])
        (run / ".hydra" / "config.yaml").write_text(
            f"task: {{name: {task}}}\ntopology: {{name: complete}}\nn_robots: 3\n"
            f"policy: {{name: {policy}, init_std: {std}}}\nalgo: {{name: mappo, lr: {lr}}}\nseed: {k}\n"
            "eval: {displacements: [0.0], trials: 10, directions: 1, modes: [deterministic]}\n"
        )
    rows = fairness.search_rows(tmp_path / "search")
    assert len(rows) == len(cases)
    chosen = fairness.choose(rows)
    assert {k: (c.init_std, c.lr) for k, c in chosen.items()} == {"icnn": (0.3, 3e-3), "fcnn": (0.1, 3e-4)}
    assert chosen["icnn"].edges == ("lr min",) and chosen["fcnn"].edges == ("init_std min", "lr min")
    assert not chosen["icnn"].by_return and chosen["fcnn"].runs == 2
    per_task = fairness.choose(rows, per_task=True)  # fcnn on a: 0.2 at std 0.1 beats 0.0; on b 0.5 at 0.3 wins
    assert (per_task["fcnn", "a"].init_std, per_task["fcnn", "b"].init_std) == (0.1, 0.3)
    never = [{**r, "success@0": 0.0} for r in rows if r["policy"] == "fcnn"]
    assert fairness.choose(never)["fcnn"].by_return and fairness.choose(never)["fcnn"].init_std == 0.3  # auc 9 > 1
    # --apply writes the choice into the policy's YAML, whether it has the keys (icnn) or extends another (icnn_relu)
    import shutil

    from omegaconf import OmegaConf

    from algos.config import CONF_DIR

    (tmp_path / "conf" / "policy").mkdir(parents=True)
    for name in ("icnn", "icnn_relu"):
        shutil.copy(CONF_DIR / "policy" / f"{name}.yaml", tmp_path / "conf" / "policy")
    fairness.CONF_DIR = tmp_path / "conf"
    for name in ("icnn", "icnn_relu"):
        written = OmegaConf.load(fairness.apply(name, 0.1, 3e-4))
        assert (written.init_std, written.lr) == (0.1, 3e-4)


def test_sweep_plan_knows_which_runs_a_store_holds(tmp_path):
    """benchmarks/sweep_plan.py --store: a run counts as stored when a done.json there has the hash the sweep
    would give it (the sweep's own skip rule), whatever the folder is called; sweeps in the overrides expand."""
    import importlib.util

    from hydra import compose, initialize_config_dir

    from algos.config import CONF_DIR

    spec = importlib.util.spec_from_file_location("sweep_plan", ROOT / "benchmarks" / "sweep_plan.py")
    plan = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(plan)
    cfg, runs = plan.grid("smoke", ["seed=range(2)", "policy=icnn"])
    assert len(runs) == 4 and {r["seed"] for r in runs} == {"0", "1"}  # topology {complete, path} x 2 seeds
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        one = compose("config", overrides=["+experiment=smoke", "policy=icnn", "topology=path", "seed=1", "run_dir=."])
    (tmp_path / "any_name").mkdir()
    done = {"config_hash": config_hash(one), "wall_s": 7200.0, "cpu_s": 3600.0}
    (tmp_path / "any_name" / "done.json").write_text(json.dumps(done))
    held = plan.stored("smoke", ["seed=range(2)", "policy=icnn"], runs, tmp_path)
    assert [(r["topology"], r["seed"]) for r, h in zip(runs, held) if h] == [("path", "1")]
    # what the stored runs took: wall times summed, CPU times where recorded
    assert (
        plan.measured_hours(held)
        == "which took 2.00 job-hours (wall times summed), 1.00 CPU-hours in the 1 that record their CPU time"
    )
    # a run's training time is each iteration's frames over its own frames/s: one stalled iteration counts in full
    slow = make_run(tmp_path / "runs", fps=(1000.0, 10.0, 1000.0))
    assert plan.training_seconds(slow) == pytest.approx(0.1 + 10.0 + 0.1)


def test_rollout_stats_extends_the_same_episode_and_the_law_converges(tmp_path):
    """benchmarks/rollout_stats.py: the team's largest error falls over an episode of the (nearly untrained)
    consensus law (Theorem 1), and ``episode_length`` extends the same seeded episode - the mean law's first 40
    steps of an 80-step episode are the 40-step episode."""
    import importlib.util

    from algos.trainer import Trainer

    spec = importlib.util.spec_from_file_location("rollout_stats", ROOT / "benchmarks" / "rollout_stats.py")
    rollout = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rollout)
    Trainer(tiny_config(tmp_path, "policy=icnn", "total_frames=100")).train()
    path = str(tmp_path / "checkpoints" / "last.pt")
    short, long = (rollout.rollout_stats(path, "deterministic", 4, 0, steps) for steps in (40, 80))
    quarter, half, end = (float(v) for v in short["worst_error"].split(" | "))
    assert end < half < quarter and 0.0 <= short["success"] <= 1.0
    assert long["worst_error"].split(" | ")[1] == short["worst_error"].split(" | ")[2]


def test_normflow_clamp_diagnostic_reproduces_the_evaluation(tmp_path):
    """benchmarks/normflow_clamp.py: with the trained clamp its success is the displacement evaluation's, d by d;
    without it the same episodes run on the unbounded flow. It refuses a policy with no flow."""
    import importlib.util

    from algos.config import ConfigError
    from algos.evaluate import evaluate_checkpoint
    from algos.trainer import Trainer

    spec = importlib.util.spec_from_file_location("normflow_clamp", ROOT / "benchmarks" / "normflow_clamp.py")
    clamp = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(clamp)
    Trainer(tiny_config(tmp_path, "policy=normflow", "total_frames=100")).train()
    path = tmp_path / "checkpoints" / "last.pt"
    found = clamp.success_by_clamp(str(path), [2.0], directions=2, trials=6)
    rows = evaluate_checkpoint(path, [0.0, 2.0], 6, tmp_path / "eval", video=False, directions=2)
    expected = [rows[0]["success_rate"], (rows[1]["success_rate"] + rows[2]["success_rate"]) / 2]
    assert list(found) == [3.0, None] and found[3.0] == pytest.approx(expected) and len(found[None]) == 2
    Trainer(tiny_config(tmp_path / "icnn", "policy=icnn", "total_frames=100")).train()
    with pytest.raises(ConfigError, match="policy 'icnn' has no flow; this diagnostic needs a Normflow checkpoint"):
        clamp.success_by_clamp(str(tmp_path / "icnn" / "checkpoints" / "last.pt"), [2.0], 1, 2)


def test_law_invariance_moves_only_absolute_positions_and_the_icnn_law_does_not_change(tmp_path):
    """benchmarks/law_invariance.py: the observation it builds for a team moved by d is the one the task gives
    after a reset with that displacement (same seed: same configuration); on it the ICNN law's action is the
    same to float32 precision (invariance), Normflow's, which reads absolute positions, is not."""
    import importlib.util

    import numpy as np

    from algos.envs import make_core
    from algos.evaluate import load_policy
    from algos.trainer import Trainer

    spec = importlib.util.spec_from_file_location("law_invariance", ROOT / "benchmarks" / "law_invariance.py")
    law = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(law)
    Trainer(tiny_config(tmp_path, "policy=normflow", "total_frames=100")).train()
    path = str(tmp_path / "checkpoints" / "last.pt")
    cfg, _ = load_policy(path)
    core = make_core(cfg, 3, seed=0)
    move = np.array([0.6, -0.8, 0.0])
    shift = core.displacement({"displacement": move})
    here, _ = core.reset(seed=5)
    there, _ = core.reset(seed=5, options={"displacement": move})
    core.close()
    assert core.layout.absolute and np.abs(there - here).max() > 0.5
    np.testing.assert_allclose(law.displaced(core.layout, here, shift), there, atol=1e-5)
    flow = law.action_change(path, [0.5, 2.0], directions=2, trials=2)
    Trainer(tiny_config(tmp_path / "icnn", "policy=icnn", "total_frames=100")).train()
    icnn = law.action_change(str(tmp_path / "icnn" / "checkpoints" / "last.pt"), [0.5, 2.0], directions=2, trials=2)
    assert icnn["change_mean@2"] < 1e-5 and flow["change_mean@2"] > 1e-3
    assert law.spearman([1, 2, 3], [3, 2, 1]) == pytest.approx(-1.0) and law.spearman([1, 1, 1], [1, 2, 3]) is None


def test_discrimination_counts_the_cells_that_separate_a_pair(tmp_path):
    """benchmarks/discrimination.py on seeded rows: a cell where one policy beats another on every seed separates
    them (each pair once, the better first, P = 1 [1, 1]); a cell of equal scores separates none, and one with
    every policy at 0 is counted as such."""
    import importlib.util

    from algos.bench.schema import read_runs
    from algos.files import write_csv

    spec = importlib.util.spec_from_file_location("discrimination", ROOT / "benchmarks" / "discrimination.py")
    discrimination = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(discrimination)
    template = read_runs(ROOT / "algos" / "bench" / "leaderboard" / "hard_runs.csv")[0]
    rows = []
    for topology, scores in (("complete", {"icnn": 0.9, "fcnn": 0.1}), ("ring", {"icnn": 0.0, "fcnn": 0.0})):
        for policy, score in scores.items():
            for seed in range(3):
                rows.append({**template, "topology": topology, "policy": policy, "seed": seed, "success@0": score})
    path = tmp_path / "x_runs.csv"
    write_csv(path, rows, list(template))
    cells = discrimination.cells(path, "success@0")
    (separated,) = [c for s, c in cells.items() if "complete" in s]
    (tied,) = [c for s, c in cells.items() if "ring" in s]
    assert separated["separated"] == [("icnn/mappo", "fcnn/mappo", 1.0, 1.0, 1.0)]
    assert tied["separated"] == [] and set(tied["means"].values()) == {0.0}
    # --per-seed: each learned policy's seeds in order, and the same at 1 m
    rows[0]["success@1"] = 0.25
    write_csv(path, rows, list(template))
    table = discrimination.per_seed(path, "success@0")
    (icnn,) = [line for line in table if "| complete |" in line and "icnn/mappo" in line]
    assert "| 0.90, 0.90, 0.90 (seeds [0, 1, 2]) |" in icnn and icnn.split("|")[-2].strip().startswith("0.25, ")
    assert len(table) == 2 + 4  # header, rule, 2 cells x 2 policies
