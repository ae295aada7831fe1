"""The batched multi-robot core: ``num_envs`` MuJoCo simulations stepped in C.

Every task of :mod:`pz_envs` is a subclass of :class:`BatchedMultiRobotEnv`.
The core owns the shared machinery; a task declares only its physics and its
goal.

Constructor (every task)
    ``Task(num_envs=1, n_robots=None, topology="complete", seed=None,
    episode_length=None, control=None, absolute_positions=False, nthread=None,
    alpha=None, beta=None, length_scale=None, **task_kwargs)``: ``topology`` is any
    :func:`marl_consensus.make_graph` name (with ``n_robots``, default 3; a
    ``random`` graph is drawn from ``seed``, 0 when none is given) or an adjacency
    matrix (which sets n; a different ``n_robots`` is an error); ``None`` picks the task's default; ``nthread`` defaults to
    ``min(2, cpu_count)``; unknown keywords raise ``ValueError`` listing the
    valid ones. Attributes: ``num_envs, n_robots, graph, dim, layout, obs_dim,
    state_dim, act_dim, action_low, action_high`` (per agent, ``[act_dim]``),
    ``control, offsets [n, d], episode_length, name, timestep, substeps,
    control_period, config`` (the task keywords).

Methods
    ``reset(ids=None, seed=None, options=None) -> (obs [E, n, obs_dim], state
    [E, state_dim])`` (float32, always the full batch); ``step(actions [E, n,
    act_dim]) -> (obs, state, reward [E, n], terminated [E], truncated [E],
    info)``; ``positions()``, ``velocities()`` ``[E, n, d]``;
    ``render(env_id=0) -> [H, W, 3] uint8``.

Robots (paper, eq. 1)
    Robot ``i`` is a light body on ``dim`` slide joints named ``robot{i}_x``,
    ``robot{i}_y`` (, ``robot{i}_z``), placed at the world origin so that its
    slide coordinates *are* its world position ``x_i`` (the consensus
    coordinate). Gravity is off: this is eq. (1) with ``g_i`` compensated
    exactly, so the laws (4)/(8) need no gravity term. Each robot has the same
    mass ``mass`` whatever it carries (explicit inertial), so ``M_i = m I``.

Control
    ``'velocity'``: one velocity servo per slide (force ``kv (u - xdot)``,
    saturated at the force limit): ``u_i`` in m/s, first-order law (8).
    ``'force'``: one motor per slide: ``u_i = tau_i`` in N, second-order law
    (4). Actions are clipped to ``[action_low, action_high]`` per component
    (the actuator range) before they are applied; the clipped action is the
    ``u`` of the control penalty. Wrong shapes or non-finite values raise
    ``ValueError`` naming the agent ``robot_i``.

Observation (see :mod:`marl_consensus.observation`)
    ``x^_i = x_i - c_i`` with the task's offsets ``c_i``; robot ``i`` sees
    ``rel = x^_j - x^_i`` for ``j in N_i`` padded to the max degree with a mask,
    plus (force control) its velocity and its neighbours' aggregates
    ``y_j = L_j x^``, plus (``absolute_positions=True``) its own ``x^_i``.

State (centralised critic)
    ``[x^_i - mean_j x^_j]_i``, ``[xdot_i]_i`` and the episode fraction
    ``t / T``: ``state_dim = 2 n d + 1``, invariant to translating the team.

Reward (paper, eq. 9, generalised to n robots)
    ``r = exp(-sum_i e_i / l) - alpha ||u|| - beta * collisions``, where ``e_i`` is
    the task's per-robot error (``info['errors']``), ``u`` the whole team's
    clipped action and ``collisions`` the count of this step. It is one team
    reward, copied to every agent. ``l = length_scale`` is 1 m (eq. 9 as
    written) unless a task sets it to its own precision. The three terms are
    named (:meth:`reward_terms`: ``consensus``, ``control_cost``,
    ``collision_cost``); a task overrides that hook to change its reward, and
    ``info['reward_terms']`` reports each.

Episodes
    ``reset(ids)`` resets only those simulations; there is no autoreset. Tasks
    have no terminal states: ``terminated`` is always False and ``truncated``
    becomes True after ``episode_length`` steps. ``info`` holds, per env:
    ``success`` (the task's success now and no collision so far in the
    episode; read it at the last step), ``collisions`` (count in this step),
    ``collided`` (any collision so far), ``errors`` ``[E, n]`` and ``reward_terms``.

A task subclass sets ``name``, ``dim``, ``controls`` (first is the default),
``episode_length``, ``timestep``, ``substeps``, ``alpha`` (per control mode),
``beta``, ``linear_gains`` (gain k and damping D of the untrained linear
law, :func:`pz_envs.controllers.linear_consensus`),
``task_defaults`` (its extra keywords) and implements :meth:`build_model`,
:meth:`goal_offsets`, :meth:`sample_positions`, :meth:`errors`, :meth:`achieved`
and :meth:`count_collisions`. Tasks with articulated robots may override the
hooks :meth:`place` (write a start state) and :meth:`actuate` (turn actions
into actuator commands).
"""

