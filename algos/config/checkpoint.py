"""A checkpoint's config: the one a run was trained with, to rebuild its task and policy from, trusting no code it
names; one saved in an earlier layout is read in the current one (:func:`upgrade`)."""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf

import pz_envs
from algos.config.errors import ConfigError
from algos.config.validate import import_task_module


def checkpoint_config(saved: dict, where, task_module: str | None = None, entry_point: str | None = None) -> DictConfig:
    """The config a checkpoint was trained with, to rebuild its task and policy from, without running code that
    the checkpoint names: a built-in (or already registered) task is rebuilt from the registry by name; a user's
    task module or a PettingZoo entry point is imported only when the caller names it again (``task_module``,
    ``entry_point``, equal to the checkpoint's), never taken from the file - its digest is no signature, anyone
    can recompute it. A config holding an interpolation (``${...}``; a checkpoint's config is resolved) is
    refused as well. Every refusal is one :class:`ConfigError` line."""
    task = saved.get("task") if isinstance(saved.get("task"), dict) else {}
    for key, argument, given in (("module", "task_module", task_module), ("entry_point", "entry_point", entry_point)):
        recorded = task.get(key)
        if given is not None and recorded is None:
            raise ConfigError(f"{where}: {argument}={given} given, but its task {task.get('name')!r} has no task.{key}")
        if recorded is not None and given is None:
            raise ConfigError(
                f"{where} was trained on task.{key}={recorded!r}: a checkpoint never imports the code it names; "
                f"pass {argument}={recorded!r} to load it with that code, if you trust it"
            )
        if recorded != given:
            raise ConfigError(f"{where}: {argument}={given} does not match its task.{key}={recorded!r}")
    if any("${" in text for text in strings(saved)):
        raise ConfigError(f"{where}: its config holds an interpolation (${{...}}); a checkpoint's config is resolved")
    cfg = OmegaConf.create(upgrade(saved))
    if task_module is not None:
        import_task_module(cfg.task)
    if entry_point is None and task.get("name") not in pz_envs.registered():
        raise ConfigError(
            f"{where}: its task {task.get('name')!r} is not registered here; registered: {', '.join(pz_envs.registered())}"
        )
    return cfg


def upgrade(saved: dict) -> dict:
    """A config saved before the actor's and the critic's learning rates had keys of their own (``algo.lr``, one
    rate ``policy.lr or algo.lr`` for both) in the current layout: ``policy.lr`` and ``algo.critic_lr`` both that
    rate. A config of the current layout is returned as it is."""
    algo, policy = saved.get("algo"), saved.get("policy")
    if not isinstance(algo, dict) or "lr" not in algo or not isinstance(policy, dict):
        return saved
    lr = policy.get("lr") or algo["lr"]
    algo = {**{k: v for k, v in algo.items() if k != "lr"}, "critic_lr": lr}
    return {**saved, "algo": algo, "policy": {**policy, "lr": lr}}


def strings(node):
    """Every text leaf below ``node`` (dicts and lists)."""
    if isinstance(node, str):
        yield node
    elif isinstance(node, dict):
        for value in node.values():
            yield from strings(value)
    elif isinstance(node, (list, tuple)):
        for value in node:
            yield from strings(value)
