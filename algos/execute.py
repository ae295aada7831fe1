"""Run a trained policy decentralised: one controller per robot, messages over a lossy channel.

``python -m algos.execute checkpoint=runs/<run>/checkpoints/last.pt delay=2 drop=0.1``

Rebuilds the task and the policy from the checkpoint, gives every robot its own
controller (:mod:`algos.decentralised`), and runs ``episodes`` episodes in one
batched core under the channel model (``delay`` steps, ``drop`` probability,
``switch_prob``/``switch_every`` for a time-varying topology). Writes
``metrics.csv`` (per episode: success, return, collisions, convergence step),
``summary.json`` and ``episode.mp4`` (the first episode) to ``out_dir``
(default ``<run_dir>/execute/delay<D>_drop<P>``). With ``export=true`` an
ICNN or linear policy is also exported as the numpy-only controller
(``controller.npz`` + ``standalone.py``), which then drives the robots.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from omegaconf import MISSING

from algos.channel import ChannelModel
from algos.config import (
    ConfigError,
    as_config_error,
    check_boolean,
    check_seed,
    exit_on_config_error,
    inside,
    parse_cli,
)
from algos.config.cli import arguments
from algos.decentralised import DecentralisedTeam
from algos.envs import make_core
from algos.evaluate import EVAL_SEED_OFFSET, acting_threads, load_policy
from algos.export import export_run
from algos.files import writable_dir, write_csv, write_json


@dataclass
class ExecuteArgs:  # the values: algos/conf/execute/default.yaml
    checkpoint: str = MISSING
    delay: int = MISSING
    drop: float = MISSING
    switch_prob: float = MISSING
    switch_every: int = MISSING
    episodes: int = MISSING
    displacement: list[float] = MISSING
    tol: float = MISSING  # convergence: every robot's error below tol (m) until the episode ends
    seed: int | None = None  # null: the run's seed + EVAL_SEED_OFFSET
    export: bool = MISSING
    video: bool = MISSING
    out_dir: str | None = None  # null: <run_dir>/execute/delay<D>_drop<P>
    task_module: str | None = None  # a user's task: its module, as the checkpoint records it (never imported from it)


DEFAULTS = "execute/default.yaml"  # under algos/conf


def execute_args(**given) -> ExecuteArgs:
    """The arguments of :func:`execute` from Python: ``given`` over the defaults (``algos/conf/execute/default.yaml``)."""
    return arguments(ExecuteArgs, DEFAULTS, **given)


def load_exported(folder: Path):
    """The exported numpy-only runtime ``folder/standalone.py`` as a module (no ``sys.path`` change)."""
    spec = importlib.util.spec_from_file_location("exported_standalone", Path(folder) / "standalone.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def execute(args: ExecuteArgs) -> dict:
    if args.episodes < 1:
        raise ConfigError(f"episodes must be >= 1, got {args.episodes}")
    if not (math.isfinite(args.tol) and args.tol > 0):
        raise ConfigError(f"tol must be a finite distance > 0 (m), got {args.tol}")
    for key in ("export", "video"):
        check_boolean(key, getattr(args, key))
    check_seed(args.seed)
    path = Path(args.checkpoint)
    if not path.is_file():
        raise ConfigError(f"no checkpoint at {path}")
    with as_config_error():
        channel = ChannelModel(args.delay, args.drop, args.switch_prob, args.switch_every)
    cfg, policy = load_policy(path, args.task_module)
    if not policy.decentralisable:
        raise ConfigError(
            f"policy '{cfg.policy.name}' is centralised (one network on the whole team's state): "
            f"it cannot run decentralised or be exported; evaluate it with python -m algos.evaluate"
        )
    seed = cfg.seed + EVAL_SEED_OFFSET if args.seed is None else args.seed
    folder = inside(path.parent.parent / "execute", f"delay{args.delay}_drop{args.drop:g}", "the execution's folder")
    out = writable_dir(args.out_dir or folder)
    core = make_core(cfg, args.episodes, seed=seed)
    if args.export:
        with as_config_error():
            npz = export_run(cfg, core, policy.mean_head, path, out / "controller")
        print(f"exported: {npz} (+ standalone.py beside it)")
        policy = load_exported(npz.parent).ConsensusController.load(npz)
    with as_config_error():
        displacement = core.displacement({"displacement": list(args.displacement)})
    team = DecentralisedTeam(core, policy, channel, seed=seed)
    with acting_threads():
        result = team.run_episode(seed, displacement, args.tol, record=args.video)
    if args.video:
        import imageio.v2 as imageio  # only when a video is asked for

        imageio.mimwrite(out / "episode.mp4", result.frames, fps=round(1.0 / core.control_period), macro_block_size=8)
    core.close()
    rows = [
        {
            "episode": k,
            "success": int(result.success[k]),
            "return": float(result.returns[k]),
            "collisions": float(result.collisions[k]),
            "convergence_step": float(result.converged[k]),
        }
        for k in range(args.episodes)
    ]
    write_csv(out / "metrics.csv", rows, list(rows[0]))
    conv = result.converged[~np.isnan(result.converged)]
    summary = {
        "task": cfg.task.name,
        "policy": cfg.policy.name,
        "n_robots": cfg.n_robots,
        "topology": cfg.topology.name,
        **asdict(channel),
        "episodes": args.episodes,
        "success_rate": float(result.success.mean()),
        "return": float(result.returns.mean()),
        "collisions": float(result.collisions.mean()),
        "converged_share": float(len(conv) / args.episodes),
        "median_convergence_step": float(np.median(conv)) if len(conv) else None,
        "exported_controller": bool(args.export),
    }
    write_json(out / "summary.json", summary)
    print(
        f"{cfg.task.name} {cfg.policy.name} delay={args.delay} drop={args.drop:g}: "
        f"success {summary['success_rate']:.2f}  converged {summary['converged_share']:.2f}  "
        f"collisions {summary['collisions']:.2f}"
    )
    print(
        f"metrics: {out / 'metrics.csv'}\nsummary: {out / 'summary.json'}"
        + (f"\nvideo:   {out / 'episode.mp4'}" if args.video else "")
    )
    return summary


def main(argv: list[str]) -> dict:
    return execute(
        parse_cli(
            ExecuteArgs,
            argv,
            "python -m algos.execute checkpoint=PATH [delay=0] [drop=0.0] "
            "[switch_prob=0.0] [episodes=10] [export=false] [task_module=MODULE]",
            defaults=DEFAULTS,
        )
    )


def cli() -> None:
    """The ``ic-execute`` command."""
    exit_on_config_error(lambda: main(sys.argv[1:]))


if __name__ == "__main__":
    cli()
