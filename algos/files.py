"""Every file this project writes or reads back: atomic writes, CSV with errors that name the file, row and
column, and checkpoints that load with ``torch.load(path, weights_only=True)``.

Writes go to a temporary file in the target's folder, are flushed to disk, then ``os.replace``d over the
target, so a reader sees the old file or the new one, never a torn one; a failed write (disk full, read-only
folder) removes its temporary file and raises :class:`WriteError` in one line. A checkpoint holds only tensors
and plain containers - the actor, critic and optimiser state dicts, the iteration and frame counters, the torch
RNG state and the run's resolved config with its digest - so that evaluation can rebuild the env and the policy
from the file alone, and loading it runs no code. :func:`load_checkpoint` refuses an unreadable, incomplete,
edited or non-finite checkpoint with a :class:`CheckpointError`.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import zipfile
from pathlib import Path

import torch

from algos.config import ConfigError

LAST = "last.pt"
CHECKPOINT_KEYS = ("policy", "critic", "optimizer", "iteration", "frames", "rng", "config")


class SchemaError(ConfigError):
    """Malformed input; the one-line message names the file, and the row and column where known."""


class MissingColumns(SchemaError):
    """A CSV file without a column it must have."""


class CheckpointError(SchemaError):
    """A checkpoint that cannot be used: unreadable, incomplete, edited after training or non-finite."""


class WriteError(SchemaError):
    """A file that could not be written (disk full, read-only folder, ...); its temporary file is gone."""


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    data = data.encode() if isinstance(data, str) else data
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            with open(tmp, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
    except OSError as err:
        raise WriteError(f"cannot write {path}: {err.strerror or err}") from None
    return path


def writable_dir(path: str | Path) -> Path:
    """Create ``path`` if needed and check that files can be written in it (a :class:`WriteError` if not)."""
    path = Path(path)
    probe = path / f".write-probe{os.getpid()}"
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe.write_bytes(b"probe")  # a byte, not an empty file: a full disk refuses it
        probe.unlink()
    except OSError as err:
        raise WriteError(f"cannot write in {path}: {err.strerror or err}") from None
    return path


def write_json(path: str | Path, payload: dict) -> Path:
    return write_atomic(path, json.dumps(payload, indent=2, sort_keys=True) + "\n")


def write_csv(path: str | Path, rows: list[dict], columns: list[str]) -> Path:
    """Rows as CSV with exactly ``columns`` (missing and NaN values empty, floats to 6 significant digits), atomically."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: format_cell(v) for k, v in row.items()} for row in rows)
    return write_atomic(path, buf.getvalue())


def format_cell(value):
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6g}"
    return value


def read_csv(path: str | Path, required: list[str]) -> list[tuple[int, dict[str, str]]]:
    """``(line number, row dict)`` pairs; :class:`SchemaError` if a ``required`` column is missing or a row is ragged."""
    path = Path(path)
    if not path.is_file():
        raise SchemaError(f"{path}: no such file")
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                raise SchemaError(f"{path}: empty file (expected a header with {', '.join(required)})")
            missing = [c for c in required if c not in header]
            if missing:
                raise MissingColumns(
                    f"{path}: missing column(s) {', '.join(missing)}; header is {', '.join(header)[:200]}"
                )
            rows = []
            for line, values in enumerate(reader, start=2):
                if not values:
                    continue
                if len(values) != len(header):
                    raise SchemaError(f"{path}, row {line}: {len(values)} fields, header has {len(header)}")
                rows.append((line, dict(zip(header, values))))
    except (UnicodeDecodeError, csv.Error) as err:
        raise SchemaError(f"{path}: not a CSV text file ({type(err).__name__})") from None
    return rows


def parse_float(path, line: int, column: str, text: str) -> float:
    """``float(text)`` or a :class:`SchemaError` naming file, row and column (empty -> NaN; nan/inf refused)."""
    if text == "":
        return float("nan")
    try:
        value = float(text)
    except ValueError:
        raise SchemaError(f"{path}, row {line}, column {column}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise SchemaError(f"{path}, row {line}, column {column}: expected a finite number, got {text!r}")
    return value


def config_digest(config: dict) -> str:
    """SHA-256 of a plain config dict (sorted JSON): what a checkpoint records of the config it trained."""
    return hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode()).hexdigest()


def save_checkpoint(path: str | Path, payload: dict) -> Path:
    """Write a checkpoint atomically; its ``config`` is recorded with its digest (see :func:`load_checkpoint`)."""
    buf = io.BytesIO()
    torch.save({**payload, "config_digest": config_digest(payload["config"])}, buf)
    return write_atomic(path, buf.getvalue())


def load_checkpoint(path: str | Path) -> dict:
    """Load and check a checkpoint (``weights_only=True``: no code runs on load)."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        with zipfile.ZipFile(path) as archive:  # torch's format is a zip: its CRCs catch flipped bytes
            bad = archive.testzip()
        if bad is not None:
            raise ValueError(f"CRC mismatch in {bad}")
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # truncated, flipped or foreign bytes fail in many ways inside torch/pickle/zip
        first = (str(err).strip().splitlines() or [""])[0][:120]
        raise CheckpointError(
            f"checkpoint {path} is unreadable ({type(err).__name__}: {first}); "
            f"it is truncated, corrupted or not a checkpoint"
        ) from None
    if not isinstance(state, dict):
        raise CheckpointError(f"checkpoint {path} holds a {type(state).__name__}, not a checkpoint dict")
    missing = [k for k in CHECKPOINT_KEYS if k not in state]
    if missing:
        raise CheckpointError(
            f"checkpoint {path} lacks {', '.join(missing)} (not written by this version of algos.train?)"
        )
    if not isinstance(state["config"], dict):
        raise CheckpointError(f"checkpoint {path}: its config is a {type(state['config']).__name__}, not a dict")
    if "config_digest" in state and state["config_digest"] != config_digest(state["config"]):
        raise CheckpointError(
            f"checkpoint {path}: its config was changed after training (digest mismatch); "
            f"train again or restore the original file"
        )
    for part in ("policy", "critic"):
        for name, value in state[part].items():
            if torch.is_tensor(value) and value.is_floating_point() and not torch.isfinite(value).all():
                raise CheckpointError(f"checkpoint {path}: non-finite values in {part} weight {name}")
    return state


def restore(module, state_dict: dict, path: str | Path) -> None:
    """``module.load_state_dict`` with a one-line error when the checkpoint does not fit the model."""
    try:
        module.load_state_dict(state_dict)
    except (RuntimeError, KeyError, TypeError) as err:
        detail = " ".join(str(err).split())[:200]
        raise CheckpointError(
            f"checkpoint {path} does not fit this version's model "
            f"(written by another version or another config?): {detail}"
        ) from None
