"""The task registry: names -> PettingZoo faces and batched cores.

``make(name, **kwargs)`` returns a PettingZoo ``ParallelEnv``;
``make_batched(name, num_envs=..., **kwargs)`` the batched core (for the
native TorchRL face). ``register(name, factory, batched=None)`` adds a user's
task: ``factory(**kwargs)`` must return a ``ParallelEnv``; ``batched``, if
given, is a :class:`~pz_envs.core.BatchedMultiRobotEnv` subclass (then
``factory`` may be omitted and the PettingZoo face is built over it). A task
registered with a plain ``ParallelEnv`` factory trains through torchrl's
``PettingZooWrapper`` (the slow path). Unknown names and keywords raise
``ValueError`` listing the valid ones.
"""

from __future__ import annotations

from typing import Callable

from pz_envs.core import BatchedMultiRobotEnv
from pz_envs.parallel import MultiRobotParallelEnv

_FACES: dict[str, Callable] = {}
_CORES: dict[str, type[BatchedMultiRobotEnv]] = {}


def register(name: str, factory: Callable | None = None, batched: type[BatchedMultiRobotEnv] | None = None):
    """Register task ``name``: a ParallelEnv ``factory`` and/or a ``batched`` core class."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"task name must be a non-empty string, got {name!r}")
    if name in _FACES:
        raise ValueError(f"task '{name}' is already registered")
    if batched is not None and not (isinstance(batched, type) and issubclass(batched, BatchedMultiRobotEnv)):
        raise ValueError(f"batched must be a BatchedMultiRobotEnv subclass, got {batched!r}")
    if factory is None:
        if batched is None:
            raise ValueError(f"register('{name}') needs a factory or a batched core")

        def factory(render_mode=None, **kwargs):
            return MultiRobotParallelEnv(batched, render_mode=render_mode, **kwargs)

    elif not callable(factory):
        raise ValueError(f"factory for '{name}' must be callable, got {factory!r}")
    _FACES[name] = factory
    if batched is not None:
        _CORES[name] = batched


def registered() -> tuple[str, ...]:
    """Names of all registered tasks, sorted."""
    return tuple(sorted(_FACES))


def _lookup(name: str, table: dict):
    if name not in table:
        what = "tasks with a batched core" if table is _CORES else "tasks"
        raise ValueError(f"unknown task '{name}'; registered {what}: {', '.join(sorted(table)) or 'none'}")
    return table[name]


def make(name: str, **kwargs):
    """The PettingZoo ``ParallelEnv`` of task ``name`` (``num_envs = 1``)."""
    return _lookup(name, _FACES)(**kwargs)


def make_batched(name: str, num_envs: int = 1, **kwargs) -> BatchedMultiRobotEnv:
    """The batched core of task ``name`` over ``num_envs`` simulations."""
    return _lookup(name, _CORES)(num_envs=num_envs, **kwargs)
