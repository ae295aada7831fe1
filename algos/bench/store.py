"""The committed results store: each finished sweep run's result rows, small enough for git.

A sweep started with ``store=<folder>`` copies, as each run finishes, the files the leaderboard and the
figures are built from into ``<folder>/<run name>/`` (the run folder's own layout, so that
``python -m algos.bench aggregate <folder>`` reads it like a sweep folder):

    done.json                      config hash, frames, wall time, task version, experiment, version, commit
    config.yaml                    the run's resolved config
    csv/scalars/train/*.csv        return, reward, success, collisions per iteration (the learning curves)
    csv/scalars/perf/fps.csv
    eval/eval.csv                  success per displacement (and direction), deterministic and stochastic
    eval/transfer.csv              zero-shot success on other (n, graph) cells (runs of ``transfer.sources`` cells)

- never checkpoints, videos or wandb folders. With ``store_commit=true`` the copy is committed at once to the
git repository that holds the folder (``git commit --only`` of those files: other staged or unstaged changes
there are left alone), under a lock shared by the sweep's parallel jobs. A sweep whose ``store`` already
holds a run with the same config hash skips that run, so a sweep stopped here continues on another machine
from the committed rows: clone, ``git worktree add`` at the sweep's commit, and start it with the same
``store`` (the main checkout's folder). A store holding the run of another config is not replaced: that job is
refused in one line (:func:`algos.bench.sweep.run_or_skip`).
"""

from __future__ import annotations

import fcntl
import json
import subprocess
import time
from pathlib import Path

from algos.bench.identity import DONE, write_config
from algos.config import inside
from algos.files import write_atomic

RESULT_FILES = (DONE, "csv/scalars/train/*.csv", "csv/scalars/perf/fps.csv", "eval/eval.csv", "eval/transfer.csv")
LOCK = ".store.lock"


def stored_hash(store: str | Path, run_name: str) -> str | None:
    """The config hash of ``run_name``'s stored rows, or None when the store does not hold it."""
    path = inside(store, run_name, "the run folder's name") / DONE
    try:
        return json.loads(path.read_text()).get("config_hash")
    except (OSError, ValueError):
        return None


def publish(run_dir: str | Path, cfg, store: str | Path, commit: bool = False) -> list[Path]:
    """Copy ``run_dir``'s result files and its config ``cfg`` into ``store/<run name>/`` (atomically,
    ``done.json`` last) and, with ``commit``, commit them; returns the stored paths."""
    run_dir = Path(run_dir)
    target = inside(store, run_dir.name, "the run folder's name")
    sources = [p for pattern in RESULT_FILES for p in sorted(run_dir.glob(pattern)) if p.is_file()]
    sources.sort(key=lambda p: p.name == DONE)  # done.json last: a half-copied run is not a stored run
    written = [write_config(target, cfg)]
    for src in sources:
        dst = target / src.relative_to(run_dir)
        write_atomic(dst, src.read_bytes())
        written.append(dst)
    if commit and written:
        commit_paths(written, f"results: {target.name} ({Path(store).name})")
    return written


def commit_paths(paths: list[Path], message: str, tries: int = 10) -> bool:
    """``git add`` + ``git commit --only`` of ``paths`` in the repository holding them, one job at a time;
    a git busy elsewhere (its index lock held) is retried. Returns whether it committed; a commit that keeps
    failing is reported in one line and left to the next run's commit (the rows are stored either way)."""
    root, git_dir = subprocess.run(
        ["git", "rev-parse", "--show-toplevel", "--absolute-git-dir"],
        cwd=paths[0].parent,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    root = Path(root)
    rel = [str(p.resolve().relative_to(root.resolve())) for p in paths]
    with open(Path(git_dir) / LOCK, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # parallel jobs of one sweep commit one after the other
        for attempt in range(tries):
            add = subprocess.run(["git", "add", "--", *rel], cwd=root, capture_output=True, text=True)
            done = (
                add.returncode == 0
                and subprocess.run(
                    ["git", "commit", "--quiet", "--only", "-m", message, "--", *rel],
                    cwd=root,
                    capture_output=True,
                    text=True,
                ).returncode
                == 0
            )
            if done:
                return True
            time.sleep(1.0 + attempt)
    print(f"stored but not committed ({message}): git add/commit kept failing in {root}", flush=True)
    return False
