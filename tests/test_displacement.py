"""What the displacement protocol moves: the robots and what they carry always, a task's static bodies only when
the task lists them in ``displaced_bodies`` - then a task with a static obstacle stays exactly as solvable when
the team is moved, and the obstacle is where the team is."""

import mujoco
import numpy as np
import pytest

from pz_envs.controllers import linear_consensus
from pz_envs.formation import Formation
from pz_envs.mjcf import mjcf, robot_actuators, robot_body

SHIFT = np.array([3.0, -2.0])


class Pillar(Formation):
    """``formation`` around a static pillar at the origin that the discs run into (a collision: any contact)."""

    name = "pillar_test"

    def build_model(self):
        r = self.config["robot_radius"]
        discs = "".join(
            robot_body(i, 2, f'<geom type="sphere" size="{r}"/>', 1.0, 0.4 * r * r) for i in range(self.n_robots)
        )
        pillar = '<body name="pillar" pos="0 0 0"><geom type="cylinder" size="0.3 0.2"/></body>'
        floor = '<body name="floor"><geom type="plane" size="5 5 .1" pos="0 0 -.2" contype="0" conaffinity="0"/></body>'
        actuators = robot_actuators(self.n_robots, 2, self.control, 1.0, 20.0, 20.0)
        camera = '<camera name="overview" pos="0 0 6" xyaxes="1 0 0 0 1 0"/>'
        return mujoco.MjModel.from_xml_string(mjcf(self.name, self.timestep, floor + pillar + discs, actuators, camera))


class MovedPillar(Pillar):
    displaced_bodies = ("pillar",)


def episode(core, shift) -> dict:
    """The linear law for one episode of every simulation from the same seeded starts, moved by ``shift``."""
    obs, _ = core.reset(seed=0, options={"displacement": shift})
    record = {"obs": [], "reward": [], "collisions": np.zeros(core.num_envs)}
    for _ in range(core.episode_length):
        obs, _, reward, _, _, info = core.step(
            linear_consensus(obs, core.layout, core.linear_law.gain, core.linear_law.damping)
        )
        record["obs"].append(obs)
        record["reward"].append(reward)
        record["collisions"] += info["collisions"]
    return record


def pillar_position(core, env: int = 0) -> np.ndarray:
    model = core.batch.get_model(env)
    return model.body_pos[model.body("pillar").id]


def test_a_declared_obstacle_moves_with_the_team():
    core = MovedPillar(num_envs=8, n_robots=4, seed=0)
    still, moved = episode(core, [0.0, 0.0]), episode(core, SHIFT)
    np.testing.assert_allclose(pillar_position(core), [*SHIFT, 0.0])
    assert still["collisions"].sum() > 0  # the pillar is in the way
    np.testing.assert_array_equal(moved["collisions"], still["collisions"])  # the same task, moved
    np.testing.assert_allclose(np.array(moved["obs"]), np.array(still["obs"]), atol=1e-9)
    np.testing.assert_allclose(np.array(moved["reward"]), np.array(still["reward"]), atol=1e-9)


def test_an_undeclared_obstacle_stays_where_it_is():
    core = Pillar(num_envs=8, n_robots=4, seed=0)
    still, moved = episode(core, [0.0, 0.0]), episode(core, SHIFT)
    np.testing.assert_allclose(pillar_position(core), 0.0)
    assert moved["collisions"].sum() < still["collisions"].sum()  # the moved team never meets it: another task


def test_only_static_bodies_can_be_declared():
    class Wrong(Pillar):
        displaced_bodies = ("robot0",)

    with pytest.raises(
        ValueError, match=r"\['robot0'\] are not static bodies of its model; static bodies: floor, pillar"
    ):
        Wrong(num_envs=1)
