"""``placing`` (RidgebackFrankaPlacingEnv, paper section 4.1): two objects into a held container.

Three Franka arms on holonomic Ridgeback-like platforms (planar x, y, yaw). Robot 0 holds an
open rectangular container at the end of a handle; robots 1 and 2 approach from either side,
each holding a cube of half-size ``CUBE``. The goal offsets ``c_1, c_2`` put the cubes side by
side on the container floor, ``GOAL_Y`` either side of its centre.

Control: velocity (first-order law, eq. 8). The action ``u_i`` is a TCP velocity in m/s, at
most ``u_max`` per axis; :func:`pz_envs.franka_control.dls_velocity` maps it through damped
least squares over the platform and arm joints (platform motion weighted ``BASE_WEIGHT`` times
costlier), holding the tool orientation, into the integrated-velocity servos of all ten joints.
Success: both ``e_i < tolerance`` (2 cm: the cube resting inside the container, whose walls
stand ``WALL_HEIGHT`` above its floor) and no collision between robots in the episode.
Starts: the cubes ``APPROACH`` outside the container and ``LIFT`` above their goals, jittered.

Physics: timestep 4 ms, 10 substeps (control at 25 Hz); see FRANKA.md.
"""

from __future__ import annotations

import numpy as np

from pz_envs import controllers
from pz_envs.controllers import LinearLaw
from pz_envs.franka import QDOT_MAX, TAU_MAX, BaseSpec, Robot, Scene
from pz_envs.franka_control import dls_velocity
from pz_envs.franka_task import FrankaTeamTask, world_aligned
from pz_envs.mjcf import box

CUBE = 0.025
WOOD = ".3 .6 .4 1"  # the container's colour
INNER = (0.11, 0.19)  # container inner half-sizes (x, y)
WALL, WALL_HEIGHT, DROP, HANDLE = 0.01, 0.05, 0.10, 0.28  # floor top DROP below robot 0's TCP
GOAL_Y = 0.09
APPROACH, LIFT = 0.25, 0.12
X0 = np.array([0.0, 0.0, 0.72])  # robot 0's nominal TCP
BASE_WEIGHT = 4.0
K_O, K_POSTURE, DAMPING = 5.0, 1.0, 0.05
KP_ARM = np.array([2000.0, 2000.0, 2000.0, 2000.0, 500.0, 500.0, 500.0])
KP_BASE = 2.0e4


def container() -> tuple[str, ...]:
    """The open container in robot 0's world-aligned tool frame, with its handle."""
    (hx, hy), t, h, z = INNER, WALL, WALL_HEIGHT, -DROP
    cx = HANDLE
    bar = (HANDLE - hx - t) / 2
    return (
        box((0, 0, (z + h) / 2), (0.012, 0.012, -(z + h) / 2), WOOD),
        box((bar, 0, z + h - 0.01), (bar, 0.012, 0.01), WOOD),
        box((cx, 0, z - t / 2), (hx + t, hy + t, t / 2), WOOD),
        box((cx - hx - t / 2, 0, z + h / 2), (t / 2, hy + t, h / 2), WOOD),
        box((cx + hx + t / 2, 0, z + h / 2), (t / 2, hy + t, h / 2), WOOD),
        box((cx, hy + t / 2, z + h / 2), (hx, t / 2, h / 2), WOOD),
        box((cx, -hy - t / 2, z + h / 2), (hx, t / 2, h / 2), WOOD),
    )


def cube() -> tuple[str, ...]:
    return (f'<geom type="box" size="{CUBE} {CUBE} {CUBE}" rgba=".85 .45 .15 1"/>',)


