"""``crossing``: n planar robots swap places along a line without ever coming closer than a clearance.

The goal is a line formation: offsets ``c_i = (i - (n-1)/2) p e_x`` (pitch ``p``), so consensus
``x^_1 = ... = x^_n`` puts robot i in slot i. The robots start on a permutation of their slots made of
disjoint swaps of neighbouring slots (each pair ``(i, i+1)`` taken with probability ``swap_probability`` while
it is free, at least one per episode), jittered by up to ``jitter`` on both axes: every swapped pair must pass
each other. Success: every ``e_i = ||x^_i - mean_j x^_j|| < tolerance`` at the end and no two robots ever
closer than ``2 r + clearance`` (a collision; the discs do not touch in MuJoCo: contacts are off, the
clearance is the safety rule).

What makes it a learning task: under any isotropic law (``P`` depending on ``|y|`` only, the linear law at any
gain among them) every robot moves along its ``y_i``, which lies on the line, so the team never leaves the
line and every swapped pair collides. A shaped potential passes: with ``P(y) = 1/2 y^T A y`` and ``A``'s
eigenvectors at 45 degrees to the line, the relative motion of a swapping pair turns off the line (both robots
pass on the same side of each other, the right-hand rule of traffic), the in-class oracle of
``benchmarks/certify.py`` (:meth:`Crossing.oracle_laws`). Which pairs see each other depends on the graph: on the ring and the path the
partners of a swap are neighbours; on the star every leaf sees only the hub, which must steer them all.

Both laws: ``control="velocity"`` (eq. 8, the default) and ``control="force"`` (eq. 4, ``|tau| <= 5 N`` per
axis, unit mass): under force control the robots carry momentum through the pass, each Laplacian mode is a
damped oscillator of stiffness ``k lambda_m^2``, and one damping cannot suit every mode of a sparse graph.

Time that fits the graph (:mod:`pz_envs.horizon`): the untrained law's gain is ``0.2 / (Delta dt)`` (its
square for the force law's stiffness, whose damping is the single one that converges fastest on these starts),
and the episode is ``horizon_slack`` (4, the oracle's eigenvalue ratio) times the time that law needs to bring
99% of these starts within the tolerance, at least 40 steps.

Physics: timestep 10 ms x 5 substeps = 50 ms control period; velocity servo ``kv = 20 N s/m`` on 1 kg,
``|u| <= 1 m/s`` per axis. Reward (eq. 9, mean form so that it does not vanish with n):
``exp(-mean_i e_i / l) - control_cost ||u|| - collision_cost * sum_pairs max(0, 1 - d_ij / (2 r + clearance))``,
l = 0.2 m, collision_cost 1: the cost grows with how deep a pair intrudes into the safe distance.
"""

from __future__ import annotations

from functools import cached_property

import mujoco
import numpy as np

from marl_consensus import Head, make_policy
from pz_envs import horizon
from pz_envs.core import BatchedMultiRobotEnv, CentredFormation
from pz_envs.mjcf import mjcf, planar_discs, robot_actuators


