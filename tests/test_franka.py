"""The Franka model, its controllers and the two paper tasks (placing, insertion)."""

from __future__ import annotations

import pz_envs  # first: it selects the headless GL backend before mujoco loads  # isort: skip

import mujoco
import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from pz_envs import franka as F
from pz_envs.controllers import linear_consensus
from pz_envs.franka_control import TeamKinematics, rotation_z, translation

TASKS = ("placing", "insertion")


def _two_arm_model():
    robots = [F.Robot((0.3, -0.2), base_yaw=0.4), F.Robot((0.0, 1.0), base_yaw=-1.2, mobile=True)]
    return robots, mujoco.MjModel.from_xml_string(F.scene_xml(robots, F.Scene(timestep=0.002)))


def test_model_frames_are_the_dh_frames():
    robots, m = _two_arm_model()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(F.Q_LOW, F.Q_HIGH)
        d.qpos[:7] = q
        mujoco.mj_kinematics(m, d)
        base = translation([0.3, -0.2, 0.0]) @ rotation_z(0.4)
        frames = base @ F.forward_kinematics(q)
        for k in range(1, 8):
            body = m.body(f"r0_link{k}").id
            np.testing.assert_allclose(d.xpos[body], frames[k - 1, :3, 3], atol=1e-9)
            np.testing.assert_allclose(d.xmat[body].reshape(3, 3), frames[k - 1, :3, :3], atol=1e-9)
        tcp = base @ F.tcp_pose(q)
        site = m.site("r0_tcp").id
        np.testing.assert_allclose(d.site_xpos[site], tcp[:3, 3], atol=1e-9)
        np.testing.assert_allclose(d.site_xmat[site].reshape(3, 3), tcp[:3, :3], atol=1e-9)


def test_dh_table_and_limits():
    # flange at the zero configuration: x = a4 + a5 + a7 ... the public Panda geometry
    flange = F.forward_kinematics(np.zeros(7))[-1]
    np.testing.assert_allclose(flange[:3, 3], [0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-12)
    np.testing.assert_allclose(F.tcp_pose(F.Q_HOME)[:3, :3], F.TOOL_DOWN, atol=1e-12)
    assert np.all(F.Q_LOW < F.Q_HOME) and np.all(F.Q_HOME < F.Q_HIGH)
    _, m = _two_arm_model()
    np.testing.assert_allclose(m.jnt_range[:7], np.stack([F.Q_LOW, F.Q_HIGH], axis=1))
    np.testing.assert_allclose(
        m.body_subtreemass[m.body("r0_link0").id], F.LINK_MASS.sum() + F.HAND_MASS + 0.03, rtol=1e-6
    )


def test_kinematics_and_jacobians_match_mujoco():
    robots, m = _two_arm_model()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    d.qpos[:7] = rng.uniform(F.Q_LOW, F.Q_HIGH)
    d.qpos[7:10] = [0.2, -0.3, 0.7]
    d.qpos[10:] = rng.uniform(F.Q_LOW, F.Q_HIGH)
    mujoco.mj_forward(m, d)
    for i, (robot, dofs) in enumerate(zip(robots, (slice(0, 7), slice(7, 17)))):
        base = translation([*robot.base_pos, 0.0]) @ rotation_z(robot.base_yaw)
        kin = TeamKinematics(base[None, None], robot.mobile, F.BaseSpec().mount)
        p, rot, jac = kin.tcp(d.qpos[dofs][None, None])
        site = m.site(f"r{i}_tcp").id
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jp, jr, site)
        np.testing.assert_allclose(p[0, 0], d.site_xpos[site], atol=1e-9)
        np.testing.assert_allclose(rot[0, 0], d.site_xmat[site].reshape(3, 3), atol=1e-9)
        np.testing.assert_allclose(jac[0, 0], np.vstack([jp, jr])[:, dofs], atol=1e-9)


@pytest.mark.parametrize("task", TASKS)
def test_parallel_api(task):
    parallel_api_test(pz_envs.make(task), num_cycles=30)


@pytest.mark.parametrize("task", TASKS)
def test_reset_reaches_the_sampled_start(task):
    core = pz_envs.make_batched(task, num_envs=4, seed=0)
    core.reset(seed=3)
    centres = core.start_centres()
    assert np.all(np.abs(core.positions() - centres) <= core.start_jitter + 1e-6)
    assert np.abs(core.orientation_errors()).max() < 1e-6
    np.testing.assert_allclose(core.velocities(), 0.0)


@pytest.mark.parametrize("task", TASKS)
def test_starts_are_contact_free(task):
    core = pz_envs.make_batched(task, num_envs=64, seed=0)
    core.reset(seed=0)
    core.step(np.zeros((64, 3, 3)))
    assert not core.batch.bind("sensordata").any(), "robots or held objects touch at the start"