class Placing(FrankaTeamTask):
    name = "placing"
    version = 2  # 2: reward length scale 0.1 m (was 1 m, eq. 9 in metres)
    mobile = True
    platform = BaseSpec()
    controls = ("velocity",)
    episode_length = 150
    timestep = 0.004
    substeps = 10
    control_costs = {"velocity": 0.01}
    # The consensus reward exp(-sum_i e_i / l) at l = 1 m spans 111 (the initial law, its cubes jammed against
    # the container's walls) to 138 (a law that lifts them over: success 0.97) per episode, and PPO on the ICNN
    # found no way up in 1M steps on 2 of 5 seeds; at l = 0.1 m the same laws span 8 to 93 and the ICNN
    # learns on every seed tried (benchmarks/TRAINING.md, "placing").
    length_scale = 0.1
    linear_law = LinearLaw(gain=1.0, damping=2.0)
    task_defaults = {"u_max": 0.25, "tolerance": 0.02}
    start_jitter = np.array([[0.02, 0.02, 0.02], [0.05, 0.04, 0.04], [0.05, 0.04, 0.04]])

    def goal_offsets(self):
        z = -DROP + CUBE + 0.002
        return np.array([[0.0, 0.0, 0.0], [HANDLE, GOAL_Y, z], [HANDLE, -GOAL_Y, z]])

    def robots(self):
        c = X0 + self.goal_offsets()
        side_x, side_y = c[1, 0] + 0.25, GOAL_Y + APPROACH + 0.45
        return [
            Robot(
                (X0[0] - 0.5, X0[1]),
                0.0,
                mobile=True,
                held=container(),
                held_density=1000.0,
                held_quat=world_aligned(0.0),
            ),
            Robot(
                (side_x, side_y),
                -np.pi / 2,
                mobile=True,
                held=cube(),
                held_density=700.0,
                held_quat=world_aligned(-np.pi / 2),
            ),
            Robot(
                (side_x, -side_y),
                np.pi / 2,
                mobile=True,
                held=cube(),
                held_density=700.0,
                held_quat=world_aligned(np.pi / 2),
            ),
        ]

    def physics(self):
        acts = []
        for i in range(self.n_robots):
            for axis in ("x", "y", "yaw"):
                kp = KP_BASE if axis != "yaw" else KP_BASE / 4
                acts.append(
                    f'<intvelocity joint="r{i}_base_{axis}" kp="{kp}" kv="{2 * np.sqrt(kp * 150):.5g}" '
                    f'ctrlrange="-0.5 0.5" forcerange="-5000 5000"/>'
                )
            for k in range(7):
                acts.append(
                    f'<intvelocity joint="r{i}_joint{k + 1}" kp="{KP_ARM[k]}" kv="{0.1 * KP_ARM[k]:.5g}" '
                    f'ctrlrange="{-QDOT_MAX[k]} {QDOT_MAX[k]}" forcerange="{-TAU_MAX[k]} {TAU_MAX[k]}" '
                    f'inheritrange="1"/>'
                )
        return Scene(
            timestep=self.timestep,
            iterations=30,
            ls_iterations=10,
            actuators=tuple(acts),
            camera=((2.3, -1.6, 1.9), (0.1, 0.0, 0.5)),
        )

    def start_centres(self):
        lift = np.array([[0.0, 0.0, 0.0], [0.0, APPROACH, LIFT], [0.0, -APPROACH, LIFT]])
        return X0 + self.goal_offsets() + lift

    def command(self, u, q, qdot, jac):
        weight = np.array([BASE_WEIGHT] * 3 + [1.0] * 7)
        qdot_max = np.concatenate([[0.5, 0.5, 0.5], QDOT_MAX])
        return dls_velocity(
            jac,
            u,
            self.orientation_errors(),
            q,
            self.posture,
            k_o=K_O,
            k_posture=K_POSTURE,
            damping=DAMPING,
            weight=weight,
            qdot_max=qdot_max,
        )

    def scripted_actions(self, k_p: float = 3.0, hover: float = 0.08, above: float = 0.01) -> np.ndarray:
        """Over-then-down velocities (:func:`pz_envs.controllers.over_then_down`), ``[E, n, 3]``."""
        return controllers.over_then_down(self, k_p, hover, above)


if __name__ == "__main__":
    from pz_envs.demo import main

    main("placing")
