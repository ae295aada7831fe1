"""What the two Franka tasks share, on top of :class:`pz_envs.core.BatchedMultiRobotEnv`.

``x_i`` is robot ``i``'s tool centre point, from the DH kinematics at the current ``qpos``
(:class:`pz_envs.franka_control.TeamKinematics`); ``xdot_i = J_p qdot``. Robot 0 carries the
fixture (container, socket block); robots ``i >= 1`` carry what goes into it, and their goal is
``x_i - c_i = x_0`` (``c_0 = 0``), so the per-robot error of eq. (9) is
``e_0 = 0``, ``e_i = ||x_i - c_i - x_0||``. Success: every ``e_i < tolerance`` at episode end and
no collision between robots during the episode.

Start state (:meth:`place`): each base stands at its nominal pose plus the team displacement,
so a displaced episode has the physics of the original one; the arms reach the sampled ``x_i``
with their nominal tool orientation ``R*_i`` by inverse kinematics from the ready posture, and
that start configuration is the posture the low-level controllers hold in the null space.

Collisions: one MuJoCo contact sensor per robot pair counts contacts between their subtrees,
another counts contacts between their held objects (peg in socket, object in container: the task
itself, not a collision); a pair collides when the first exceeds the second.
"""

from __future__ import annotations

import abc
import dataclasses

import mujoco
import numpy as np

from pz_envs.core import BatchedMultiRobotEnv
from pz_envs.franka import Q_HOME, TOOL_DOWN, BaseSpec, Robot, Scene, scene_xml
from pz_envs.franka_control import TeamKinematics, inverse_kinematics, orientation_error, rotation_z, translation


