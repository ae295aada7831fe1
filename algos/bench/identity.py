"""What makes two runs the same run: a hash of the resolved config, and the ``done.json`` marker.

The hash covers every key that changes a run's results (task, policy, algo,
topology, robots, seed, frames, PPO and evaluation settings) and none of those
that only change how it is executed (``run_dir``, ``resume``, ``progress``,
``wandb``, ``nthread``, ``torch_threads``). A run is finished when its folder
holds a ``done.json`` with the hash of its current config; it is written
atomically after training (and evaluation) returned.

The hash is taken over :func:`hashed_view` of the config: a config of the current layout that the layout of
earlier code could also state hashes as it did then, so that a stored run keeps its hash (a sweep skips it).

A sweep job claims its folder before it trains (:func:`claim`: ``run.json`` with its hash) and touches only a
folder that is its own: new, or whose ``run.json``, ``done.json`` or checkpoint records its hash. A folder
holding another run's files is refused, in one line, and left as it is.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from algos import files
from algos.config import ConfigError, label_of
from algos.files import write_atomic, write_json
from algos.provenance import provenance

DONE = "done.json"
OWNER = "run.json"  # the config hash of the sweep job that trains in the folder, written before it starts
CONFIG = "config.yaml"  # the run's resolved config (algos/conf/config.yaml: Hydra writes no .hydra/ of its own)
HYDRA_FILES = (".hydra",)  # what Hydra wrote into a job's folder before the job ran (and a <job>.log), formerly
EXECUTION_KEYS = ("run_dir", "resume", "progress", "wandb", "nthread", "torch_threads", "store", "store_commit")
LR_UNSET_BEFORE = ("linear", "normflow")  # the policies whose YAML set no lr while one rate served actor and critic
ALGO_LR_BEFORE = 3e-3  # algo.lr then, wherever a policy set its own lr (which shadowed it: algo/mappo.yaml's)


def config_hash(cfg: DictConfig | dict) -> str:
    """16 hex digits of the SHA-256 of the resolved config's :func:`hashed_view` without its execution-only keys."""
    plain = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)
    for key in EXECUTION_KEYS + ("hydra",):
        plain.pop(key, None)
    plain = hashed_view(without_unset_additions(plain))
    return hashlib.sha256(json.dumps(plain, sort_keys=True).encode()).hexdigest()[:16]


def without_unset_additions(plain: dict) -> dict:
    """``plain`` without the keys added after runs were stored, where they are unset (their value then changes
    nothing): ``transfer`` with no sources, the ICNN's ``policy.kwargs.strong_convexity_ratio`` null. A config
    hashes as it did before they existed."""
    if not (plain.get("transfer") or {}).get("sources"):
        plain = {k: v for k, v in plain.items() if k != "transfer"}
    kwargs = (plain.get("policy") or {}).get("kwargs") or {}
    if kwargs.get("strong_convexity_ratio", 0) is None:
        kwargs = {k: v for k, v in kwargs.items() if k != "strong_convexity_ratio"}
        plain = {**plain, "policy": {**plain["policy"], "kwargs": kwargs}}
    return plain


def hashed_view(plain: dict) -> dict:
    """The learning rates as the hash sees them. Before the actor and the critic had rates of their own
    (``policy.lr``, ``algo.critic_lr``), one rate ``policy.lr or algo.lr`` trained both; a config whose two rates
    are equal is such a run, and is hashed as the earlier layout stated it: for the policies whose YAML then set no
    lr (:data:`LR_UNSET_BEFORE`) ``policy.lr`` null and ``algo.lr`` the rate, for the others ``policy.lr`` the rate
    and ``algo.lr`` the one it shadowed (:data:`ALGO_LR_BEFORE`). Two different rates, which the earlier layout
    could not state, are hashed as they are, and so is a config of the earlier layout itself (a checkpoint's)."""
    algo, policy = plain.get("algo"), plain.get("policy")
    if not isinstance(algo, dict) or "critic_lr" not in algo or algo["critic_lr"] != policy.get("lr"):
        return plain
    rate, unset = algo["critic_lr"], label_of(policy) in LR_UNSET_BEFORE
    algo = {**{k: v for k, v in algo.items() if k != "critic_lr"}, "lr": rate if unset else ALGO_LR_BEFORE}
    return {**plain, "algo": algo, "policy": {**policy, "lr": None if unset else rate}}


