"""``docking``: n planar robots close into a compact formation in time without ever moving faster than a limit.

The goal is a square grid of slots, pitch ``p`` (offsets ``c_i`` centred on the team), so consensus
``x^_1 = ... = x^_n`` docks robot i in slot i. The robots start scattered around their slots, each uniformly in
a disc of radius ``start_radius``. Success: every ``e_i = ||x^_i - mean_j x^_j|| < tolerance`` at the end and no
robot ever faster than ``v_dock`` (its speed ``||xdot_i||`` after every control period): a speed limit for robots
that share space with people or dock against each other. Speeding is the task's collision (the unsafe event its
success forbids: ``info["collisions"]`` counts the robots over the limit, ``info["collided"]`` whether any was).
The discs pass through each other (contacts off): avoiding each other is ``crossing``'s question, not this one's.

What makes it a learning task: under a linear law ``u_i = -k y_i`` a robot's speed is ``k |y_i|``, largest at
the start, while the time to converge grows like ``1 / k``. A gain low enough for the start's largest
aggregate is too slow to finish in the episode, a gain fast enough breaks the limit in the first periods: no
scalar gain does both. A potential whose gradient saturates does - the in-class oracle of
``benchmarks/certify.py`` (:meth:`Docking.oracle_laws`) is the untrained law with ``P`` the Huber function
(:class:`~marl_consensus.HuberPotential`), quadratic near consensus and linear beyond ``|y| = v_cruise / k``:
every robot cruises at ``v_cruise = 0.9 v_dock`` (10% under the limit: the velocity servo's margin) until its
aggregate error is small and then converges as the linear law does. What a robot observes decides which regime it
is in, so the shape of ``P`` - how the action's size depends on the observation's - is what must be learned.

Time that fits the graph (:mod:`pz_envs.horizon`): the untrained law's gain is ``0.2 / (Delta dt)``, and the
episode is ``horizon_slack`` (2; 4 under force control) times the time that law needs to bring 99% of these starts
within the tolerance, plus the travel time ``D_99 / v_cruise`` (``D_99``: the 99% quantile over the formula's starts of the largest
distance ``max_i e_i`` a robot must cover), at least 40 steps.

Physics: timestep 10 ms x 5 substeps = 50 ms control period; velocity servo ``kv = 20 N s/m`` on 1 kg (no
overshoot: the speed approaches the command from below), ``|u| <= v_max = 2 v_dock = 0.6 m/s`` per axis: the
actuators can break the limit (a diagonal command by 2.8x), and the exploration noise, a fraction of this range,
stays of the limit's order. Force control (eq. 4, ``control="force"``): ``|tau| <= 5 N`` per axis on 1 kg, the
untrained law's stiffness ``(0.2 / (Delta dt))^2`` and its fastest single damping (:mod:`pz_envs.horizon`); the
robots carry momentum, so a law must brake before the slots as well as cruise under the limit.

Reward (eq. 9, mean form): ``exp(-mean_i e_i / l) - control_cost ||u|| - collision_cost * sum_i max(0,
||xdot_i|| / v_dock - 1)``, l = 0.2 m, collision_cost 1: the cost grows with how far a robot is over the limit.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from marl_consensus import Head, HuberConsensusHead
from pz_envs import horizon
from pz_envs.core import BatchedMultiRobotEnv, CentredFormation
from pz_envs.mjcf import mjcf, planar_discs, robot_actuators


class Docking(CentredFormation, horizon.GraphTimed, BatchedMultiRobotEnv):
    name = "docking"
    version = 1
    dim = 2
    controls = ("velocity", "force")
    timestep = 0.01
    substeps = 5
    control_costs = {"velocity": 0.01, "force": 0.002}
    collision_cost = 1.0
    length_scale = 0.2
    gain_step = 0.2  # the untrained law's step k dt Delta (pz_envs.horizon.consensus_gain)
    min_steps = 40
    cruise_fraction = 0.9  # the oracle's speed, a fraction of v_dock
    task_defaults = {
        "robot_radius": 0.1,
        "pitch": 0.3,
        "start_radius": 0.5,
        "tolerance": 0.05,
        "v_dock": 0.3,
        "mass": 1.0,
        "v_max": 0.6,
        "f_max": 5.0,
        "kv": 20.0,
    }

    def __init__(self, *args, episode_length: int | None = None, **kwargs):
        super().__init__(*args, episode_length=episode_length, **kwargs)
        c = self.config
        if c["pitch"] <= 2 * c["robot_radius"]:
            raise ValueError(f"pitch {c['pitch']} m must exceed the robots' diameter {2 * c['robot_radius']} m")
        if not 0 < c["v_dock"] < c["v_max"]:
            raise ValueError(f"v_dock must lie in (0, v_max = {c['v_max']}) m/s, got {c['v_dock']}")
        if c["start_radius"] <= 0:
            raise ValueError(f"start_radius must be > 0, got {c['start_radius']}")
        self.fit_time_to_graph(episode_length)

    @property
    def horizon_slack(self) -> float:
        """How much slower than the untrained law the oracle may be: 2 under eq. (8) (it converges as that law
        does once it is near consensus); 4 under eq. (4), whose oracle's damping is up to 4 times the untrained's."""
        return 2.0 if self.order == 1 else 4.0

    @property
    def cruise_speed(self) -> float:
        """``v_cruise = 0.9 v_dock``: the oracle's speed while it is far from consensus."""
        return self.cruise_fraction * self.config["v_dock"]

    def travel_time(self) -> float:
        """``D_99 / v_cruise``: the largest distance 99% of the formula's starts ask a robot to cover, at the
        oracle's speed."""
        starts = self.horizon_starts()
        reach = np.linalg.norm(starts - starts.mean(axis=1, keepdims=True), axis=-1).max(axis=1)
        return float(np.quantile(reach, 0.99)) / self.cruise_speed

    def oracle_laws(self) -> dict[str, Head]:
        """The in-class oracle: ``P`` the Huber function of gain k (the untrained law's stiffness).

        Eq. (8): radius ``v_cruise / k``, so that ``|u_i| <= v_cruise``. Eq. (4): the force on robot i,
        ``-D xdot_i - sum_j [grad P(y_i) - grad P(y_j)]``, drives a unit mass whose speed never exceeds the largest
        ``|sum_j ...| / D <= 2 Delta k c / D`` it meets (``d|v|/dt <= |F| - D |v|``), so the radius is
        ``c = v_cruise D / (2 Delta k)``; the damping D is 1, 2 or 4 times the untrained law's, chosen per cell by
        ``benchmarks/certify.py`` on selection episodes."""
        k = self.linear_law.gain
        if self.order == 1:
            return {"huber": HuberConsensusHead(self.layout, gain=k, radius=self.cruise_speed / k)}
        laws = {}
        for f in (1, 2, 4):
            damping = f * self.linear_law.damping
            radius = self.cruise_speed * damping / (2 * self.graph.max_degree * k)
            laws[f"huber_D{f:g}"] = HuberConsensusHead(self.layout, gain=k, radius=radius, damping=damping)
        return laws

    # ------------------------------------------------------------- model
    def goal_offsets(self) -> np.ndarray:
        cols = math.ceil(math.sqrt(self.n_robots))
        i = np.arange(self.n_robots)
        grid = np.stack([i % cols, i // cols], axis=1).astype(np.float64) * self.config["pitch"]
        return grid - grid.mean(axis=0)

    def build_model(self):
        c = self.config
        r = c["robot_radius"]
        bodies = planar_discs(self.n_robots, r, c["mass"])
        half = math.ceil(math.sqrt(self.n_robots)) * c["pitch"] / 2 + c["start_radius"] + 0.5
        floor = (
            f'<geom type="plane" size="{half} {half} 0.1" pos="0 0 -{r}" rgba=".9 .9 .9 1" '
            'contype="0" conaffinity="0"/>'
        )
        camera = f'<camera name="overview" pos="0 0 {2.4 * half + 1}" xyaxes="1 0 0 0 1 0"/>'
        actuators = robot_actuators(
            self.n_robots, 2, self.control, c["v_max"], c["f_max"] if self.order == 2 else 20.0, c["kv"]
        )
        return mujoco.MjModel.from_xml_string(mjcf(self.name, self.timestep, floor + bodies, actuators, camera))

    # ------------------------------------------------------------- starts, goal, speeding
    def sample_positions(self, rng, m):
        """Each robot uniformly in the disc of radius ``start_radius`` around its slot, ``[m, n, 2]``."""
        n = self.n_robots
        radius = self.config["start_radius"] * np.sqrt(rng.random((m, n)))
        angle = 2 * np.pi * rng.random((m, n))
        return self.offsets + np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=-1)

    def excess_speed(self, x: np.ndarray) -> np.ndarray:
        """Each robot's speed over the limit, ``max(0, ||xdot_i|| / v_dock - 1)`` ``[E, n]`` (kept for the step
        whose positions ``x`` it was computed with: a step asks for it twice, for the count and for the cost)."""
        if getattr(self, "_excess_of", None) is not x:
            v = self._qvel.reshape(self.num_envs, self.n_robots, 2)
            speed = np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2)
            self._excess_of, self._excess = x, np.maximum(0.0, speed / self.config["v_dock"] - 1.0)
        return self._excess

    def count_collisions(self, x):
        return (self.excess_speed(x) > 0).sum(axis=1)

    def reward_terms(self, x, x_hat, u, err, hits):
        """eq. (9) in mean form, and the speeding cost by how far each robot is over the limit (a count is flat
        until a robot is under it: it gives no signal for how much to slow down)."""
        terms = super().reward_terms(x, x_hat, u, err, hits)
        terms["consensus"] = np.exp(-err.mean(axis=1) / self.length_scale)
        terms["collision_cost"] = -self.collision_cost * self.excess_speed(x).sum(axis=1)
        return terms


if __name__ == "__main__":
    from pz_envs.demo import main

    main("docking")
