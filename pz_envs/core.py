"""The batched multi-robot core: ``num_envs`` MuJoCo simulations stepped in C (``mujoco.batch``).

Every task of :mod:`pz_envs` is a subclass of :class:`BatchedMultiRobotEnv`: the core owns resets, stepping,
observations (:mod:`marl_consensus.observation`), the team reward's named terms (eq. 9 generalised,
:meth:`BatchedMultiRobotEnv.reward_terms`), collisions and success; a task declares its physics (built with
:mod:`pz_envs.mjcf`) and its goal. The contract - constructor keywords, attributes, ``reset``/``step``
shapes, ``info``, the reward - is written once, in ``pz_envs/README.md`` ("The contract").
"""

from __future__ import annotations

import abc
import math
import numbers
import os

import mujoco
import numpy as np
from mujoco.batch import MODEL_FIELDS, Batch

from marl_consensus import ObservationLayout, make_graph
from marl_consensus.keywords import check_keywords, check_like_defaults, fits
from marl_consensus.observation import team_observation
from pz_envs.controllers import LinearLaw
from pz_envs.memory import check_fits, graph_bytes, observation_bytes
from pz_envs.mjcf import AXES

RESET_OPTIONS = ("displacement",)
MAX_DISPLACEMENT = 1e6  # metres; beyond, MuJoCo flags the state as unstable (mjMAXVAL) and resets it
CORE_KEYWORDS = (
    "num_envs",
    "n_robots",
    "topology",
    "seed",
    "episode_length",
    "control",
    "absolute_positions",
    "nthread",
    "control_cost",
    "collision_cost",
    "length_scale",
)
RENAMED_ATTRIBUTES = {"alpha": "control_costs", "beta": "collision_cost", "linear_gains": "linear_law"}  # old -> new


def brief(value, width: int = 80) -> str:
    """A one-line, bounded repr for error messages."""
    text = " ".join(repr(np.asarray(value, dtype=object).tolist() if isinstance(value, np.ndarray) else value).split())
    return text if len(text) <= width else text[: width - 3] + "..."


def check_seed(seed) -> None:
    """A seed is None or a non-negative integer (numpy's generators take no other)."""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise ValueError(f"seed must be None or a non-negative integer, got {brief(seed)}")


def real_array(value) -> np.ndarray:
    """``value`` as a float64 array if it holds only real numbers (bools, ints, floats), else ``TypeError``:
    complex numbers and text are refused, never silently cast."""
    a = np.asarray(value)
    if a.dtype == object:
        if not all(isinstance(v, numbers.Real) for v in a.ravel()):
            raise TypeError("not all real numbers")
    elif a.dtype.kind not in "biuf":
        raise TypeError(f"dtype {a.dtype}")
    return a.astype(np.float64)


def rebuilt_by_constructor(value) -> bool:
    """A MuJoCo object, or an array that views another (the batch's bound and per-simulation fields, or a view of
    a constant): the constructor makes these again, so a copy neither pickles nor restores them."""
    return type(value).__module__.startswith("mujoco") or (isinstance(value, np.ndarray) and not value.flags.owndata)


class CentredFormation:
    """The error and success rule of a leaderless planar formation (eq. 9 without a leader): ``e_i = ||x^_i -
    mean_j x^_j||``, success when every ``e_i < tolerance``. Mixed into a planar task with a
    ``config["tolerance"]``; a step's errors are computed once (its success test reuses them)."""

    def errors(self, x_hat: np.ndarray) -> np.ndarray:
        if getattr(self, "_errors_of", None) is not x_hat:
            square = self.centred(x_hat)
            square = square * square
            self._errors_of, self._errors = x_hat, np.sqrt(square[..., 0] + square[..., 1])
        return self._errors

    def achieved(self, x: np.ndarray, x_hat: np.ndarray) -> np.ndarray:
        return (self.errors(x_hat) < self.config["tolerance"]).all(axis=1)