from __future__ import annotations

import abc
import math
import numbers
import os

import mujoco
import numpy as np
from mujoco.batch import Batch

from marl_consensus import ObservationLayout, make_graph

AXES = "xyz"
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
    "alpha",
    "beta",
    "length_scale",
)


def robot_body(i: int, dim: int, geoms: str, mass: float, inertia: float) -> str:
    """MJCF of robot ``i``: a body at the origin on ``dim`` slides carrying ``geoms``."""
    joints = "".join(
        f'<joint name="robot{i}_{AXES[k]}" type="slide" axis="{" ".join("1" if a == k else "0" for a in range(3))}"/>'
        for k in range(dim)
    )
    return (
        f'<body name="robot{i}" pos="0 0 0">{joints}'
        f'<inertial pos="0 0 0" mass="{mass}" diaginertia="{inertia} {inertia} {inertia}"/>'
        f"{geoms}</body>"
    )


def robot_actuators(n: int, dim: int, control: str, v_max: float, f_max: float, kv: float) -> str:
    """MJCF actuators, robot-major then axis: velocity servos or force motors."""
    out = []
    for i in range(n):
        for k in range(dim):
            joint = f"robot{i}_{AXES[k]}"
            if control == "velocity":
                out.append(
                    f'<velocity joint="{joint}" kv="{kv}" ctrlrange="{-v_max} {v_max}" '
                    f'forcerange="{-f_max} {f_max}"/>'
                )
            else:
                out.append(f'<motor joint="{joint}" ctrlrange="{-f_max} {f_max}"/>')
    return "<actuator>" + "".join(out) + "</actuator>"


def mjcf(name: str, timestep: float, worldbody: str, actuators: str, camera: str) -> str:
    """A complete MJCF document: gravity off, implicit-in-velocity integration."""
    return f"""<mujoco model="{name}">
  <option timestep="{timestep}" gravity="0 0 0" integrator="implicitfast"/>
  <visual><global offwidth="640" offheight="480"/><quality shadowsize="0"/></visual>
  <asset><texture type="skybox" builtin="gradient" rgb1=".75 .8 .85" rgb2=".35 .38 .42" width="32" height="32"/></asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    {camera}
    {worldbody}
  </worldbody>
  {actuators}
</mujoco>"""


def brief(value, width: int = 80) -> str:
    """A one-line, bounded repr for error messages."""
    text = " ".join(repr(np.asarray(value, dtype=object).tolist() if isinstance(value, np.ndarray) else value).split())
    return text if len(text) <= width else text[: width - 3] + "..."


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


def sample_cells(rng: np.random.Generator, m: int, n: int, centres: np.ndarray, jitter: float) -> np.ndarray:
    """``[m, n, d]`` starts: each robot in a distinct random cell of ``centres`` ``[C, d]``,
    uniformly jittered by up to ``jitter`` per axis (cells far enough apart never overlap)."""
    if centres.shape[0] < n:
        raise ValueError(f"{centres.shape[0]} start cells cannot hold {n} robots")
    cells = np.argsort(rng.random((m, centres.shape[0])), axis=1)[:, :n]
    return centres[cells] + rng.uniform(-jitter, jitter, (m, n, centres.shape[1]))


