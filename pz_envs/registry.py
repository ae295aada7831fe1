"""The task registry: names -> PettingZoo faces and batched cores.

``make(name, **kwargs)`` returns a PettingZoo ``ParallelEnv``;
``make_batched(name, num_envs=..., **kwargs)`` the batched core (for the
native TorchRL face). ``register(name, factory=None, batched=None)`` adds a
user's task (registering the same core class again is a no-op, so a task module may register
at import time): ``factory(**kwargs)`` must return a ``ParallelEnv``; ``batched``,
if given, is a :class:`~pz_envs.core.BatchedMultiRobotEnv` subclass (then
``factory`` may be omitted and the PettingZoo face is built over it). A task
registered with a plain ``ParallelEnv`` factory only trains through torchrl's
``PettingZooWrapper`` (the slow path). Unknown names and keywords raise
``ValueError`` listing the valid ones. Built-in tasks are imported on first
use, so ``python -m pz_envs.<task>`` runs its module once.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from pz_envs.core import BatchedMultiRobotEnv
from pz_envs.parallel import MultiRobotParallelEnv

BUILTIN = {
    "crossing": "pz_envs.crossing:Crossing",
    "docking": "pz_envs.docking:Docking",
    "formation": "pz_envs.formation:Formation",
    "multi_insertion": "pz_envs.multi_insertion:MultiInsertion",
    "multi_placing": "pz_envs.multi_placing:MultiPlacing",
    "placing": "pz_envs.placing:Placing",
    "insertion": "pz_envs.insertion:Insertion",
}
_FACES: dict[str, Callable] = {}
_CORES: dict[str, type[BatchedMultiRobotEnv]] = {}


def register(name: str, factory: Callable | None = None, batched: type[BatchedMultiRobotEnv] | None = None):
    """Register task ``name``: a ParallelEnv ``factory`` and/or a ``batched`` core class."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"task name must be a non-empty string, got {name!r}")
    if name in _FACES and _same_definition(_CORES.get(name), batched) and (factory is None or factory is _FACES[name]):
        return  # the same module imported again (a CLI process, a sweep worker): nothing to do
    if name in registered():
        raise ValueError(f"task '{name}' is already registered")
    if batched is not None and not (isinstance(batched, type) and issubclass(batched, BatchedMultiRobotEnv)):
        raise ValueError(f"batched must be a BatchedMultiRobotEnv subclass, got {batched!r}")
    if factory is None and batched is None:
        raise ValueError(f"register('{name}') needs a factory or a batched core")
    if factory is not None and not callable(factory):
        raise ValueError(f"factory for '{name}' must be callable, got {factory!r}")
    _add(name, factory, batched)


def _same_definition(a, b) -> bool:
    """The same core class, or the same class from a re-executed module (same module and qualified name)."""
    return a is b or (
        a is not None and b is not None and (a.__module__, a.__qualname__) == (b.__module__, b.__qualname__)
    )


def _add(name, factory, batched):
    if factory is None:

        def factory(render_mode=None, **kwargs):
            return MultiRobotParallelEnv(batched, render_mode=render_mode, **kwargs)

    _FACES[name] = factory
    if batched is not None:
        _CORES[name] = batched


def registered() -> tuple[str, ...]:
    """Names of all registered tasks, sorted."""
    return tuple(sorted(set(_FACES) | set(BUILTIN)))


def _lookup(name: str, table: dict):
    if name in BUILTIN and name not in _FACES:
        module, cls = BUILTIN[name].split(":")
        _add(name, None, getattr(importlib.import_module(module), cls))
    if name not in table:
        if table is _CORES:
            names = sorted(set(_CORES) | set(BUILTIN))
            raise ValueError(f"task '{name}' has no batched core; tasks with one: {', '.join(names)}")
        raise ValueError(f"unknown task '{name}'; registered: {', '.join(registered())}")
    return table[name]


def make(name: str, **kwargs):
    """The PettingZoo ``ParallelEnv`` of task ``name`` (``num_envs = 1``)."""
    return _lookup(name, _FACES)(**kwargs)


def task_version(name: str) -> int:
    """The version of task ``name`` (bumped when its dynamics, reward or success rule change)."""
    return _lookup(name, _CORES).version


def make_batched(name: str, num_envs: int = 1, **kwargs) -> BatchedMultiRobotEnv:
    """The batched core of task ``name`` over ``num_envs`` simulations."""
    return _lookup(name, _CORES)(num_envs=num_envs, **kwargs)