class BatchedMultiRobotEnv(abc.ABC):
    """``num_envs`` simulations of one multi-robot task, stepped together."""

    name: str = ""
    version: int = 1  # bumped when the task's dynamics, reward or success rule change (run rows record it)
    success_needs_no_collision: bool = True  # success = goal reached and no collision in the episode (else: reached)
    dim: int = 3
    controls: tuple[str, ...] = ("velocity",)
    episode_length: int = 100
    timestep: float = 0.01
    substeps: int = 5
    control_costs: dict = {"velocity": 0.01, "force": 0.002}  # weight of -||u|| per control mode (eq. 9's alpha)
    collision_cost: float = 0.0  # weight of -collisions (eq. 9's beta)
    length_scale: float = 1.0
    linear_law: LinearLaw = LinearLaw(gain=1.0, damping=2.0)  # the untrained law (pz_envs.controllers)
    task_defaults: dict = {}
    # static bodies (children of the world, no joints) that the displacement protocol moves with the team, e.g. an
    # obstacle the task is about; robots and what they carry always move, other static bodies (a floor) stay
    displaced_bodies: tuple[str, ...] = ()

    def __new__(cls, *args, **kwargs):
        """Record the constructor's arguments: pickling and deep-copying rebuild the task from them."""
        task = super().__new__(cls)
        task._arguments = (args, kwargs)
        return task

    def __init_subclass__(cls, **kwargs):
        """Refuse a task class that sets a reward or law attribute under its old name: the core would
        ignore it and silently use the default weight."""
        super().__init_subclass__(**kwargs)
        for old, new in RENAMED_ATTRIBUTES.items():
            if old in vars(cls):
                raise TypeError(f"task class {cls.__name__} sets '{old}', which is now called '{new}'")

    def __init__(
        self,
        num_envs: int = 1,
        n_robots: int | None = None,
        topology="complete",
        seed: int | None = None,
        episode_length: int | None = None,
        control: str | None = None,
        absolute_positions: bool = False,
        nthread: int | None = None,
        control_cost: float | None = None,
        collision_cost: float | None = None,
        length_scale: float | None = None,
        **task_kwargs,
    ):
        unknown = sorted(set(task_kwargs) - set(self.task_defaults))
        if unknown:
            valid = ", ".join(CORE_KEYWORDS + tuple(self.task_defaults))
            raise ValueError(f"unknown keyword(s) {unknown} for task '{self.name}'; valid: {valid}")
        check_seed(seed)
        owner = f"task '{self.name}'"
        explicit_keywords = dict(
            num_envs=num_envs,
            n_robots=n_robots,
            episode_length=episode_length,
            control=control,
            absolute_positions=absolute_positions,
            nthread=nthread,
            control_cost=control_cost,
            collision_cost=collision_cost,
            length_scale=length_scale,
        )
        check_keywords(BatchedMultiRobotEnv.__init__, explicit_keywords, owner)
        check_like_defaults(self.task_defaults, task_kwargs, owner)
        negative = [k for k, v in task_kwargs.items() if isinstance(v, numbers.Real) and v < 0]
        if negative:  # sizes, masses, speeds, forces, frictions, tolerances: none is signed
            raise ValueError(f"{owner}: {negative[0]} must be >= 0, got {task_kwargs[negative[0]]}")
        control = self.controls[0] if control is None else control
        if control not in self.controls:
            raise ValueError(f"task '{self.name}' has no control '{control}'; valid: {', '.join(self.controls)}")
        for name, value in (("num_envs", num_envs), ("nthread", nthread)):
            if value is not None and value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value}")
        self.config = {**self.task_defaults, **task_kwargs}
        self.num_envs = int(num_envs)
        explicit = not isinstance(topology, str)
        n = None if explicit else 3 if n_robots is None else n_robots
        if n is not None:  # an explicit adjacency is already held
            check_fits(graph_bytes(n), f"the graph of {n} robots", "lower n_robots")
        # a random graph is drawn from ``seed`` (0 when none is given), so reset(seed=s) reproduces an episode
        self.graph = make_graph(topology, n, seed=0 if seed is None else seed)
        check_fits(
            observation_bytes(self.num_envs, self.graph.n, self.graph.max_degree, self.dim),
            f"observing {self.num_envs} simulations of {self.graph.n} robots ({self.graph.max_degree} neighbours each)",
            "lower num_envs or n_robots, or use a sparser topology",
        )
        self.n_robots = self.graph.n
        if explicit and n_robots is not None and n_robots != self.n_robots:
            raise ValueError(f"adjacency matrix has {self.n_robots} robots but n_robots={n_robots}")
        self.control = control
        self.absolute_positions = bool(absolute_positions)
        if episode_length is not None:
            if episode_length < 1:
                raise ValueError(f"episode_length must be a positive integer, got {episode_length}")
            self.episode_length = int(episode_length)
        self.control_cost = float(self.control_costs[control] if control_cost is None else control_cost)
        if collision_cost is not None:
            self.collision_cost = float(collision_cost)
        if length_scale is not None:
            self.length_scale = float(length_scale)
        for name in ("control_cost", "collision_cost"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {getattr(self, name)}")
        if not (math.isfinite(self.length_scale) and self.length_scale > 0):
            raise ValueError(f"length_scale must be > 0 (metres), got {self.length_scale}")
        self.layout = ObservationLayout(
            self.dim, self.graph.max_degree, second_order=control == "force", absolute=self.absolute_positions
        )
        self.obs_dim = self.layout.size
        self.state_dim = 2 * self.n_robots * self.dim + 1
        self.act_dim = self.dim
        self.offsets = np.asarray(self.goal_offsets(), dtype=np.float64)

        self.model = self.build_model()
        self._check_model()
        self.action_low = self.model.actuator_ctrlrange[: self.dim, 0].astype(np.float32).copy()
        self.action_high = self.model.actuator_ctrlrange[: self.dim, 1].astype(np.float32).copy()
        nthread = min(2, os.cpu_count() or 1) if nthread is None else int(nthread)
        self.batch = Batch(self.model, self.num_envs, nthread=nthread)
        self._qpos = self.batch.bind("qpos")
        self._qvel = self.batch.bind("qvel")
        self._ctrl = self.batch.bind("ctrl")
        self._ncon = self.batch.bind("ncon")
        self._index, self._mask = self.graph.neighbor_table()
        self._lap = self.graph.laplacian
        self._rng = np.random.default_rng(seed)
        self._t = np.zeros(self.num_envs, dtype=np.int64)
        self._collided = np.zeros(self.num_envs, dtype=bool)
        self._renderer = None
        self._displaced = self.static_bodies(self.displaced_bodies)
        self._displaced_pos0 = self.model.body_pos[self._displaced].copy()
        self._displaced_pos = self.batch.expand("body_pos") if self._displaced.size else None

    def __getstate__(self) -> dict:
        """What pickle and ``copy.deepcopy`` keep (the batch of simulations cannot pickle): the constructor's
        arguments, each simulation's state row (time, qpos, qvel, act, ctrl, warm start, ...), the model fields
        made per-simulation, and every attribute but those :func:`rebuilt_by_constructor`. The copy then steps exactly
        as the original."""
        fields = {name: values.copy() for name in MODEL_FIELDS if (values := self.batch.expanded(name)) is not None}
        attributes = {k: v for k, v in vars(self).items() if not rebuilt_by_constructor(v)}
        return {"attributes": attributes, "rows": self.batch.state.copy(), "model_fields": fields}

    def __setstate__(self, state: dict):
        args, kwargs = state["attributes"]["_arguments"]
        self.__init__(*args, **kwargs)
        for name, values in state["model_fields"].items():
            self.batch.expand(name)[...] = values
        self.batch.state[...] = state["rows"]
        vars(self).update(state["attributes"])

    # ------------------------------------------------------------------ task API
    @abc.abstractmethod
    def build_model(self) -> mujoco.MjModel:
        """The task's compiled MuJoCo model (use :func:`mjcf` and :func:`robot_body`)."""

    @abc.abstractmethod
    def goal_offsets(self) -> np.ndarray:
        """Offsets ``c_i`` ``[n, d]``: goal positions relative to the rendezvous (c_0 = 0 where robot 0 is the anchor)."""

    @abc.abstractmethod
    def sample_positions(self, rng: np.random.Generator, m: int) -> np.ndarray:
        """Start positions ``x`` ``[m, n, d]`` of ``m`` episodes, around the origin."""

    @abc.abstractmethod
    def errors(self, x_hat: np.ndarray) -> np.ndarray:
        """Per-robot error norms ``e_i`` ``[E, n]`` of eq. (9) from ``x^`` ``[E, n, d]``."""

    @abc.abstractmethod
    def achieved(self, x: np.ndarray, x_hat: np.ndarray) -> np.ndarray:
        """Task goal reached now, ``[E]`` bool (collisions are accounted by the core)."""

    @abc.abstractmethod
    def count_collisions(self, x: np.ndarray) -> np.ndarray:
        """Collisions in the current state, ``[E]`` int."""

    # ------------------------------------------------------------------ machinery
    def _check_model(self):
        m, n, d = self.model, self.n_robots, self.dim
        names = [f"robot{i}_{AXES[k]}" for i in range(n) for k in range(d)]
        joints = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
        if joints != names or m.nq != n * d or m.nv != n * d:
            raise ValueError(f"task '{self.name}': model joints must be exactly {names}, got {joints}")
        acts = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(j)) for j in m.actuator_trnid[:, 0]]
        if acts != names:
            raise ValueError(f"task '{self.name}': actuators must drive {names} in order, got {acts}")

    def positions(self) -> np.ndarray:
        """World positions ``x`` ``[E, n, d]``."""
        return self._qpos.reshape(self.num_envs, self.n_robots, self.dim).copy()

    def velocities(self) -> np.ndarray:
        """Velocities ``xdot`` ``[E, n, d]``."""
        return self._qvel.reshape(self.num_envs, self.n_robots, self.dim).copy()

    def contact_count(self) -> np.ndarray:
        """MuJoCo's number of contacts in each env's last substep, ``[E]`` int."""
        return self._ncon.astype(np.int64)

    def observe(self, x_hat: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Observation ``[E, n, obs_dim]`` (:func:`marl_consensus.observation.team_observation`) and state
        ``[E, state_dim]`` (float32); ``x_hat``, the current ``x - c`` where the caller has it (a step)."""
        v = self.velocities()
        x_hat = self.positions() - self.offsets if x_hat is None else x_hat
        obs = team_observation(self.layout, x_hat, v, self._index, self._mask, self._lap, dtype=np.float32)
        # the state [centred x^, xdot, t / T], each part cast once into its columns
        nd = self.n_robots * self.dim
        state = np.empty((self.num_envs, self.state_dim), dtype=np.float32)
        state[:, :nd] = self.centred(x_hat).reshape(self.num_envs, nd)
        state[:, nd : 2 * nd] = v.reshape(self.num_envs, nd)
        state[:, 2 * nd] = self._t / self.episode_length
        return obs, state

    def centred(self, x_hat: np.ndarray) -> np.ndarray:
        """``x^_i - mean_j x^_j`` ``[E, n, d]``, kept for the array it was computed from (a step asks twice: the
        state and a formation's errors). The mean is numpy's ``mean(axis=1)`` to the bit - the same sum over the
        robots in their order - taken over a robot-major copy, 2-3x faster than the strided reduction."""
        if getattr(self, "_centred_of", None) is not x_hat:
            robot_major = np.ascontiguousarray(x_hat.transpose(1, 0, 2))
            mean = np.add.reduce(robot_major, axis=0) / x_hat.shape[1]
            self._centred_of, self._centred = x_hat, x_hat - mean[:, None]
        return self._centred

    def reset(self, ids=None, seed: int | None = None, options: dict | None = None):
        """Reset envs ``ids`` (all if None); return the full ``(obs, state)``.

        ``seed`` reseeds the core's generator before sampling.
        ``options={"displacement": [dx, dy(, dz)]}`` translates the whole team
        (what the robots carry, and the task's :attr:`displaced_bodies`): ``dim`` finite values, or a world
        ``[dx, dy, dz]`` with ``dz = 0`` on a planar task. Any other option key is an error.
        """
        if seed is not None:
            check_seed(seed)
            self._rng = np.random.default_rng(seed)
        ids = np.arange(self.num_envs) if ids is None else self.env_ids(ids, "reset ids")
        shift = self.displacement(options)
        if ids.size:
            self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
            x = self.sample_positions(self._rng, ids.size) + shift
            self.place(ids, x, shift)
            if self._displaced.size:
                world = np.zeros(3)
                world[: self.dim] = shift
                self._displaced_pos[np.ix_(ids, self._displaced)] = self._displaced_pos0 + world
            self.batch.forward(ids)
            self._t[ids] = 0
            self._collided[ids] = False
        return self.observe()

    def static_bodies(self, names) -> np.ndarray:
        """Body ids of ``names``, each a static body of the model (a child of the world without joints), or a
        ``ValueError`` listing the static bodies."""
        m = self.model
        static = [
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)
            for b in range(1, m.nbody)
            if m.body_parentid[b] == 0 and m.body_jntnum[b] == 0 and m.body_mocapid[b] < 0
        ]
        wrong = [n for n in names if n not in static]
        if wrong:
            raise ValueError(
                f"task '{self.name}': displaced_bodies {wrong} are not static bodies of its model; "
                f"static bodies: {', '.join(map(str, static)) or 'none'}"
            )
        return np.array([m.body(n).id for n in names], dtype=np.int64)

    def env_ids(self, ids, what: str) -> np.ndarray:
        """``ids`` as sorted unique simulation indices: integers in ``[0, num_envs)``, else a one-line ``ValueError``."""
        a = np.asarray(ids).reshape(-1)
        if a.size and (a.dtype.kind not in "iu" or a.min() < 0 or a.max() >= self.num_envs):
            raise ValueError(f"{what} must be integers in [0, {self.num_envs}), got {brief(ids)}")
        return np.unique(a.astype(np.int64))

    def displacement(self, options: dict | None) -> np.ndarray:
        """The team displacement ``[dim]`` asked for by reset ``options`` (zero without one); checks the options."""
        options = {} if options is None else options
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; valid: {', '.join(RESET_OPTIONS)}")
        if options.get("displacement") is None:
            return np.zeros(self.dim)
        try:
            disp = real_array(options["displacement"])
            ok = disp.ndim == 1 and disp.size in (self.dim, 3)
        except (TypeError, ValueError):
            ok = False
        if not ok or not np.all(np.abs(disp) <= MAX_DISPLACEMENT) or np.any(disp[self.dim :] != 0):
            raise ValueError(
                f"displacement must be {self.dim} finite numbers of at most {MAX_DISPLACEMENT:g} m "
                f"(or [dx, dy, 0] on a planar task), "
                f"got {brief(options['displacement'])}"
            )
        return disp[: self.dim]

    def place(self, ids: np.ndarray, x: np.ndarray, shift: np.ndarray):
        """Write the start state of envs ``ids`` from positions ``x`` ``[m, n, d]``
        (``shift``, the displacement already in ``x``, is for tasks whose robots are
        articulated: their bases move with the team)."""
        self._qpos[ids] = x.reshape(ids.size, -1)
        self._qvel[ids] = 0.0

    def actuate(self, u: np.ndarray):
        """Write clipped actions ``u`` ``[E, n, act_dim]`` to the actuators (a task with a
        low-level controller turns them into joint commands here)."""
        self._ctrl[:] = u.reshape(self.num_envs, -1)

    def validate_actions(self, actions) -> np.ndarray:
        """Check shape ``[E, n, act_dim]`` and finiteness; return clipped float64 actions."""
        try:
            a = real_array(actions)
        except (TypeError, ValueError) as err:
            raise ValueError(f"actions must be real numbers, got {type(actions).__name__} ({err})") from None
        shape = (self.num_envs, self.n_robots, self.act_dim)
        if a.shape != shape:
            if a.ndim == 3 and a.shape[0] == self.num_envs and a.shape[1] == self.n_robots:
                raise ValueError(f"action of agent robot_0 has shape {a.shape[2:]}, expected ({self.act_dim},)")
            raise ValueError(f"actions have shape {a.shape}, expected {shape} (num_envs, n_robots, act_dim)")
        if not np.isfinite(a).all():  # the flat test first: the per-agent one is a strided reduction
            bad = ~np.isfinite(a).all(axis=(0, 2))
            raise ValueError(f"non-finite action for agent robot_{int(np.flatnonzero(bad)[0])}")
        low, high = self.action_low, self.action_high
        if low.min() == low.max() and high.min() == high.max():  # one bound for every axis: clip with scalars
            low, high = float(low[0]), float(high[0])  # (a bound per axis makes numpy's inner loop d long)
        return np.clip(a, low, high)

    def step(self, actions):
        """Apply clipped ``actions`` ``[E, n, act_dim]`` for ``substeps`` physics steps.

        Returns ``(obs, state, reward [E, n], terminated [E], truncated [E], info)``.
        """
        u = self.validate_actions(actions)
        over = np.flatnonzero(self._t >= self.episode_length)
        if over.size:
            raise ValueError(
                f"simulation(s) {over[:5].tolist()} reached the episode end (t = {self.episode_length}): "
                f"reset them before stepping"
            )
        self.actuate(u)
        self.batch.step(nstep=self.substeps)
        self._t += 1
        x = self.positions()
        x_hat = x - self.offsets
        err = self.errors(x_hat)
        hits = self.count_collisions(x)
        self._collided |= hits > 0
        terms = self.reward_terms(x, x_hat, u, err, hits)
        team = sum(terms.values())
        reward = np.repeat(team[:, None], self.n_robots, axis=1).astype(np.float32)
        obs, state = self.observe(x_hat)
        reached = self.achieved(x, x_hat)
        info = {
            "success": reached & ~self._collided if self.success_needs_no_collision else reached,
            "collision_free_success": reached & ~self._collided,
            "collisions": hits,
            "collided": self._collided.copy(),
            "errors": err.astype(np.float32),
            "reward_terms": terms,
        }
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = self._t >= self.episode_length
        return obs, state, reward, terminated, truncated, info

    def reward_terms(self, x: np.ndarray, x_hat: np.ndarray, u: np.ndarray, err: np.ndarray, hits: np.ndarray) -> dict:
        """The team reward's named terms ``{name: [E]}``, summed into the reward (eq. 9 generalised):

        ``consensus = exp(-sum_i e_i / l)``, ``control_cost = -control_cost ||u||``,
        ``collision_cost = -collision_cost * hits`` (the weights are the env's attributes of those names).
        A task changes its reward by overriding this (call ``super()`` and add, scale or drop terms); every
        term is reported in ``info["reward_terms"]`` and logged by the trainer as ``reward/<name>``.
        """
        return {
            "consensus": np.exp(-err.sum(axis=1) / self.length_scale),
            "control_cost": -self.control_cost * np.linalg.norm(u.reshape(self.num_envs, -1), axis=1),
            "collision_cost": -self.collision_cost * hits,
        }

    @property
    def control_period(self) -> float:
        """Simulated seconds per env step."""
        return self.timestep * self.substeps

    def render(self, env_id: int = 0, width: int = 640, height: int = 480) -> np.ndarray:
        """RGB image ``[H, W, 3]`` uint8 of simulation ``env_id`` from the task camera."""
        if not (fits(env_id, int) and 0 <= env_id < self.num_envs):
            raise ValueError(f"env_id must be an integer in [0, {self.num_envs}), got {brief(env_id)}")
        if self._renderer is None or (self._renderer.width, self._renderer.height) != (width, height):
            self._render_model = self.batch.get_model(env_id)
            self._renderer = mujoco.Renderer(self._render_model, height, width)
            self._render_data = mujoco.MjData(self._render_model)
        model, data = self.batch.get_model(env_id, self._render_model), self._render_data  # per-simulation fields
        data.qpos[:] = self._qpos[env_id]
        data.qvel[:] = self._qvel[env_id]
        mujoco.mj_forward(model, data)
        self._renderer.update_scene(data, camera="overview")
        return self._renderer.render().copy()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
