"""The documented sweep over a user's own task (``+experiment=custom``): it trains, evaluates, prints a whole line
per finished job - two jobs side by side, their lines never cut into each other - and aggregate reads it."""

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from algos.bench.aggregate import aggregate

ROOT = Path(__file__).resolve().parents[1]
TINY = [
    "task.module=my_tasks",
    "task.name=rendezvous",
    "n_robots=3",
    "seed=0",  # the template sweeps policy (icnn, fcnn) x seed: one seed here
    "total_frames=400",
    "num_envs=4",
    "task.episode_length=50",
    "algo.minibatch_size=100",
    "eval.trials=8",
    "eval.displacements=[0,0.5]",
    "hydra.launcher.n_jobs=2",
]


@pytest.mark.slow
def test_custom_experiment_trains_evaluates_shows_progress_and_aggregates(tmp_path):
    shutil.copy(ROOT / "examples" / "custom_task.py", tmp_path / "my_tasks.py")
    out = subprocess.run(
        [sys.executable, "-m", "algos.bench.sweep", "+experiment=custom", *TINY, "hydra.sweep.dir=sweep"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
    runs = sorted(p.parent.name for p in (tmp_path / "sweep").glob("*/done.json"))
    assert runs == ["rendezvous_fcnn_mappo_n3_complete_s0", "rendezvous_icnn_mappo_n3_complete_s0"]
    for run in runs:  # evaluated under the displacement protocol
        with open(tmp_path / "sweep" / run / "eval" / "eval.csv") as fh:
            assert [float(r["displacement"]) for r in csv.DictReader(fh)] == [0.0, 0.5]
        assert json.loads((tmp_path / "sweep" / run / "done.json").read_text())["task_version"] == 1
    printed = out.stdout + out.stderr
    assert "\r" not in printed and "%|" not in printed  # no progress bar drawn over the sweep's lines
    sweep_lines = [line for line in printed.splitlines() if "[sweep]" in line]
    assert all(line.startswith("[sweep] ") for line in sweep_lines)  # each a whole line of its own
    assert sum("jobs ended |" in line for line in sweep_lines) == 2 and "2/2 jobs of this sweep done" in printed
    _, board = aggregate(tmp_path / "sweep")
    with open(board) as fh:
        rows = {r["policy"]: r for r in csv.DictReader(fh)}
    assert set(rows) == {"icnn", "fcnn"} and all(rows[p]["success@0.5"] != "" for p in rows)
