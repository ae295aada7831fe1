"""pz_envs: batched MuJoCo multi-robot tasks with a PettingZoo face.

``pz_envs.make(name, **kwargs)`` -> PettingZoo ``ParallelEnv``;
``pz_envs.make_batched(name, num_envs=..., **kwargs)`` -> :class:`BatchedMultiRobotEnv`;
``pz_envs.registered()`` -> task names; ``pz_envs.register(name, factory, batched=None)``.

Headless rendering: without a ``DISPLAY``, importing pz_envs selects MuJoCo's
EGL backend (``MUJOCO_GL=egl``) unless ``MUJOCO_GL`` is already set; it must
happen before ``mujoco`` is first imported (``osmesa`` also works where
libOSMesa is installed).
"""

import os

if "DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")

from pz_envs.core import BatchedMultiRobotEnv
from pz_envs.parallel import MultiRobotParallelEnv
from pz_envs.registry import make, make_batched, register, registered, task_version

# task classes: pz_envs.formation.Formation, pz_envs.multi_insertion.MultiInsertion,
# pz_envs.multi_placing.MultiPlacing (imported by the registry on first use)


__all__ = [
    "BatchedMultiRobotEnv",
    "MultiRobotParallelEnv",
    "make",
    "make_batched",
    "task_version",
    "register",
    "registered",
]
