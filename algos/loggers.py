"""Metric loggers: TorchRL's ``CSVLogger`` always, ``WandbLogger`` unless ``wandb.mode=disabled``.

CSV files live in ``<run_dir>/csv/scalars/<group>/<metric>.csv`` as ``step,value``
rows, the step being the env frames so far. On resume the rows written after
the checkpoint are dropped first, so a resumed run's CSV equals an
uninterrupted one's.
"""

from __future__ import annotations

import os
from pathlib import Path

CSV_DIR = "csv"


def scalars_dir(run_dir: str | Path) -> Path:
    return Path(run_dir) / CSV_DIR / "scalars"


def read_scalars(run_dir: str | Path) -> dict[str, list[tuple[int, float]]]:
    """All metrics of a run: ``{name: [(step, value), ...]}``."""
    out = {}
    root = scalars_dir(run_dir)
    for path in sorted(root.rglob("*.csv")):
        rows = [line.split(",") for line in path.read_text().splitlines() if line]
        out[path.relative_to(root).with_suffix("").as_posix()] = [(int(float(s)), float(v)) for s, v in rows]
    return out


def truncate_scalars(run_dir: str | Path, last_step: int) -> None:
    """Drop CSV rows with a step beyond ``last_step`` (written after the checkpoint)."""
    for path in scalars_dir(run_dir).rglob("*.csv"):
        keep = [line for line in path.read_text().splitlines() if line and int(float(line.split(",")[0])) <= last_step]
        path.write_text("".join(f"{line}\n" for line in keep))


def clear_scalars(run_dir: str | Path) -> None:
    for path in scalars_dir(run_dir).rglob("*.csv"):
        path.unlink()


def make_loggers(cfg, run_dir: str | Path, config_dict: dict) -> list:
    """CSV logger, plus a wandb logger (offline by default) resuming the same wandb run id."""
    from torchrl.record.loggers import CSVLogger

    loggers = [CSVLogger(exp_name=CSV_DIR, log_dir=str(run_dir))]
    if cfg.wandb.mode != "disabled":
        from torchrl.record.loggers import WandbLogger

        os.environ.setdefault("WANDB_SILENT", "true")
        name = Path(run_dir).name
        loggers.append(
            WandbLogger(
                exp_name=name, offline=cfg.wandb.mode == "offline", save_dir=str(run_dir), id=name,
                project=cfg.wandb.project, config=config_dict, resume="allow", log_env_packages=False,
            )
        )
    return loggers


def log_metrics(loggers: list, metrics: dict[str, float], step: int) -> None:
    for logger in loggers:
        for name, value in metrics.items():
            logger.log_scalar(name, value, step=step)
