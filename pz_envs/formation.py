"""``formation``: n planar robots reach offsets on a circle (paper, section 3.2).

Robots are discs (spheres of radius ``r = robot_radius`` in the plane z = 0)
on two slides. Offsets ``c_i = R (cos 2 pi i / n, sin 2 pi i / n)``, so
consensus ``x^_1 = ... = x^_n`` is the circle formation around the rendezvous
point. ``R = max(0.5, 1.5 r / sin(pi / n))`` keeps neighbouring goals 1.5
diameters apart.

Error (eq. 9 generalised to a leaderless team): ``e_i = ||x^_i - mean_j x^_j||``.
Success: every ``e_i < tolerance`` at the end, whatever the contacts on the way (version 2; version 1 also
asked for no collision in the episode, which no first-order consensus law avoids on these starts,
``benchmarks/notebooks/formation_convex.py``): formation is the convergence-speed benchmark. Collisions are
counted and reported apart (``info["collisions"]``, ``info["collided"]``), and
``info["collision_free_success"]`` is the old rule. A collision is a pair of robots in contact: robots are the only colliding geoms, so it is
MuJoCo's contact count of the last substep; each pair in contact costs
``collision_cost`` per step. Starts: each robot in its own cell (side ``3.5 r``) of a
jittered grid over a square 1 m wider than the circle on every side, so
straight-line paths cross and the unshaped linear law collides on part of
the starts.

Physics: timestep 10 ms (contact time constant 20 ms = 2 steps, MuJoCo's
stability rule) x 5 substeps = 50 ms control period; velocity servo
``kv = 20 N s/m`` on 1 kg (time constant 50 ms, force limit 20 N),
``|u| <= 1 m/s``; force control ``|tau| <= 5 N`` per axis. Sliding friction
0.1 between robots (smooth discs: a glancing contact slides off instead of
locking the pair).
"""

from __future__ import annotations

import mujoco
import numpy as np

from pz_envs.controllers import LinearLaw
from pz_envs.core import BatchedMultiRobotEnv
from pz_envs.mjcf import mjcf, robot_actuators, robot_body, sample_cells


class Formation(BatchedMultiRobotEnv):
    name = "formation"
    version = 2  # 2: success = every robot at its offset at the end; collisions reported apart
    success_needs_no_collision = False
    dim = 2
    controls = ("velocity", "force")
    episode_length = 200
    timestep = 0.01
    substeps = 5
    control_costs = {"velocity": 0.01, "force": 0.002}
    collision_cost = 0.1
    linear_law = LinearLaw(gain=1.0, damping=2.0)
    task_defaults = {
        "robot_radius": 0.1,
        "tolerance": 0.05,
        "mass": 1.0,
        "v_max": 1.0,
        "f_max": 5.0,
        "friction": 0.1,
    }

    @property
    def circle_radius(self) -> float:
        return max(0.5, 1.5 * self.config["robot_radius"] / np.sin(np.pi / self.n_robots))

    def goal_offsets(self) -> np.ndarray:
        phi = 2 * np.pi * np.arange(self.n_robots) / self.n_robots
        return self.circle_radius * np.stack([np.cos(phi), np.sin(phi)], axis=1)

    def build_model(self):
        c = self.config
        r = c["robot_radius"]
        palette = np.array([[0.85, 0.3, 0.25], [0.25, 0.5, 0.85], [0.3, 0.7, 0.35], [0.9, 0.7, 0.2]])
        bodies = "".join(
            robot_body(
                i,
                2,
                f'<geom type="sphere" size="{r}" friction="{c["friction"]} 0.005 0.0001" '
                f'rgba="{" ".join(map(str, palette[i % 4]))} 1"/>',
                c["mass"],
                0.4 * c["mass"] * r * r,
            )
            for i in range(self.n_robots)
        )
        half = self._half_width() + 0.5
        floor = f'<geom type="plane" size="{half} {half} 0.1" pos="0 0 -{r}" rgba=".9 .9 .9 1" contype="0" conaffinity="0"/>'
        camera = f'<camera name="overview" pos="0 0 {2.4 * half}" xyaxes="1 0 0 0 1 0"/>'
        actuators = robot_actuators(
            self.n_robots, 2, self.control, c["v_max"], c["f_max"] if self.control == "force" else 20.0, 20.0
        )
        return mujoco.MjModel.from_xml_string(mjcf(self.name, self.timestep, floor + bodies, actuators, camera))

    def _half_width(self) -> float:
        return self.circle_radius + 0.5

    def sample_positions(self, rng, m):
        r = self.config["robot_radius"]
        cell = 3.5 * r
        g = max(int(np.ceil(2 * self._half_width() / cell)), int(np.ceil(np.sqrt(2 * self.n_robots))))
        ticks = (np.arange(g) - (g - 1) / 2) * cell
        centres = np.stack(np.meshgrid(ticks, ticks, indexing="ij"), axis=-1).reshape(-1, 2)
        return sample_cells(rng, m, self.n_robots, centres, r / 2)  # discs >= r/2 apart

    def errors(self, x_hat):
        return np.linalg.norm(x_hat - x_hat.mean(axis=1, keepdims=True), axis=-1)

    def achieved(self, x, x_hat):
        return (self.errors(x_hat) < self.config["tolerance"]).all(axis=1)

    def count_collisions(self, x):
        return self.contact_count()


if __name__ == "__main__":
    from pz_envs.demo import main

    main("formation")