def world_aligned(yaw: float) -> tuple[float, float, float, float]:
    """``held_quat`` that aligns a held object's frame with the world while the tool of a robot
    with base yaw ``yaw`` keeps its nominal orientation ``Rz(yaw) TOOL_DOWN``."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, (rotation_z(yaw)[:3, :3] @ TOOL_DOWN).T.flatten())
    return tuple(quat)


class FrankaTeamTask(BatchedMultiRobotEnv):
    """A task of ``n`` Franka arms whose consensus coordinates are their tool centre points."""

    dim = 3
    mobile: bool = False
    platform = BaseSpec()

    # ------------------------------------------------------------------ task API
    @abc.abstractmethod
    def robots(self) -> list[Robot]:
        """Nominal bases and held objects, robot 0 first."""

    @abc.abstractmethod
    def physics(self) -> Scene:
        """Timestep, solver, contact softness and actuators."""

    @abc.abstractmethod
    def start_centres(self) -> np.ndarray:
        """Centres ``[n, 3]`` of the start regions of the tool centre points."""

    start_jitter: np.ndarray

    @abc.abstractmethod
    def command(self, u: np.ndarray, q: np.ndarray, qdot: np.ndarray, jac: np.ndarray) -> np.ndarray:
        """Low-level controller: actions ``u [E, n, 3]`` -> actuator controls ``[E, n, nu_i]``."""

    # ------------------------------------------------------------------ model
    def build_model(self) -> mujoco.MjModel:
        team = self.robots()
        if len(team) != self.n_robots:
            raise ValueError(f"task '{self.name}' has exactly {len(team)} robots, got n_robots={self.n_robots}")
        if not all(r.held for r in team):
            raise ValueError(f"task '{self.name}': every robot holds an object")
        scene = self.physics()
        sensors = []
        for i in range(len(team)):
            for j in range(i + 1, len(team)):
                sensors.append(f'<contact subtree1="r{i}_base" subtree2="r{j}_base" data="found"/>')
                sensors.append(f'<contact body1="r{i}_held" body2="r{j}_held" data="found"/>')
        scene = dataclasses.replace(scene, sensors=tuple(sensors))
        self._team = team
        return mujoco.MjModel.from_xml_string(scene_xml(team, scene, self.platform))

    def _check_model(self):
        m, n = self.model, self.n_robots
        per = (["base_x", "base_y", "base_yaw"] if self.mobile else []) + [f"joint{k}" for k in range(1, 8)]
        names = [f"r{i}_{j}" for i in range(n) for j in per]
        joints = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
        if joints != names or m.nq != m.nv:
            raise ValueError(f"task '{self.name}': model joints must be exactly {names}, got {joints}")
        if m.nu % n:
            raise ValueError(f"task '{self.name}': {m.nu} actuators cannot be split among {n} robots")

    def __init__(self, num_envs: int = 1, **kwargs):
        super().__init__(num_envs=num_envs, **kwargs)
        n, e = self.n_robots, self.num_envs
        self.action_low = np.full(3, -self.config["u_max"], dtype=np.float32)
        self.action_high = np.full(3, self.config["u_max"], dtype=np.float32)
        self._nq = self.model.nq // n
        self._base_ids = np.array([self.model.body(f"r{i}_base").id for i in range(n)])
        self._base_pos0 = self.model.body_pos[self._base_ids].copy()
        self._body_pos = self.batch.expand("body_pos")
        yaw = np.array([r.base_yaw for r in self._team])
        self._base0 = translation(self._base_pos0) @ rotation_z(yaw)
        self.kinematics = TeamKinematics(np.repeat(self._base0[None], e, axis=0), self.mobile, self.platform.mount)
        self.target_rot = rotation_z(yaw)[:, :3, :3] @ TOOL_DOWN
        self._ready = np.concatenate([np.zeros(self._nq - 7), Q_HOME])
        self.posture = np.broadcast_to(self._ready, (e, n, self._nq)).copy()
        self._act = self.batch.bind("act") if self.model.na else None
        self._contacts = self.batch.bind("sensordata")
        self._cache = None

    # ------------------------------------------------------------------ state
    def joints(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions and velocities ``[E, n, nq_i]``."""
        shape = (self.num_envs, self.n_robots, self._nq)
        return self._qpos.reshape(shape), self._qvel.reshape(shape)

    def tool(self):
        """``(x, R, J)`` of every tool centre point at the current state (cached until the next step)."""
        if self._cache is None:
            self._cache = self.kinematics.tcp(self.joints()[0])
        return self._cache

    def positions(self) -> np.ndarray:
        return self.tool()[0].copy()

    def velocities(self) -> np.ndarray:
        jac = self.tool()[2]
        return np.einsum("enmk,enk->enm", jac[:, :, :3], self.joints()[1])

    def orientation_errors(self) -> np.ndarray:
        """``e_o`` ``[E, n, 3]``: rotation from each tool to its held orientation ``R*_i``."""
        return orientation_error(self.tool()[1], self.target_rot)

    # ------------------------------------------------------------------ core hooks
    def place(self, ids, x, shift):
        base = self._base0.copy()
        base[:, :3, 3] += shift
        self._body_pos[np.ix_(ids, self._base_ids)] = self._base_pos0 + shift
        self.kinematics.base[ids] = base
        start = np.broadcast_to(self._ready, (ids.size, self.n_robots, self._nq))
        kin = TeamKinematics(self.kinematics.base[ids], self.mobile, self.platform.mount)
        q = inverse_kinematics(kin, start, x, self.target_rot)
        self.posture[ids] = q
        self._qpos[ids] = q.reshape(ids.size, -1)
        self._qvel[ids] = 0.0
        if self._act is not None:
            self._act[ids] = q.reshape(ids.size, -1)
        self._cache = None

    def actuate(self, u):
        q, qdot = self.joints()
        self._ctrl[:] = self.command(u, q, qdot, self.tool()[2]).reshape(self.num_envs, -1)
        self._cache = None  # the step that follows moves the robots

    # ------------------------------------------------------------------ task terms
    def sample_positions(self, rng, m):
        return self.start_centres() + rng.uniform(-1.0, 1.0, (m, self.n_robots, 3)) * self.start_jitter

    def errors(self, x_hat):
        return np.linalg.norm(x_hat - x_hat[:, :1], axis=-1)

    def achieved(self, x, x_hat):
        return (self.errors(x_hat)[:, 1:] < self.config["tolerance"]).all(axis=1)

    def count_collisions(self, x):
        found = self._contacts.reshape(self.num_envs, -1, 2)
        return (found[..., 0] > found[..., 1]).sum(axis=1)
