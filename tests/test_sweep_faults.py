"""A sweep heals itself: kill -9 of its main process or of a worker at random points, a corrupted done.json
and checkpoint, a full disk. The rerun finishes every run, the leaderboard has each run once, and no
orphan process keeps training."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from algos_helpers import TINY, sweep_config

from algos import files

ROOT = Path(__file__).resolve().parents[1]
RUNS = 4  # policy icnn,fcnn x seed 0,1


def sweep_cmd(sweep_dir: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        "algos.bench.sweep",
        "+experiment=smoke",
        *TINY,
        "total_frames=400",
        "evaluate=false",
        "policy=icnn,fcnn",
        "topology=complete",
        "seed=0,1",
        f"hydra.sweep.dir={sweep_dir}",
        "hydra.launcher.n_jobs=2",
    ]


def descendants(pid: int) -> set[int]:
    """Every living process below ``pid`` (from /proc)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                parents[int(entry.name)] = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    out, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, ppid in parents.items() if ppid in frontier} - out
        out |= frontier
    return out


def alive(pids: set[int]) -> set[int]:
    out = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            out.add(pid)
    return out


def wait_for(predicate, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


def loky_workers(pids: set[int]) -> set[int]:
    """The joblib (loky) worker processes among ``pids``; its resource trackers are not workers."""
    found = set()
    for pid in alive(pids):
        try:
            if b"popen_loky" in Path(f"/proc/{pid}/cmdline").read_bytes():
                found.add(pid)
        except OSError:
            continue
    return found


def checkpoints(sweep_dir: Path) -> list[Path]:
    return sorted(sweep_dir.glob("*/checkpoints/last.pt"))


@pytest.mark.slow
def test_sweep_heals_after_kills_and_corruption(tmp_path):
    rng = np.random.default_rng(0)
    sweep = tmp_path / "sweep"
    log = open(tmp_path / "log.txt", "w")

    # 1. kill -9 the main process once a run has checkpointed: its workers must not survive it
    main = subprocess.Popen(sweep_cmd(sweep), cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)
    wait_for(lambda: checkpoints(sweep), 120, "a first checkpoint")
    time.sleep(float(rng.uniform(0, 1.5)))
    workers = descendants(main.pid)
    assert workers, "the joblib launcher runs jobs in worker processes"
    main.send_signal(signal.SIGKILL)
    main.wait()
    # a worker still importing (torchrl: ~6 s alone, several times that on a loaded machine) starts its watch on
    # the main process only then, so it may take that long to go; 15 s failed once with 4 other jobs on 2 cores
    wait_for(lambda: not alive(workers) or None, 90, f"orphans {alive(workers)} to exit")

    # 2. kill -9 one worker (not loky's resource tracker) in the middle of a rerun: one line says which runs
    # were unfinished and that a rerun heals, no traceback
    main = subprocess.Popen(sweep_cmd(sweep), cwd=ROOT, stdout=log, stderr=subprocess.PIPE, text=True)
    victims = wait_for(lambda: loky_workers(descendants(main.pid)), 60, "workers")
    time.sleep(float(rng.uniform(0.5, 2.0)))
    os.kill(sorted(victims)[0], signal.SIGKILL)
    try:
        _, err = main.communicate(timeout=180)
    except subprocess.TimeoutExpired:
        main.kill()
        _, err = main.communicate()
    left = descendants(main.pid) if main.poll() is None else set()
    assert not alive(left)
    died = [line for line in err.splitlines() if line.startswith("error: a sweep worker died")]
    assert main.returncode == 1 and len(died) == 1 and "rerun the same command" in died[0], err[-3000:]
    assert "Traceback" not in err, err[-3000:]

    # 3. rerun to the end, then corrupt one run's done.json and another's checkpoint
    done = subprocess.run(sweep_cmd(sweep), cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    runs = sorted(p.parent for p in sweep.glob("*/done.json"))
    assert len(runs) == RUNS
    (runs[0] / "done.json").write_text('{"config_h')
    last = runs[1] / "checkpoints" / files.LAST
    data = last.read_bytes()
    last.write_bytes(data[: len(data) // 2])
    (runs[1] / "done.json").unlink()  # as if killed before done.json: the sweep must read the checkpoint
    healed = subprocess.run(sweep_cmd(sweep), cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert healed.returncode == 0, healed.stdout[-2000:] + healed.stderr[-2000:]
    assert healed.stdout.count("quarantined ") == 2, healed.stdout[-3000:]
    assert (
        len(list(sweep.glob("*/done.json.corrupt-*"))) == 1
        and len(list(sweep.glob("*/checkpoints/last.pt.corrupt-*"))) == 1
    )
    assert len(list(sweep.glob("*/done.json"))) == RUNS

    # 4. the leaderboard: every run once, none missing
    from algos.bench.aggregate import aggregate
    from algos.bench.schema import read_runs

    runs_csv, _ = aggregate(sweep, tmp_path / "board")
    rows = read_runs(runs_csv)
    assert sorted((r["policy"], r["seed"]) for r in rows) == [("fcnn", 0), ("fcnn", 1), ("icnn", 0), ("icnn", 1)]
    assert not list(sweep.rglob("*.tmp*")), "no temporary file left behind"


def test_disk_full_fails_one_job_and_the_rerun_heals(tmp_path, monkeypatch):
    from algos.bench.identity import read_done
    from algos.bench.sweep import run_or_skip

    real = files.write_atomic

    def full_for_done_json(path, data):
        if Path(path).name == "done.json":
            raise files.WriteError(f"cannot write {path}: No space left on device")
        return real(path, data)

    monkeypatch.setattr(files, "write_atomic", full_for_done_json)
    with pytest.raises(files.WriteError, match="No space left on device"):
        run_or_skip(sweep_config(tmp_path, "total_frames=200"))
    assert read_done(tmp_path) is None and not list(tmp_path.rglob("*.tmp*"))
    monkeypatch.setattr(files, "write_atomic", real)
    assert run_or_skip(sweep_config(tmp_path, "total_frames=200"))["action"] == "resumed"
    assert read_done(tmp_path)["frames"] == 200


def test_result_rows_are_committed_and_a_fresh_machine_continues_from_them(tmp_path, monkeypatch):
    """store=<folder in a git repo> store_commit=true: a finished run's rows (never its checkpoint) are
    committed as it ends; a sweep without the run folder (another machine) skips it; aggregate reads the store."""
    from algos.bench.aggregate import aggregate
    from algos.bench.sweep import run_or_skip

    repo = tmp_path / "repo"
    repo.mkdir()
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run([*git, "init", "-q"], cwd=repo, check=True)
    (repo / "other.txt").write_text("an edit in progress\n")  # left alone by the store's commits
    subprocess.run(["git", "add", "other.txt"], cwd=repo, check=True)
    for key in ("GIT_AUTHOR_NAME", "GIT_AUTHOR_EMAIL", "GIT_COMMITTER_NAME", "GIT_COMMITTER_EMAIL"):
        monkeypatch.setenv(key, "t@t")
    store = repo / "results" / "demo"
    run_dir = tmp_path / "machine1" / "formation_icnn_s0"
    cfg = sweep_config(
        run_dir, "evaluate=true", "eval.trials=2", "eval.video=false", f"store={store}", "store_commit=true"
    )
    assert run_or_skip(cfg)["action"] == "trained"
    committed = subprocess.run(
        ["git", "show", "--name-only", "--format=%s", "HEAD"], cwd=repo, capture_output=True, text=True, check=True
    ).stdout.split()
    assert "results/demo/formation_icnn_s0/done.json" in committed
    assert "results/demo/formation_icnn_s0/eval/eval.csv" in committed
    assert "results/demo/formation_icnn_s0/config.yaml" in committed
    assert not any(p.endswith(".pt") for p in committed) and "other.txt" not in committed
    assert subprocess.run(
        ["git", "diff", "--cached", "--name-only"], cwd=repo, capture_output=True, text=True, check=True
    ).stdout.split() == ["other.txt"]  # still staged, not committed
    again = sweep_config(
        tmp_path / "machine2" / "formation_icnn_s0",
        "evaluate=true",
        "eval.trials=2",
        "eval.video=false",
        f"store={store}",
        "store_commit=true",
    )
    assert run_or_skip(again)["action"] == "skipped"
    assert not (tmp_path / "machine2").exists()
    _, board = aggregate(store, tmp_path / "out", name="demo")
    assert "formation" in board.read_text()


def test_a_worker_whose_main_died_before_its_watch_started_exits():
    """exit_with_parent started after the main's death (a worker still importing when the main was killed): the
    worker's parent is then already the reaper, so the watch also checks that the main is alive."""
    from algos.bench import sweep as sweep_module

    dead = subprocess.Popen(["true"])
    dead.wait()
    child = os.fork()
    if child == 0:  # the worker
        os.environ[sweep_module.MAIN_PID_ENV] = str(dead.pid)
        os.environ[sweep_module.MAIN_HOST_ENV] = sweep_module.socket.gethostname()
        sweep_module.exit_with_parent()
        time.sleep(30)
        os._exit(0)
    end = time.monotonic() + 15
    while time.monotonic() < end:
        pid, status = os.waitpid(child, os.WNOHANG)
        if pid:
            assert os.waitstatus_to_exitcode(status) == 137
            return
        time.sleep(0.2)
    os.kill(child, signal.SIGKILL)
    os.waitpid(child, 0)
    raise AssertionError("the worker outlived its dead main by 15 s")
