"""A user's own task in one file: ``rendezvous``, 3-D robots meeting at a point.

Subclass :class:`pz_envs.BatchedMultiRobotEnv`, declare the model, offsets, start distribution, errors,
goal, collisions and (optionally) the reward's terms, and register it when the module is imported::

    python examples/custom_task.py                       # runs the PettingZoo API test on it
    cd examples && python -m algos.train task=custom task.module=custom_task task.name=rendezvous n_robots=4
    python -m algos.evaluate checkpoint=runs/<run>/checkpoints/last.pt task_module=custom_task   # named again
    cd examples && python -m algos.bench.sweep +experiment=custom task.module=custom_task task.name=rendezvous

A task with static scenery that matters (an obstacle) lists those bodies in ``displaced_bodies``, so that the
displacement protocol moves them with the team (pz_envs/README.md, "Your own task").

``pz_envs.make("rendezvous", n_robots=5)`` is then a PettingZoo ``ParallelEnv`` and
``pz_envs.make_batched("rendezvous", num_envs=256)`` the batched core that the TorchRL trainer steps.
"""

import mujoco
import numpy as np

import pz_envs
from pz_envs.mjcf import mjcf, robot_actuators, robot_body, sample_cells


class Rendezvous(pz_envs.BatchedMultiRobotEnv):
    name = "rendezvous"
    dim = 3
    controls = ("velocity",)
    episode_length = 100
    timestep = 0.01
    substeps = 5
    task_defaults = {"radius": 0.05, "tolerance": 0.12}

    def goal_offsets(self):
        return np.zeros((self.n_robots, 3))  # meet at one point: x_1 = ... = x_n

    def build_model(self):
        r = self.config["radius"]
        bodies = "".join(
            robot_body(i, 3, f'<geom type="sphere" size="{r}" rgba=".2 .6 .9 1"/>', 1.0, 1e-3)
            for i in range(self.n_robots)
        )
        actuators = robot_actuators(self.n_robots, 3, "velocity", v_max=1.0, f_max=20.0, kv=20.0)
        camera = '<camera name="overview" pos="0 -3 2" xyaxes="1 0 0 0 .55 .83"/>'
        return mujoco.MjModel.from_xml_string(mjcf(self.name, self.timestep, bodies, actuators, camera))

    def sample_positions(self, rng, m):
        ticks = np.linspace(-0.8, 0.8, 5)
        centres = np.stack(np.meshgrid(ticks, ticks, ticks), axis=-1).reshape(-1, 3)
        return sample_cells(rng, m, self.n_robots, centres, 0.1)

    def errors(self, x_hat):
        return np.linalg.norm(x_hat - x_hat.mean(axis=1, keepdims=True), axis=-1)

    def achieved(self, x, x_hat):
        return (self.errors(x_hat) < self.config["tolerance"]).all(axis=1)

    def count_collisions(self, x):
        return np.zeros(x.shape[0], dtype=np.int64)  # touching is the goal here

    def reward_terms(self, x, x_hat, u, err, hits):
        terms = super().reward_terms(x, x_hat, u, err, hits)  # consensus, control_cost, collision_cost
        terms["spread_cost"] = -0.1 * err.max(axis=1)  # a named term of our own: the straggler's distance
        return terms


pz_envs.register("rendezvous", batched=Rendezvous)

if __name__ == "__main__":
    from pettingzoo.test import parallel_api_test

    parallel_api_test(pz_envs.make("rendezvous", n_robots=4, topology="ring"), num_cycles=100)