def read_done(run_dir: str | Path) -> dict | None:
    path = Path(run_dir) / DONE
    return json.loads(path.read_text()) if path.is_file() else None


def recorded_hashes(run_dir: Path) -> set[str]:
    """The config hashes that ``run_dir``'s ``run.json``, ``done.json`` and checkpoint record (unreadable files
    record none)."""
    found = set()
    for name in (OWNER, DONE):
        try:
            found.add(json.loads((run_dir / name).read_text())["config_hash"])
        except (OSError, ValueError, KeyError, TypeError):
            pass
    try:
        found.add(config_hash(files.load_checkpoint(run_dir / "checkpoints" / files.LAST)["config"]))
    except files.CheckpointError:
        pass
    return found


def claim(cfg: DictConfig) -> str:
    """Make ``cfg.run_dir`` the folder of the run of ``cfg`` (``run.json`` with its hash, ``config.yaml``) if it
    is new or already this run's; a folder holding another run's files, or files of no run this can recognise,
    is refused and left as it is. Returns the config hash."""
    run_dir, digest = Path(cfg.run_dir), config_hash(cfg)
    found = recorded_hashes(run_dir)
    others = sorted(found - {digest})
    leave = "left untouched; sweep into another hydra.sweep.dir or move that folder away"
    if others:
        raise ConfigError(
            f"{run_dir} holds a run of another config ({', '.join(others)}; this job's is {digest}): {leave}"
        )
    if not found:
        foreign = sorted(
            p.name for p in run_dir.glob("*") if p.name not in HYDRA_FILES + (OWNER,) and p.suffix != ".log"
        )
        if foreign:
            raise ConfigError(
                f"{run_dir} holds files of no run this sweep recognises ({', '.join(foreign[:4])}): {leave}"
            )
    write_json(run_dir / OWNER, {"config_hash": digest})
    write_config(run_dir, cfg)
    return digest


def write_config(folder: str | Path, cfg) -> Path:
    """``folder/config.yaml``: the resolved config without Hydra's node, atomically (what aggregate reads)."""
    plain = {k: v for k, v in OmegaConf.to_container(cfg, resolve=True).items() if k != "hydra"}
    return write_atomic(Path(folder) / CONFIG, OmegaConf.to_yaml(plain))


def mark_done(
    run_dir: str | Path,
    digest: str,
    frames: int,
    wall_s: float,
    task_version: int | None = None,
    experiment: str | None = None,
    cpu_s: float | None = None,
) -> Path:
    """Write ``done.json`` (hash, frames, wall time and CPU time of the last session, UTC time, the task's version,
    the experiment (the sweep folder's name), package version, commit)."""
    payload = {
        "config_hash": digest,
        "frames": frames,
        "wall_s": round(wall_s, 2),
        "cpu_s": None if cpu_s is None else round(cpu_s, 2),
        "task_version": task_version,
        "experiment": experiment,
        "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        **provenance(),
    }
    if os.environ.get(
        "SLURM_JOB_ID"
    ):  # a cluster job: which one ran it (submitit's folder <array>_<task> has its logs)
        payload["slurm_job_id"] = os.environ["SLURM_JOB_ID"]
        if os.environ.get("SLURM_ARRAY_JOB_ID"):
            payload["slurm_array_task"] = (
                f"{os.environ['SLURM_ARRAY_JOB_ID']}_{os.environ.get('SLURM_ARRAY_TASK_ID', '')}"
            )
    return write_json(Path(run_dir) / DONE, payload)
