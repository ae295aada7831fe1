"""``python -m algos.train task=formation policy=icnn n_robots=6 topology=ring seed=0`` (Hydra; ``--multirun`` sweeps).

Writes ``<run_dir>/csv/scalars/*.csv`` (and an offline wandb run),
``<run_dir>/curves.png`` and ``<run_dir>/checkpoints/last.pt``; ``resume=true``
continues a killed run from its last checkpoint; ``evaluate=true`` runs the
displacement evaluation at the end.
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from hydra.types import RunMode
from omegaconf import DictConfig

from algos import plots
from algos.cli_help import exit_with_help
from algos.config import (
    CONF_DIR,
    check_overrides,
    compose_config,
    exit_on_config_error,
    fixed_overrides,
    register_schema,
)
from algos.evaluate import check_settings_fit, evaluate_checkpoint
from algos.trainer import Trainer

register_schema()
MULTIRUN_FLAGS = {"-m", "--multirun"}


def run(cfg: DictConfig) -> dict:
    """Train ``cfg`` (validated by :class:`~algos.trainer.Trainer`), then, with ``evaluate=true``, evaluate it."""
    trainer = Trainer(cfg)
    if cfg.evaluate and trainer.env_info.core is not None:  # the evaluation's settings, before training
        e = cfg.eval
        check_settings_fit(trainer.env_info.core, e.displacements, e.direction, e.trials, e.video)
    metrics = trainer.train()
    curves = plots.learning_curves(trainer.run_dir, trainer.run_dir / "curves.png")
    print(f"metrics:    {_shown(trainer.run_dir / 'csv' / 'scalars')}")
    print(f"plot:       {_shown(curves)}")
    print(f"checkpoint: {_shown(trainer.ckpt_dir / 'last.pt')}")
    if cfg.evaluate:
        evaluate_checkpoint(
            trainer.ckpt_dir / "last.pt",
            cfg.eval.displacements,
            cfg.eval.trials,
            trainer.run_dir / "eval",
            video=cfg.eval.video,
            direction=cfg.eval.direction,
            modes=cfg.eval.modes,
            directions=cfg.eval.directions,
            task_module=cfg.task.module,
            entry_point=cfg.task.entry_point,
            progress=cfg.progress,
        )
    return metrics


def _shown(path: Path) -> str:
    """``path`` relative to the working directory when it lies below it."""
    path = Path(path).resolve()
    return str(path.relative_to(Path.cwd())) if path.is_relative_to(Path.cwd()) else str(path)


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    exit_on_config_error(lambda: run(cfg))


def note_unevaluated_multirun(argv: list[str], cfg) -> None:
    """A multirun of ``algos.train`` that will not evaluate says so, once, before its jobs start."""
    flags = {a for a in argv if a.startswith("-")}
    if flags - MULTIRUN_FLAGS:  # --cfg, --info, ...: nothing runs
        return
    if cfg is None:
        cfg = compose_config(fixed_overrides([a for a in argv if not a.startswith("-")]), return_hydra_config=True)
    if (flags or cfg.hydra.mode == RunMode.MULTIRUN) and not cfg.evaluate:
        print(
            "note: this multirun trains only (evaluate=false), and algos.train writes no done.json: nothing for "
            "aggregate. python -m algos.bench.sweep also skips finished runs and, with evaluate=true (set by the "
            "experiments, e.g. +experiment=custom), evaluates each run",
            flush=True,
        )


def cli() -> None:
    """The ``ic-train`` command."""
    argv = sys.argv[1:]
    exit_with_help(argv, "python -m algos.train [KEY=VALUE ...]   (ic-train)")
    exit_on_config_error(lambda: note_unevaluated_multirun(argv, check_overrides(argv)))
    main()


if __name__ == "__main__":
    cli()
