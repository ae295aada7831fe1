"""Which code ran: the package version and the git commit of the working tree (``+dirty`` with local changes)."""

from __future__ import annotations

import subprocess
from importlib import metadata
from pathlib import Path

PACKAGE = "invariant-consensus-marl"
REPO = Path(__file__).resolve().parents[1]


def provenance() -> dict:
    """``{"version": ..., "commit": ...}`` of the code that runs (commit ``unknown`` outside a git checkout)."""
    try:
        commit = subprocess.run(
            ["git", "describe", "--always", "--dirty=+dirty", "--abbrev=12"],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        commit = ""
    return {"version": metadata.version(PACKAGE), "commit": commit or "unknown"}
