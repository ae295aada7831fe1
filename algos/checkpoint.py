"""Atomic checkpoints that load with ``torch.load(path, weights_only=True)``.

A checkpoint holds only tensors and plain containers: the actor, critic and
optimiser state dicts, the iteration and frame counters, the torch RNG state
and the run's resolved config (a plain dict), so that ``algos.evaluate`` can
rebuild the env and the policy from the file alone.
"""

from __future__ import annotations

import os
from pathlib import Path

import torch

from algos.config import ConfigError

LAST = "last.pt"


def save(path: str | Path, payload: dict) -> Path:
    """Write ``payload`` to ``path`` atomically (temporary file in the same folder, then ``os.replace``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "wb") as fh:
        torch.save(payload, fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def restore(module: torch.nn.Module, state_dict: dict, path: str | Path) -> None:
    """``module.load_state_dict`` with a one-line error when the checkpoint does not fit the model."""
    try:
        module.load_state_dict(state_dict)
    except RuntimeError as err:
        detail = " ".join(str(err).split())[:200]
        raise ConfigError(f"checkpoint {path} does not fit this version's model "
                          f"(written by another version or another config?): {detail}") from None


def load(path: str | Path) -> dict:
    """Load a checkpoint (``weights_only=True``: no code runs on load)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}")
    return torch.load(path, map_location="cpu", weights_only=True)
