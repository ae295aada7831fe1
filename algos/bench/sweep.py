"""``python -m algos.bench.sweep +experiment=smoke``: a Hydra multirun that skips finished runs and resumes the rest.

Each job is ``algos.train.run`` behind a check on its run folder:

- a folder that holds another run (another config hash) is refused in one line and left as it is
  (:func:`algos.bench.identity.claim`); so is a store that holds the run of another config;
- ``done.json`` holds the hash of this job's config -> skipped;
- ``checkpoints/last.pt`` was written by this config -> resumed from it (``resume=true``);
- otherwise -> trained from scratch (this run's stale ``eval/eval.csv`` is removed first).

A run trained in one of ``transfer.sources``' cells is then evaluated on the transfer grid
(:func:`algos.bench.transfer.transfer_run`) before it is marked done.

A ``done.json`` or ``last.pt`` that cannot be read (torn, corrupt, edited) is renamed to
``<name>.corrupt-<time>`` with a line saying so, and the run is trained again. A launcher's worker
process exits when the sweep's main process dies, so a killed sweep leaves no orphan training.

``done.json`` is written atomically only after the run returned, so killing a
sweep loses at most the frames since each unfinished run's last checkpoint.
Any Hydra launcher runs the jobs: ``hydra/launcher=joblib`` (local, parallel;
the experiment configs' default), ``hydra/launcher=submitit_local`` or
``submitit_slurm`` (clusters). :class:`SweepProgress` prints a line per
ended job (trained, resumed, skipped or failed) over the sweep's size, with an estimate of the time left.
"""

from __future__ import annotations

import math
import os
import re
import socket
import sys
import threading
import time
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.experimental.callback import Callback
from joblib.externals.loky.process_executor import TerminatedWorkerError
from omegaconf import DictConfig, OmegaConf

import pz_envs
from algos import files
from algos.bench import store
from algos.bench.identity import DONE, OWNER, claim, config_hash, mark_done, read_done
from algos.bench.settings import SWEEP, register_sweep_schema, validate_sweep
from algos.bench.transfer import transfer_run
from algos.cli_help import exit_with_help
from algos.config import CONF_DIR, ConfigError, check_overrides, exit_on_config_error
from algos.files import write_json
from algos.train import run

register_sweep_schema()
SWEEP_FILE = "sweep{}.json"  # the sweep session's size; {}: "-<main pid>", so two sweeps may share a folder
PROGRESS_FILE = "progress{}.log"  # one line per job that ended in the sweep session
MAIN_PID_ENV = "ALGOS_SWEEP_MAIN_PID"  # set by the sweep's main process; its workers exit when it dies
MAIN_HOST_ENV = "ALGOS_SWEEP_MAIN_HOST"  # the machine it runs on (a pid means nothing elsewhere)


def session_files(sweep_dir: Path) -> tuple[Path, Path]:
    """This sweep session's size and progress files (named by the main process, which its workers inherit)."""
    tag = f"-{os.environ[MAIN_PID_ENV]}" if MAIN_PID_ENV in os.environ else ""
    return sweep_dir / SWEEP_FILE.format(tag), sweep_dir / PROGRESS_FILE.format(tag)


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def quarantine(path: Path, why: str) -> Path:
    """Rename a corrupt file out of the way (``<name>.corrupt-<UTC time>``), saying so; the run is then redone."""
    target = path.with_name(f"{path.name}.corrupt-{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}")
    os.replace(path, target)
    print(f"quarantined {path} -> {target.name}: {why}", flush=True)
    return target


def exit_with_parent() -> None:
    """In a launcher's worker process: exit when the sweep's main process dies (no orphan keeps training)."""
    main_pid = os.environ.get(MAIN_PID_ENV)
    if (
        main_pid is None
        or int(main_pid) == os.getpid()
        or os.environ.get(MAIN_HOST_ENV) != socket.gethostname()  # a job on another machine: its scheduler's
        or any(t.name == "exit-with-parent" for t in threading.enumerate())
    ):
        return
    main, parent = int(main_pid), os.getppid()

    def watch():
        # the main may have died before this starts (a worker still importing): its parent is then the reaper
        while os.getppid() == parent and alive(main):
            time.sleep(1.0)
        os._exit(137)

    threading.Thread(target=watch, daemon=True, name="exit-with-parent").start()