class BatchedMultiRobotEnv(abc.ABC):
    """``num_envs`` simulations of one multi-robot task, stepped together."""

    name: str = ""
    version: int = 1  # bumped when the task's dynamics, reward or success rule change (run rows record it)
    dim: int = 3
    controls: tuple[str, ...] = ("velocity",)
    episode_length: int = 100
    timestep: float = 0.01
    substeps: int = 5
    alpha: dict = {"velocity": 0.01, "force": 0.002}
    beta: float = 0.0
    length_scale: float = 1.0
    linear_gains: tuple[float, float] = (1.0, 2.0)
    task_defaults: dict = {}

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
        alpha: float | None = None,
        beta: float | None = None,
        length_scale: float | None = None,
        **task_kwargs,
    ):
        unknown = sorted(set(task_kwargs) - set(self.task_defaults))
        if unknown:
            valid = ", ".join(CORE_KEYWORDS + tuple(self.task_defaults))
            raise ValueError(f"unknown keyword(s) {unknown} for task '{self.name}'; valid: {valid}")
        control = self.controls[0] if control is None else control
        if control not in self.controls:
            raise ValueError(
                f"task '{self.name}' has no control '{control}'; valid: {', '.join(self.controls)}"
            )
        if int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs}")
        self.config = {**self.task_defaults, **task_kwargs}
        self.num_envs = int(num_envs)
        explicit = not isinstance(topology, str)
        # a random graph is drawn from ``seed`` (0 when none is given), so reset(seed=s) reproduces an episode
        self.graph = make_graph(topology, None if explicit else (3 if n_robots is None else n_robots),
                                seed=0 if seed is None else seed)
        self.n_robots = self.graph.n
        if explicit and n_robots is not None and n_robots != self.n_robots:
            raise ValueError(f"adjacency matrix has {self.n_robots} robots but n_robots={n_robots}")
        self.control = control
        self.absolute_positions = bool(absolute_positions)
        if episode_length is not None:
            if int(episode_length) != episode_length or episode_length < 1:
                raise ValueError(f"episode_length must be a positive integer, got {episode_length}")
            self.episode_length = int(episode_length)
        self.alpha = float(self.alpha[control] if alpha is None else alpha)
        if beta is not None:
            self.beta = float(beta)
        if length_scale is not None:
            self.length_scale = float(length_scale)
        for name in ("alpha", "beta"):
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
    def errors(self, xh: np.ndarray) -> np.ndarray:
        """Per-robot error norms ``e_i`` ``[E, n]`` of eq. (9) from ``x^`` ``[E, n, d]``."""

    @abc.abstractmethod
    def achieved(self, x: np.ndarray, xh: np.ndarray) -> np.ndarray:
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

    def aggregates(self, xh: np.ndarray) -> np.ndarray:
        """``y_i = sum_{j in N_i} (x^_i - x^_j) = L_i x^`` ``[E, n, d]``."""
        return np.einsum("ij,ejd->eid", self._lap, xh)

    def observe(self) -> tuple[np.ndarray, np.ndarray]:
        """Observation ``[E, n, obs_dim]`` and state ``[E, state_dim]`` (float32)."""
        x, v = self.positions(), self.velocities()
        xh = x - self.offsets
        m = self._mask[None, :, :, None]
        rel = np.where(m, xh[:, self._index] - xh[:, :, None], 0.0)
        fields = {"rel": rel, "mask": np.broadcast_to(self._mask, rel.shape[:-1])}
        if self.layout.second_order:
            fields["vel"] = v
            fields["nbr_aggregate"] = np.where(m, self.aggregates(xh)[:, self._index], 0.0)
        if self.layout.absolute:
            fields["pos"] = xh
        obs = self.layout.pack(**fields, dtype=np.float32)
        centred = xh - xh.mean(axis=1, keepdims=True)
        state = np.concatenate(
            [centred.reshape(self.num_envs, -1), v.reshape(self.num_envs, -1), (self._t / self.episode_length)[:, None]],
            axis=1,
        ).astype(np.float32)
        return obs, state

    def reset(self, ids=None, seed: int | None = None, options: dict | None = None):
        """Reset envs ``ids`` (all if None); return the full ``(obs, state)``.

        ``seed`` reseeds the core's generator before sampling.
        ``options={"displacement": [dx, dy(, dz)]}`` translates the whole team
        (and what robot 0 carries): ``dim`` finite values, or a world ``[dx, dy, dz]``
        with ``dz = 0`` on a planar task. Any other option key is an error.
        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        ids = np.arange(self.num_envs) if ids is None else np.unique(np.asarray(ids, dtype=np.int64).reshape(-1))
        if ids.size and (ids.min() < 0 or ids.max() >= self.num_envs):
            raise ValueError(f"reset ids must lie in [0, {self.num_envs}), got {ids.tolist()}")
        shift = self.displacement(options)
        if ids.size:
            self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
            x = self.sample_positions(self._rng, ids.size) + shift
            self.place(ids, x, shift)
            self.batch.forward(ids)
            self._t[ids] = 0
            self._collided[ids] = False
        return self.observe()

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
        if not ok or not np.all(np.abs(disp) <= MAX_DISPLACEMENT) or np.any(disp[self.dim:] != 0):
            raise ValueError(f"displacement must be {self.dim} finite numbers of at most {MAX_DISPLACEMENT:g} m "
                             f"(or [dx, dy, 0] on a planar task), "
                             f"got {brief(options['displacement'])}")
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
        bad = ~np.isfinite(a).all(axis=(0, 2))
        if bad.any():
            raise ValueError(f"non-finite action for agent robot_{int(np.flatnonzero(bad)[0])}")
        return np.clip(a, self.action_low, self.action_high)

    def step(self, actions):
        """Apply clipped ``actions`` ``[E, n, act_dim]`` for ``substeps`` physics steps.

        Returns ``(obs, state, reward [E, n], terminated [E], truncated [E], info)``.
        """
        u = self.validate_actions(actions)
        over = np.flatnonzero(self._t >= self.episode_length)
        if over.size:
            raise ValueError(f"simulation(s) {over[:5].tolist()} reached the episode end (t = {self.episode_length}): "
                             f"reset them before stepping")
        self.actuate(u)
        self.batch.step(nstep=self.substeps)
        self._t += 1
        x = self.positions()
        xh = x - self.offsets
        err = self.errors(xh)
        hits = self.count_collisions(x)
        self._collided |= hits > 0
        terms = self.reward_terms(x, xh, u, err, hits)
        team = sum(terms.values())
        reward = np.repeat(team[:, None], self.n_robots, axis=1).astype(np.float32)
        obs, state = self.observe()
        info = {
            "success": self.achieved(x, xh) & ~self._collided,
            "collisions": hits,
            "collided": self._collided.copy(),
            "errors": err.astype(np.float32),
            "reward_terms": terms,
        }
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = self._t >= self.episode_length
        return obs, state, reward, terminated, truncated, info

    def reward_terms(self, x: np.ndarray, xh: np.ndarray, u: np.ndarray, err: np.ndarray, hits: np.ndarray) -> dict:
        """The team reward's named terms ``{name: [E]}``, summed into the reward (eq. 9 generalised):

        ``consensus = exp(-sum_i e_i / l)``, ``control_cost = -alpha ||u||``, ``collision_cost = -beta * hits``.
        A task changes its reward by overriding this (call ``super()`` and add, scale or drop terms); every
        term is reported in ``info["reward_terms"]`` and logged by the trainer as ``reward/<name>``.
        """
        return {
            "consensus": np.exp(-err.sum(axis=1) / self.length_scale),
            "control_cost": -self.alpha * np.linalg.norm(u.reshape(self.num_envs, -1), axis=1),
            "collision_cost": -self.beta * hits,
        }

    @property
    def control_period(self) -> float:
        """Simulated seconds per env step."""
        return self.timestep * self.substeps

    def render(self, env_id: int = 0, width: int = 640, height: int = 480) -> np.ndarray:
        """RGB image ``[H, W, 3]`` uint8 of simulation ``env_id`` from the task camera."""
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
