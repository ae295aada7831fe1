"""The smoke sweep on a real SLURM cluster through Hydra's submitit launcher equals the local run."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from algos_helpers import TINY

ROOT = Path(__file__).resolve().parents[1]


def cluster_up() -> bool:
    if shutil.which("sinfo") is None:
        return False
    out = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True, timeout=30)
    return out.returncode == 0 and any(s in out.stdout for s in ("idle", "mixed", "alloc"))


pytestmark = [
    pytest.mark.slurm,
    pytest.mark.skipif(not cluster_up(), reason="no SLURM cluster (bash benchmarks/slurm/one_node_cluster.sh)"),
]


def sweep(sweep_dir: Path, *launcher: str) -> None:
    cmd = [
        sys.executable,
        "-m",
        "algos.bench.sweep",
        "+experiment=smoke",
        *TINY,
        "total_frames=200",
        "eval.trials=4",
        f"hydra.sweep.dir={sweep_dir}",
        *launcher,
    ]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]


def rows(sweep_dir: Path) -> list[dict]:
    from algos.bench.aggregate import aggregate

    runs_csv, _ = aggregate(sweep_dir)
    with open(runs_csv) as fh:
        # the same results; where and how fast they were made differs (the sweep folder names the experiment)
        return [{k: v for k, v in r.items() if k not in ("fps", "commit", "experiment")} for r in csv.DictReader(fh)]


def test_smoke_sweep_on_slurm_equals_the_local_run(tmp_path):
    sweep(
        tmp_path / "slurm",
        "hydra/launcher=submitit_slurm",
        "hydra.launcher.partition=cpu",
        "hydra.launcher.cpus_per_task=1",
        "hydra.launcher.timeout_min=20",
    )
    sweep(tmp_path / "local", "hydra.launcher.n_jobs=2")
    done = [json.loads(p.read_text()) for p in (tmp_path / "slurm").glob("*/done.json")]
    assert len(done) == 8 and all(d.get("slurm_job_id") for d in done)  # each run says which SLURM job ran it
    job_folders = {p.name for p in (tmp_path / "slurm" / ".submitit").iterdir()}
    assert {d["slurm_array_task"] for d in done} <= job_folders  # submitit's per-job logs
    assert rows(tmp_path / "slurm") == rows(tmp_path / "local")
