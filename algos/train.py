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
from omegaconf import DictConfig

from algos import plots
from algos.config import CONF_DIR, check_overrides, exit_on_config_error, register_schema, validate
from algos.evaluate import check_settings_fit, evaluate_checkpoint
from algos.trainer import Trainer

register_schema()


def run(cfg: DictConfig) -> dict:
    validate(cfg)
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
        )
    return metrics


def _shown(path: Path) -> str:
    """``path`` relative to the working directory when it lies below it."""
    path = Path(path).resolve()
    return str(path.relative_to(Path.cwd())) if path.is_relative_to(Path.cwd()) else str(path)


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    exit_on_config_error(lambda: run(cfg))


def cli() -> None:
    """The ``ic-train`` command."""
    exit_on_config_error(lambda: check_overrides(sys.argv[1:]))
    main()


if __name__ == "__main__":
    cli()