class Crossing(CentredFormation, horizon.GraphTimed, BatchedMultiRobotEnv):
    name = "crossing"
    version = 1
    dim = 2
    controls = ("velocity", "force")
    timestep = 0.01
    substeps = 5
    control_costs = {"velocity": 0.01, "force": 0.002}
    collision_cost = 1.0
    length_scale = 0.2
    gain_step = 0.2  # the untrained law's step k dt Delta (pz_envs.horizon.consensus_gain)
    horizon_slack = 4.0  # the oracle's eigenvalue ratio
    min_steps = 40
    task_defaults = {
        "robot_radius": 0.1,
        "pitch": 0.6,
        "clearance": 0.05,
        "tolerance": 0.05,
        "jitter": 0.02,
        "swap_probability": 0.5,
        "mass": 1.0,
        "v_max": 1.0,
        "f_max": 5.0,
        "kv": 20.0,
    }

    def __init__(self, *args, episode_length: int | None = None, **kwargs):
        super().__init__(*args, episode_length=episode_length, **kwargs)
        c = self.config
        if not 0 < c["swap_probability"] <= 1:
            raise ValueError(f"swap_probability must lie in (0, 1], got {c['swap_probability']}")
        if c["pitch"] <= 2 * c["robot_radius"] + c["clearance"]:
            raise ValueError(f"pitch {c['pitch']} m leaves neighbouring slots closer than 2 r + clearance")
        self.fit_time_to_graph(episode_length)

    def oracle_laws(self) -> dict[str, Head]:
        """The in-class oracle's candidates ``{name: law}``: ``P(y) = 1/2 y^T A y`` with
        ``A = k R diag(1, 1/4) R^T`` (R a 45 degree rotation, k the untrained gain). Force control adds the damping:
        1, 2 or 4 times the untrained law's (whose fastest single damping lets the fast modes of a sparse graph
        ring); ``benchmarks/certify.py`` picks one per cell on selection episodes and reports it on others."""
        rot = np.array([[1.0, -1.0], [1.0, 1.0]]) / np.sqrt(2)
        a = (self.linear_law.gain * rot @ np.diag([1.0, 1.0 / self.horizon_slack]) @ rot.T).tolist()
        if self.order == 1:
            return {"shaped": make_policy("linear", self.layout, gain=a)}
        return {
            f"shaped_D{f:g}": make_policy("linear", self.layout, gain=a, damping=f * self.linear_law.damping)
            for f in (1, 2, 4)
        }

    # ------------------------------------------------------------- model
    def goal_offsets(self) -> np.ndarray:
        out = np.zeros((self.n_robots, 2))
        out[:, 0] = (np.arange(self.n_robots) - (self.n_robots - 1) / 2) * self.config["pitch"]
        return out

    def build_model(self):
        c = self.config
        r = c["robot_radius"]
        bodies = planar_discs(self.n_robots, r, c["mass"])
        half = (self.n_robots - 1) / 2 * c["pitch"] + 1.0
        floor = (
            f'<geom type="plane" size="{half} 1.5 0.1" pos="0 0 -{r}" rgba=".9 .9 .9 1" contype="0" conaffinity="0"/>'
        )
        camera = f'<camera name="overview" pos="0 0 {1.2 * half + 1}" xyaxes="1 0 0 0 1 0"/>'
        actuators = robot_actuators(
            self.n_robots, 2, self.control, c["v_max"], c["f_max"] if self.order == 2 else 20.0, c["kv"]
        )
        return mujoco.MjModel.from_xml_string(mjcf(self.name, self.timestep, floor + bodies, actuators, camera))

    # ------------------------------------------------------------- starts, goal, collisions
    def sample_positions(self, rng, m):
        """Slots permuted by disjoint neighbour swaps (at least one), plus jitter, ``[m, n, 2]``."""
        n, q = self.n_robots, self.config["swap_probability"]
        order = np.tile(np.arange(n), (m, 1))
        free = np.ones(m, dtype=bool)  # may pair (i, i+1): slot i not taken by the previous swap
        swapped = np.zeros(m, dtype=bool)
        draws = rng.random((m, n - 1))
        forced = rng.integers(0, n - 1, m)  # the swap an episode gets if its draws gave none
        for i in range(n - 1):
            take = free & (draws[:, i] < q)
            order[take, i], order[take, i + 1] = i + 1, i
            swapped |= take
            free = ~take
        none = np.flatnonzero(~swapped)
        order[none, forced[none]], order[none, forced[none] + 1] = forced[none] + 1, forced[none]
        jitter = self.config["jitter"]
        return self.offsets[order] + rng.uniform(-jitter, jitter, (m, n, 2))

    @property
    def safe_distance(self) -> float:
        """``2 r + clearance``: two centres closer than this are a collision."""
        return 2 * self.config["robot_radius"] + self.config["clearance"]

    @cached_property
    def _pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Every pair (i, j), i < j, in ``np.triu_indices`` order: the columns of :meth:`intrusion`."""
        return np.triu_indices(self.n_robots, k=1)

    def intrusion(self, x: np.ndarray) -> np.ndarray:
        """Each pair's intrusion into the safe distance, ``max(0, 1 - d_ij / (2 r + clearance))`` ``[E, pairs]``
        (kept for the array it was computed from: a step asks for it twice, for the count and for the cost).

        Exact, at the cost of one coordinate for most pairs: ``|x_i - x_j| <= d_ij``, so only the pairs closer
        than the safe distance along the line (a few in 10^3) need their distance."""
        if getattr(self, "_intrusion_of", None) is not x:
            (i, j), s = self._pairs, self.safe_distance
            along = np.ascontiguousarray(x[..., 0])
            gap_x = np.take(along, i, axis=1)
            gap_x -= np.take(along, j, axis=1)
            near = np.flatnonzero(np.abs(gap_x) < s * (1 + 1e-9))  # flat [E, pairs] indices
            env, pair = np.divmod(near, len(i))
            gx, gy = gap_x.ravel()[near], x[env, i[pair], 1] - x[env, j[pair], 1]
            square = gx * gx + gy * gy
            inside = square < s**2 * (1 + 1e-9)
            intrusion = np.zeros(gap_x.shape)
            intrusion.ravel()[near[inside]] = np.maximum(0.0, 1.0 - np.sqrt(square[inside]) / s)
            self._intrusion_of, self._intrusion = x, intrusion
        return self._intrusion

    def count_collisions(self, x):
        return (self.intrusion(x) > 0).sum(axis=1)

    def reward_terms(self, x, x_hat, u, err, hits):
        """eq. (9) in mean form, and the collision cost by how deep the pairs intrude (a count is flat until a
        pair clears the safe distance: it gives no signal for how far to swerve)."""
        terms = super().reward_terms(x, x_hat, u, err, hits)
        terms["consensus"] = np.exp(-err.mean(axis=1) / self.length_scale)
        terms["collision_cost"] = -self.collision_cost * self.intrusion(x).sum(axis=1)
        return terms


if __name__ == "__main__":
    from pz_envs.demo import main

    main("crossing")
