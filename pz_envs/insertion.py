"""``insertion`` (FrankaInsertionEnv, paper section 4.1): two pegs into a block held by a third arm.

Three fixed-base Franka arms. Robot 0 holds a block with two square through-sockets along the
world y axis, at ``x = +-HOLE_X`` of the block centre; robots 1 and 2, on either side, hold
capsule pegs of radius ``PEG_RADIUS`` pointing at the block. Socket width = peg diameter +
``CLEARANCE`` (1 mm). The goal offsets ``c_1, c_2`` put each peg tip ``DEPTH`` inside its socket.

Control: force (second-order law, eq. 4). The action ``u_i`` is a TCP force in N, at most
``u_max`` per axis; :func:`pz_envs.franka_control.impedance_torque` maps it to joint torques with
orientation stiffness ``K_R`` / ``D_R``, null-space posture ``K_N`` / ``D_N`` and the engine's
gravity compensation. Success: both ``e_i < tolerance`` (1 cm: the tip at least 2 cm deep, which
the 0.5 mm radial clearance admits only inside the socket) and no collision between robots.
Starts: each peg ``STANDOFF`` in front of its socket, jittered, so a straight approach meets the
block face off the socket axis.

Physics: timestep 1 ms, 10 substeps (control at 100 Hz); see FRANKA.md for the contact settings.
"""

from __future__ import annotations

import numpy as np

from pz_envs import controllers
from pz_envs.controllers import LinearLaw
from pz_envs.franka import TAU_MAX, Robot, Scene
from pz_envs.franka_control import impedance_torque
from pz_envs.franka_task import FrankaTeamTask, world_aligned
from pz_envs.mjcf import box

PEG_RADIUS = 0.01
PEG_LENGTH = 0.16  # TCP to the centre of the peg's hemispherical tip
CLEARANCE = 0.001  # socket width minus peg diameter
WALL = 0.01
HOLE_X = 0.04
TUBE_HALF = 0.04  # half length of a socket along y
BLOCK_DROP = 0.12  # block centre below robot 0's TCP
DEPTH = 0.03  # peg tip depth inside the socket at the goal
STANDOFF = 0.10
X0 = np.array([0.5, 0.0, 0.35])  # robot 0's nominal TCP
K_R, D_R, K_N, D_N = 50.0, 3.0, 5.0, 1.0


def socket_block() -> tuple[str, ...]:
    """The socket block in robot 0's world-aligned tool frame: two square tubes and a handle."""
    w, t, z = PEG_RADIUS + CLEARANCE / 2, WALL, -BLOCK_DROP
    geoms = [
        box((0, 0, z / 2 + (w + t) / 2), (0.012, 0.012, (BLOCK_DROP - w - t) / 2)),
        box((0, 0, z + w + t / 2), (HOLE_X, TUBE_HALF, t / 2)),
    ]
    for hx in (HOLE_X, -HOLE_X):
        geoms += [
            box((hx, 0, z + w + t / 2), (w + t, TUBE_HALF, t / 2)),
            box((hx, 0, z - w - t / 2), (w + t, TUBE_HALF, t / 2)),
            box((hx - w - t / 2, 0, z), (t / 2, TUBE_HALF, w)),
            box((hx + w + t / 2, 0, z), (t / 2, TUBE_HALF, w)),
        ]
    return tuple(geoms)


def peg(side: int) -> tuple[str, ...]:
    """A peg pointing along ``-side * y`` from the TCP, in the world-aligned tool frame."""
    return (f'<geom type="capsule" fromto="0 0 0 0 {-side * PEG_LENGTH} 0" size="{PEG_RADIUS}" rgba=".2 .55 .85 1"/>',)


class Insertion(FrankaTeamTask):
    name = "insertion"
    controls = ("force",)
    episode_length = 200
    timestep = 0.001
    substeps = 10
    control_costs = {"force": 0.002}
    linear_law = LinearLaw(gain=30.0, damping=40.0)
    task_defaults = {"u_max": 20.0, "tolerance": 0.01}
    start_jitter = np.array([[0.02, 0.02, 0.02], [0.04, 0.02, 0.04], [0.04, 0.02, 0.04]])

    def goal_offsets(self):
        tip = TUBE_HALF - DEPTH + PEG_LENGTH
        return np.array([[0.0, 0.0, 0.0], [HOLE_X, tip, -BLOCK_DROP], [-HOLE_X, -tip, -BLOCK_DROP]])

    def robots(self):
        c = self.goal_offsets()
        reach = 0.45  # base to the TCP start, horizontally
        return [
            Robot((0.0, 0.0), 0.0, held=socket_block(), held_density=2700.0, held_quat=world_aligned(0.0)),
            Robot(
                (X0[0] + c[1, 0], X0[1] + c[1, 1] + STANDOFF + reach),
                -np.pi / 2,
                held=peg(1),
                held_density=2700.0,
                held_quat=world_aligned(-np.pi / 2),
            ),
            Robot(
                (X0[0] + c[2, 0], X0[1] + c[2, 1] - STANDOFF - reach),
                np.pi / 2,
                held=peg(-1),
                held_density=2700.0,
                held_quat=world_aligned(np.pi / 2),
            ),
        ]

    def physics(self):
        motors = tuple(
            f'<motor joint="r{i}_joint{k + 1}" ctrlrange="{-TAU_MAX[k]} {TAU_MAX[k]}"/>'
            for i in range(self.n_robots)
            for k in range(7)
        )
        return Scene(
            timestep=self.timestep,
            iterations=50,
            ls_iterations=20,
            impratio=1.0,
            solref=(0.002, 1.0),
            solimp=(0.95, 0.99, 0.0005),
            actuators=motors,
            camera=((1.75, -1.0, 0.95), (0.45, 0.0, 0.3)),
        )

    def start_centres(self):
        c = self.goal_offsets()
        approach = np.array([[0.0, 0.0, 0.0], [0.0, STANDOFF, 0.0], [0.0, -STANDOFF, 0.0]])
        return X0 + c + approach

    def command(self, u, q, qdot, jac):
        return impedance_torque(
            jac, qdot, u, self.orientation_errors(), q, self.posture, k_r=K_R, d_r=D_R, k_n=K_N, d_n=D_N, damping=0.05
        )

    def scripted_actions(self, k_p: float = 300.0, k_d: float = 40.0, aligned: float = 0.002) -> np.ndarray:
        """Align-then-insert forces (:func:`pz_envs.controllers.align_then_insert`), ``[E, n, 3]``."""
        return controllers.align_then_insert(self, DEPTH, k_p, k_d, aligned)


if __name__ == "__main__":
    from pz_envs.demo import main

    main("insertion")