def run_or_skip(cfg: DictConfig) -> dict:
    """Skip, resume or train the run of ``cfg``; returns ``{"run", "action", "wall_s"}``.

    Only a folder that is this run's is touched (:func:`algos.bench.identity.claim`); there, a ``done.json`` or
    ``last.pt`` that cannot be read is quarantined and the run trained again.
    """
    exit_with_parent()
    for stream in (sys.stdout, sys.stderr):  # whole lines, one write each: jobs side by side do not cut into them
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(line_buffering=True)
    validate_sweep(cfg)
    run_dir = Path(cfg.run_dir)
    digest = config_hash(cfg)
    if cfg.store:
        stored = store.stored_hash(cfg.store, run_dir.name)
        if stored == digest:
            print(f"skip {run_dir.name}: its rows are in the store {cfg.store} (config {digest})", flush=True)
            return {"run": run_dir.name, "action": "skipped", "wall_s": 0.0}
        if stored is not None:
            raise ConfigError(
                f"the store {cfg.store} holds {run_dir.name} of another config ({stored}; this job's is {digest}): "
                f"not replaced; remove it from the store (git rm -r) to train it again"
            )
    claim(cfg)
    try:
        done = read_done(run_dir)
    except ValueError as err:  # torn or corrupt JSON
        quarantine(run_dir / DONE, f"not JSON ({err})")
        done = None
    if isinstance(done, dict) and done.get("config_hash") == digest:
        print(f"skip {run_dir.name}: finished (config {digest})", flush=True)
        if cfg.store:  # finished before its rows reached the store (stopped in between)
            store.publish(run_dir, cfg, cfg.store, cfg.store_commit)
        return {"run": run_dir.name, "action": "skipped", "wall_s": 0.0}
    if done is not None:  # claim() refused any other hash: this one records none
        quarantine(run_dir / DONE, "it records no config hash")
    last = run_dir / "checkpoints" / files.LAST
    resume = False
    if last.is_file():
        try:
            files.load_checkpoint(last)  # claim() checked that a readable one is this config's
            resume = True
        except files.CheckpointError as err:
            quarantine(last, str(err))
    for stale in (run_dir / "eval" / "eval.csv", run_dir / "eval" / "transfer.csv"):
        if not resume and stale.is_file():
            stale.unlink()
    OmegaConf.update(cfg, "resume", resume)
    t0, c0 = time.perf_counter(), time.process_time()  # wall and CPU time (all of this process's threads)
    run(cfg)
    transfer_run(cfg, run_dir)
    wall = time.perf_counter() - t0
    mark_done(
        run_dir,
        digest,
        int(files.load_checkpoint(last)["frames"]),
        wall,
        task_version(cfg),
        Path(HydraConfig.get().sweep.dir).name if HydraConfig.initialized() else None,
        cpu_s=time.process_time() - c0,
    )
    if cfg.store:
        store.publish(run_dir, cfg, cfg.store, cfg.store_commit)
    return {"run": run_dir.name, "action": "resumed" if resume else "trained", "wall_s": round(wall, 1)}


def task_version(cfg: DictConfig) -> int | None:
    """The version of the run's task (None for a third-party PettingZoo env)."""
    return None if cfg.task.entry_point else pz_envs.task_version(cfg.task.name)


def sweep_size(config: DictConfig) -> int:
    """Number of jobs of a basic-sweeper multirun: the product of the choices of each swept key."""
    params = [f"{k}={v}" for k, v in (OmegaConf.select(config, "hydra.sweeper.params") or {}).items()]
    choices: dict[str, int] = {}
    for override in OverridesParser.create().parse_overrides(params + list(config.hydra.overrides.task)):
        n = len(list(override.sweep_string_iterator())) if override.is_discrete_sweep() else 1
        choices[override.get_key_element()] = n
    return math.prod(choices.values())


def finished_runs(sweep_dir: Path) -> int:
    return sum(1 for _ in sweep_dir.glob(f"*/{DONE}"))


def time_left(config: DictConfig, ended: list[str], total) -> str:
    """`` | ~T left``: the jobs not yet ended at the mean wall time of this session's trained (or resumed) jobs,
    as many side by side as the launcher runs (an estimate, high where jobs still to come will be skipped)."""
    took = [
        float(line.rsplit(" in ", 1)[1].split()[0])
        for line in ended
        if re.search(r": (trained|resumed) in [\d.]+ s$", line)
    ]
    if not took or not isinstance(total, int) or total <= len(ended):
        return ""
    n_jobs = OmegaConf.select(config, "hydra.launcher.n_jobs") or 1
    side_by_side = max(1, (os.cpu_count() or 1) + 1 + n_jobs if n_jobs < 0 else n_jobs)  # joblib: -1 = every core
    seconds = sum(took) / len(took) * math.ceil((total - len(ended)) / side_by_side)
    span = (
        f"{seconds / 3600:.1f} h"
        if seconds >= 3600
        else f"{seconds / 60:.0f} min"
        if seconds >= 60
        else f"{seconds:.0f} s"
    )
    return f" | ~{span} left"


