"""Atomic file writes and CSV reading whose errors name the file, row and column."""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path


class SchemaError(ValueError):
    """Malformed input; the one-line message names the file, and the row and column where known."""


def write_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same folder and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "w", newline="") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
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
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            raise SchemaError(f"{path}: empty file (expected a header with {', '.join(required)})")
        missing = [c for c in required if c not in header]
        if missing:
            raise SchemaError(f"{path}: missing column(s) {', '.join(missing)}; header is {', '.join(header)}")
        rows = []
        for line, values in enumerate(reader, start=2):
            if not values:
                continue
            if len(values) != len(header):
                raise SchemaError(f"{path}, row {line}: {len(values)} fields, header has {len(header)}")
            rows.append((line, dict(zip(header, values))))
    return rows


def parse_float(path, line: int, column: str, text: str) -> float:
    """``float(text)`` or a :class:`SchemaError` naming file, row and column (empty -> NaN)."""
    if text == "":
        return float("nan")
    try:
        return float(text)
    except ValueError:
        raise SchemaError(f"{path}, row {line}, column {column}: expected a number, got {text!r}") from None
