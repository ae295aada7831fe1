"""Names built from a config: run folders, a task's and a policy's label (also Hydra resolvers of ``config.yaml``)."""

from __future__ import annotations

from pathlib import Path

from algos.config.errors import ConfigError

NAME_SEPARATORS = ("/", "\\", "\0")


def safe_name(name, what: str) -> str:
    """``name`` as one file or folder name, or a one-line :class:`ConfigError`: a name built from a config or an
    argument (a run folder from a label, ``--name``) must not climb out of, or below, the folder it is made in."""
    text = str(name)
    if text in ("", ".", "..") or any(sep in text for sep in NAME_SEPARATORS):
        raise ConfigError(
            f"{what} '{text}' must be a plain name, not a path: '.', '..' and names holding '/' or '\\' are "
            f"refused; e.g. icnn_v2"
        )
    return text


def inside(parent, name, what: str) -> Path:
    """``parent / name``, ``name`` checked by :func:`safe_name`."""
    return Path(parent) / safe_name(name, what)


def task_label(name: str, entry_point: str | None = None) -> str:
    """A task's name in run folders: its registered name, or for a PettingZoo entry point the entry point
    (``mpe2.simple_spread_v4:parallel_env`` -> ``mpe2.simple_spread_v4-parallel_env``), so that two envs never
    share a folder."""
    if not entry_point:
        return safe_name(name, "task.name")
    return safe_name(entry_point.replace(":", "-").replace("/", "-"), "task.entry_point")


def policy_label(name: str, label: str | None = None) -> str:
    """A policy's name in run folders and leaderboards: its label (a variant: ``icnn_relu``), else its name."""
    return safe_name(label or name, "policy.label" if label else "policy.name")


def label_of(policy) -> str:
    """:func:`policy_label` of a policy config (a ``policy`` node, or its dict in a stored config)."""
    return policy_label(policy["name"], policy.get("label"))


def default_backend(entry_point: str | None) -> str:
    """``backend``'s default: a task given by ``task.entry_point`` (a PettingZoo ParallelEnv, ``task=pettingzoo``)
    trains through torchrl's PettingZooWrapper, every other task on its batched core."""
    return "pettingzoo" if entry_point else "native"