class SweepProgress(Callback):
    """Hydra callback: sweep size at the start, ``[sweep] k/N jobs ended`` after each job, a summary at the end."""

    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        total = sweep_size(config)
        for old in [*sweep_dir.glob(SWEEP_FILE.format("-*")), *sweep_dir.glob(PROGRESS_FILE.format("-*"))]:
            pid = old.stem.rsplit("-", 1)[-1]
            if pid.isdigit() and not alive(int(pid)):  # an ended sweep session's files
                old.unlink(missing_ok=True)
        marker, progress = session_files(sweep_dir)
        write_json(marker, {"runs": total, "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
        progress.write_text("")
        print(f"[sweep] {sweep_dir}: {total} runs, {finished_runs(sweep_dir)} with a {DONE} already", flush=True)
        self._t0 = time.perf_counter()

    def on_job_end(self, config: DictConfig, job_return, **kwargs) -> None:
        marker, progress = session_files(Path(config.hydra.sweep.dir))
        total = OmegaConf.load(marker).runs if marker.is_file() else "?"
        if job_return.status.name != "COMPLETED":
            what = f"FAILED ({job_return._return_value!r}; Hydra reports it when the sweep ends)"
        elif isinstance(job_return.return_value, dict):
            what = f"{job_return.return_value['action']} in {job_return.return_value['wall_s']} s"
        else:
            what = "trained (by algos.train: no done.json)"
        name = Path(config.hydra.runtime.output_dir).name
        # one short O_APPEND write per job: atomic between the launcher's processes; a line torn by a crash
        # (no newline) is not counted
        fd = os.open(progress, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, f"{name}: {what}\n".encode())
        finally:
            os.close(fd)
        ended = progress.read_text(errors="replace").splitlines()
        print(f"[sweep] {len(ended)}/{total} jobs ended | {name}: {what}{time_left(config, ended, total)}", flush=True)

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        _, progress = session_files(sweep_dir)
        ended = progress.read_text(errors="replace").splitlines() if progress.is_file() else []
        failed = sum(": FAILED" in line for line in ended)
        print(
            f"[sweep] {sweep_dir}: {len(ended) - failed}/{sweep_size(config)} jobs of this sweep done, {failed} failed, "
            f"{finished_runs(sweep_dir)} runs with a {DONE} in the folder, {time.perf_counter() - self._t0:.0f} s; "
            f"next: python -m algos.bench aggregate {sweep_dir}",
            flush=True,
        )


@hydra.main(config_path=str(CONF_DIR), config_name=SWEEP, version_base="1.3")
def main(cfg: DictConfig) -> dict:
    """One job; a failing job (a bad config included) is reported by Hydra and does not stop the others."""
    return run_or_skip(cfg)


def check_sweep(argv: list[str]) -> Path | None:
    """The command line's overrides (:func:`algos.config.check_overrides`) and its sweep folder, checked before
    any job starts: a read-only or full disk there is one line. Returns the folder (None when unchecked)."""
    cfg = check_overrides(argv, SWEEP)
    if cfg is None:
        return None
    folder = Path(str(OmegaConf.select(cfg, "hydra.sweep.dir")))
    existing = next(p for p in (folder, *folder.parents) if p.exists())  # Hydra makes the rest
    files.writable_dir(existing)
    return folder


def in_flight(folder: Path | None, since: float) -> list[str]:
    """The runs of ``folder`` that a job of this sweep session claimed and did not finish."""
    claims = folder.glob(f"*/{OWNER}") if folder is not None and folder.is_dir() else []
    return sorted(p.parent.name for p in claims if p.stat().st_mtime >= since and not (p.parent / DONE).is_file())


def cli() -> None:
    """The ``ic-sweep`` command: a bad config, a failed job or a killed worker ends it with one ``error:`` line."""
    exit_with_help(sys.argv[1:], "python -m algos.bench.sweep +experiment=NAME [KEY=VALUE ...]   (ic-sweep)", SWEEP)
    os.environ[MAIN_PID_ENV] = str(os.getpid())  # inherited by the launcher's workers (exit_with_parent)
    os.environ[MAIN_HOST_ENV] = socket.gethostname()
    os.environ.setdefault("HYDRA_FULL_ERROR", "1")  # Hydra raises a job's error to here instead of printing it
    folder = exit_on_config_error(lambda: check_sweep(sys.argv[1:]))
    started = time.time()
    try:
        exit_on_config_error(main)
    except TerminatedWorkerError as err:
        runs = ", ".join(in_flight(folder, started)) or "unknown"
        print(
            f"error: a sweep worker died ({str(err).split('. ')[0][:160]}) with these runs unfinished: {runs}; "
            f"rerun the same command - finished runs are skipped and the others resume from their last checkpoint",
            file=sys.stderr,
        )
        sys.exit(1)


if __name__ == "__main__":
    cli()