def _rollout(core, actions, options=None, seed=0):
    obs, state = core.reset(seed=seed, options=options)
    out = [(obs, state)]
    for a in actions:
        obs, state, reward, _, _, info = core.step(a)
        out.append((obs, state, reward))
    return out


@pytest.mark.parametrize("task", TASKS)
def test_seeding_is_deterministic(task):
    a, b = (pz_envs.make_batched(task, num_envs=3, seed=7) for _ in range(2))
    rng = np.random.default_rng(0)
    actions = rng.uniform(a.action_low, a.action_high, (20, 3, 3, 3))
    ra, rb = _rollout(a, actions, seed=11), _rollout(b, actions, seed=11)
    for x, y in zip(ra, rb):
        for u, v in zip(x, y):
            np.testing.assert_array_equal(u, v)
    other = _rollout(a, actions[:1], seed=12)
    assert not np.array_equal(other[0][0], ra[0][0])


@pytest.mark.parametrize("task", TASKS)
def test_observation_invariant_under_displacement(task):
    core = pz_envs.make_batched(task, num_envs=4, seed=0)
    actions = [np.broadcast_to(core.action_high * np.sin(k), (4, 3, 3)) for k in range(15)]
    base = _rollout(core, actions, seed=5)
    x_base = core.positions()
    shift = np.array([0.5, -0.2, 0.1])
    moved = _rollout(core, actions, options={"displacement": shift}, seed=5)
    np.testing.assert_allclose(core.positions() - shift, x_base, atol=1e-6)
    for x, y in zip(base, moved):
        np.testing.assert_allclose(x[0], y[0], atol=1e-5)  # observations
        np.testing.assert_allclose(x[1], y[1], atol=1e-5)  # centroid-relative state
    assert np.allclose(core.kinematics.base[:, :, :3, 3] - shift, core._base0[:, :3, 3])


@pytest.mark.parametrize("task", TASKS)
def test_random_actions_are_physically_stable(task):
    core = pz_envs.make_batched(task, num_envs=8, seed=0)
    rng = np.random.default_rng(0)
    core.reset(seed=0)
    for t in range(300):
        if t == core.episode_length:
            core.reset()
        obs, state, reward, *_ = core.step(rng.uniform(core.action_low, core.action_high, (8, 3, 3)))
        assert np.isfinite(obs).all() and np.isfinite(state).all() and np.isfinite(reward).all()
    assert core.batch.warning[..., 1].sum() == 0, "MuJoCo raised warnings"
    assert np.abs(core.velocities()).max() < 5.0


@pytest.mark.parametrize("task", TASKS)
def test_reward_is_eq9(task):
    core = pz_envs.make_batched(task, num_envs=2, seed=0)
    core.reset(seed=0)
    u = np.full((2, 3, 3), 0.5) * core.action_high
    _, _, reward, _, _, info = core.step(u)
    x = core.positions()
    err = np.linalg.norm(x[:, 1:] - core.offsets[1:] - x[:, :1], axis=-1).sum(axis=1)
    expected = np.exp(-err / core.length_scale) - core.control_cost * np.linalg.norm(u.reshape(2, -1), axis=1)
    np.testing.assert_allclose(reward, np.repeat(expected[:, None], 3, axis=1), rtol=1e-5)


@pytest.mark.parametrize("task", TASKS)
def test_scripted_controller_succeeds(task):
    core = pz_envs.make_batched(task, num_envs=8, seed=0)
    core.reset(seed=1)
    for _ in range(core.episode_length):
        *_, info = core.step(core.scripted_actions())
    assert info["success"].sum() >= 7
    assert not info["collided"].any()


def test_collisions_count_robots_not_the_task_contacts():
    # pegs touching their socket walls are the task, not a collision ...
    core = pz_envs.make_batched("insertion", num_envs=8, seed=0)
    core.reset(seed=1)
    task_contacts = 0
    for _ in range(core.episode_length):
        *_, info = core.step(core.scripted_actions())
        task_contacts += core.batch.bind("sensordata").reshape(8, -1, 2)[..., 1].sum()
    assert task_contacts > 0 and not info["collided"].any()
    # ... hands dipping into the container under the straight-line linear law are
    core = pz_envs.make_batched("placing", num_envs=8, seed=0)
    obs, _ = core.reset(seed=1)
    gain, damping = core.linear_law
    for _ in range(core.episode_length):
        obs, *_, info = core.step(linear_consensus(obs, core.layout, gain, damping))
    assert info["collided"].sum() >= 6
