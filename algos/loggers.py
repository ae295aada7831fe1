"""Metric loggers: TorchRL's ``CSVLogger`` always, ``WandbLogger`` unless ``wandb.mode=disabled``.

CSV files live in ``<run_dir>/csv/scalars/<group>/<metric>.csv``: a ``step,value``
header, then one row per iteration, the step being the env frames so far. On resume the rows written after
the checkpoint are dropped first, so a resumed run's CSV equals an
uninterrupted one's.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

from torchrl.record.loggers import CSVLogger, WandbLogger
from torchrl.record.loggers.csv import CSVExperiment

from algos.config import ConfigError
from algos.files import write_atomic

CSV_DIR = "csv"
HEADER = "step,value\n"


def scalars_dir(run_dir: str | Path) -> Path:
    return Path(run_dir) / CSV_DIR / "scalars"


def _parse_row(line: str) -> tuple[int, float] | None:
    """``(step, value)`` of a ``step,value`` row; None for a torn row (a write cut short by a crash)."""
    cells = line.split(",")
    try:
        return (int(float(cells[0])), float(cells[1])) if len(cells) == 2 else None
    except ValueError:
        return None


def _complete_lines(path: Path) -> list[str]:
    """The file's lines that end with a newline (the last one, without, was cut short by a crash)."""
    text = path.read_text(errors="replace")
    return [line for line in text[: text.rfind("\n") + 1].splitlines() if line]


def read_scalars(run_dir: str | Path) -> dict[str, list[tuple[int, float]]]:
    """All metrics of a run: ``{name: [(step, value), ...]}`` (torn rows left out)."""
    out = {}
    root = scalars_dir(run_dir)
    for path in sorted(root.rglob("*.csv")):
        rows = [_parse_row(line) for line in _complete_lines(path)]
        out[path.relative_to(root).with_suffix("").as_posix()] = [r for r in rows if r is not None]
    return out


def truncate_scalars(run_dir: str | Path, last_step: int) -> None:
    """Drop CSV rows with a step beyond ``last_step`` (written after the checkpoint) and torn rows; atomically."""
    for path in scalars_dir(run_dir).rglob("*.csv"):
        keep = [line for line in _complete_lines(path) if (row := _parse_row(line)) is not None and row[0] <= last_step]
        write_atomic(path, HEADER + "".join(f"{line}\n" for line in keep))


def clear_scalars(run_dir: str | Path) -> None:
    for path in scalars_dir(run_dir).rglob("*.csv"):
        path.unlink()


WANDB_ID = "wandb_id.txt"


def wandb_id(run_dir: Path, fresh: bool) -> str:
    """The run's wandb id: ``<run folder>-<8 hex>``, new for a fresh run, kept in the run folder for resumes
    (two runs with the same folder name never share an id)."""
    path = run_dir / WANDB_ID
    if not fresh and path.is_file():
        return path.read_text().strip()
    run_id = f"{run_dir.name}-{uuid.uuid4().hex[:8]}"
    write_atomic(path, run_id + "\n")
    return run_id


def csv_logger(run_dir: str | Path):
    """TorchRL's ``CSVLogger`` whose metric files start with a ``step,value`` header."""

    class HeaderCSVExperiment(CSVExperiment):
        def add_scalar(self, name: str, value: float, global_step: int | None = None):
            path = Path(self.log_dir) / "scalars" / f"{name}.csv"
            if not path.is_file() or path.stat().st_size == 0:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(HEADER)
            super().add_scalar(name, value, global_step)

    class HeaderCSVLogger(CSVLogger):
        def _create_experiment(self):
            return HeaderCSVExperiment(
                str(Path(self.log_dir) / self.exp_name), video_format=self.video_format, video_fps=self.video_fps
            )

    return HeaderCSVLogger(exp_name=CSV_DIR, log_dir=str(run_dir))


def make_loggers(cfg, run_dir: str | Path, config_dict: dict, fresh: bool = True) -> list:
    """CSV logger, plus a wandb logger (offline by default; a resumed run continues its wandb run)."""
    loggers = [csv_logger(run_dir)]
    if cfg.wandb.mode != "disabled":
        import wandb  # only when asked for (its import is slow)

        os.environ.setdefault("WANDB_SILENT", "true")
        run_dir = Path(run_dir)
        try:
            logger = WandbLogger(
                exp_name=run_dir.name,
                offline=cfg.wandb.mode == "offline",
                save_dir=str(run_dir),
                id=wandb_id(run_dir, fresh),
                project=cfg.wandb.project,
                config=config_dict,
                resume="allow",
                log_env_packages=False,
            )
        except wandb.errors.Error as err:  # online without a key (or no service): before training, not during it
            first = (str(err).strip().splitlines() or [""])[0]
            raise ConfigError(
                f"wandb.mode={cfg.wandb.mode}: {first}; log in (wandb login, or set WANDB_API_KEY) or use "
                f"wandb.mode=offline (wandb sync later) or wandb.mode=disabled"
            ) from None
        loggers.append(logger)
    return loggers


def log_metrics(loggers: list, metrics: dict[str, float], step: int) -> None:
    for logger in loggers:
        for name, value in metrics.items():
            logger.log_scalar(name, value, step=step)


def close_loggers(loggers: list) -> None:
    """Finish the wandb run (the CSV logger writes as it goes)."""
    for logger in loggers:
        if isinstance(logger, WandbLogger):
            logger.experiment.finish()
