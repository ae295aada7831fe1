"""SLURM: the smoke sweep through Hydra's submitit launcher equals the local run, and two cluster jobs commit to
one results store at once (on a running cluster); the one-node cluster script leaves a node's own SLURM alone."""

from __future__ import annotations

import csv
import json
import os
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


needs_cluster = pytest.mark.skipif(
    not cluster_up(), reason="no SLURM cluster (bash benchmarks/slurm/one_node_cluster.sh)"
)
SCRIPT = ROOT / "benchmarks" / "slurm" / "one_node_cluster.sh"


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


@pytest.mark.slurm
@needs_cluster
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


COMMITTER = """
import sys, time
from pathlib import Path
from algos.bench.store import commit_paths
repo, barrier, job = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
(barrier / job).touch()
deadline = time.time() + 120
while len(list(barrier.iterdir())) < 2:  # both jobs run before either commits
    assert time.time() < deadline, "the other job never started"
    time.sleep(0.05)
for k in range(10):
    row = repo / f"job{job}" / f"row{k}.csv"
    row.parent.mkdir(exist_ok=True)
    row.write_text(f"{job},{k}\\n")
    assert commit_paths([row], f"results: job{job} row{k}"), "not committed"
"""


@pytest.mark.slurm
@needs_cluster
def test_two_cluster_jobs_commit_to_one_store_at_once(tmp_path):
    """What store_commit=true does from many jobs: each commit lands, none is lost or mixed with another."""
    repo, barrier = tmp_path / "store", tmp_path / "barrier"
    barrier.mkdir()
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    for key, value in (("user.name", "test"), ("user.email", "test@localhost")):
        subprocess.run(["git", "config", key, value], cwd=repo, check=True)
    subprocess.run(["git", "commit", "-q", "--allow-empty", "-m", "start"], cwd=repo, check=True)
    (tmp_path / "committer.py").write_text(COMMITTER)
    job = f"{sys.executable} {tmp_path / 'committer.py'} {repo} {barrier} $SLURM_ARRAY_TASK_ID"
    out = subprocess.run(
        ["sbatch", "--wait", "--array=0-1", "--cpus-per-task=1", f"--output={tmp_path}/%a.out", f"--chdir={ROOT}"]
        + ["--wrap", job],
        capture_output=True,
        text=True,
        timeout=600,
    )
    logs = "".join(p.read_text() for p in sorted(tmp_path.glob("*.out")))
    assert out.returncode == 0, out.stderr + logs

    def git(*args):
        return subprocess.run(["git", *args], cwd=repo, capture_output=True, text=True, check=True).stdout

    assert git("rev-list", "--count", "HEAD").strip() == "21"  # the start and 2 x 10 rows, one commit each
    assert sorted(git("ls-files").split()) == sorted(f"job{j}/row{k}.csv" for j in (0, 1) for k in range(10))
    assert git("status", "--porcelain") == "" and "stored but not committed" not in logs
    for j in (0, 1):  # every commit holds its own row and no other
        names = git("log", "--format=", "--name-only", f"--grep=job{j} ").split()
        assert sorted(names) == sorted(f"job{j}/row{k}.csv" for k in range(10))
    git("fsck", "--strict")


def run_script(tmp_path, **env) -> subprocess.CompletedProcess:
    paths = {"IC_SLURM_CONF": str(tmp_path / "slurm.conf"), "IC_SLURM_STATE": str(tmp_path / "state"), **env}
    return subprocess.run(
        ["bash", str(SCRIPT)], env={**os.environ, **paths}, capture_output=True, text=True, timeout=60
    )


def test_cluster_script_leaves_a_foreign_config_alone(tmp_path):
    conf = tmp_path / "slurm.conf"
    conf.write_text("ClusterName=real\nSlurmctldHost=head\n")
    out = run_script(tmp_path)
    assert out.returncode == 1 and conf.read_text() == "ClusterName=real\nSlurmctldHost=head\n"
    assert out.stderr.strip().splitlines() == [
        f"error: {conf} is not this script's (a real cluster's, or set up by hand): left as it is, nothing started; "
        "use that cluster"
    ]
    assert not (tmp_path / "state").exists()


def test_cluster_script_leaves_a_daemon_it_did_not_start_alone(tmp_path):
    fake = tmp_path / "slurmctld"  # a process the node runs under the daemon's name
    shutil.copy(shutil.which("sleep"), fake)
    daemon = subprocess.Popen([str(fake), "60"])
    try:
        out = run_script(tmp_path)
        assert out.returncode == 1 and "a slurmctld that this script did not start is running" in out.stderr
        assert str(daemon.pid) in out.stderr and daemon.poll() is None  # named, and left running
        assert not (tmp_path / "slurm.conf").exists()
    finally:
        daemon.kill()
        daemon.wait()
