"""pz_envs: PettingZoo API, seeding, invariance, action handling, core vs face."""

import importlib.util
import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pettingzoo.test import parallel_api_test

import pz_envs
from pz_envs.controllers import linear_consensus

TASKS = ("crossing", "docking", "formation", "multi_insertion", "multi_placing")
COMBOS = [(2, "complete"), (4, "ring"), (5, "star"), (6, "random")]


def _controls(name):
    return pz_envs.make_batched(name).controls


@pytest.mark.parametrize("name", TASKS)
def test_registered(name):
    assert name in pz_envs.registered()


@pytest.mark.parametrize("n,topology", COMBOS)
@pytest.mark.parametrize("name", TASKS)
def test_parallel_api(name, n, topology):
    for control in _controls(name):
        env = pz_envs.make(name, n_robots=n, topology=topology, control=control, seed=0)
        parallel_api_test(env, num_cycles=40)


def test_parallel_api_absolute_and_adjacency():
    adjacency = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]])
    env = pz_envs.make("formation", topology=adjacency, absolute_positions=True, control="force")
    parallel_api_test(env, num_cycles=40)
    assert env.core.layout.absolute and env.core.layout.second_order


def _rollout(core, steps, seed, options=None):
    obs, state = core.reset(seed=seed, options=options)
    out = [obs]
    for _ in range(steps):
        obs, state, reward, *_ = core.step(linear_consensus(obs, core.layout, 1.0, 2.0))
        out.append(obs)
    return np.stack(out), state, reward


@pytest.mark.parametrize("name", TASKS)
def test_seeding_is_deterministic(name):
    a = _rollout(pz_envs.make_batched(name, num_envs=3, n_robots=3), 10, seed=7)
    b = _rollout(pz_envs.make_batched(name, num_envs=3, n_robots=3), 10, seed=7)
    c = _rollout(pz_envs.make_batched(name, num_envs=3, n_robots=3), 10, seed=8)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0], c[0])


@pytest.mark.parametrize("name", TASKS)
def test_relative_observations_invariant_to_displacement(name):
    for control in _controls(name):
        core = pz_envs.make_batched(name, num_envs=2, n_robots=4, topology="ring", control=control)
        shift = [0.5, -0.2, 0.3][: core.dim]
        base = _rollout(core, 5, seed=3)
        moved = _rollout(core, 5, seed=3, options={"displacement": shift})
        for x, y in zip(base, moved):
            np.testing.assert_allclose(x, y, atol=1e-4)
        core.reset(seed=3)
        start = core.positions()
        core.reset(seed=3, options={"displacement": shift})
        np.testing.assert_allclose(core.positions() - start, np.broadcast_to(shift, start.shape))


def test_absolute_option_sees_displacement():
    core = pz_envs.make_batched("formation", num_envs=1, absolute_positions=True)
    a = core.reset(seed=1)[0]
    b = core.reset(seed=1, options={"displacement": [1.0, 0.0, 0.0]})[0]
    pos_a, pos_b = core.layout.split(a)["pos"], core.layout.split(b)["pos"]
    np.testing.assert_allclose(pos_b - pos_a, np.broadcast_to([1.0, 0.0], pos_a.shape), atol=1e-6)


@pytest.mark.parametrize("name", TASKS)
def test_bad_actions_name_the_agent(name):
    env = pz_envs.make(name, n_robots=3)
    env.reset(seed=0)
    d = env.core.act_dim
    good = {a: np.zeros(d, dtype=np.float32) for a in env.agents}
    with pytest.raises(ValueError, match="robot_1"):
        env.step({**good, "robot_1": np.zeros(d + 1)})
    with pytest.raises(ValueError, match="robot_2"):
        env.step({**good, "robot_2": np.full(d, np.nan)})
    with pytest.raises(ValueError, match="robot_0"):
        env.step({a: v for a, v in good.items() if a != "robot_0"})
    core = env.core
    with pytest.raises(ValueError, match="robot_1"):
        core.step(np.where(np.arange(3)[None, :, None] == 1, np.inf, 0.0) * np.ones((1, 3, d)))
    with pytest.raises(ValueError, match="shape"):
        core.step(np.zeros((1, 3, d + 1)))


@pytest.mark.parametrize("name", TASKS)
def test_out_of_range_actions_are_clipped(name):
    for control in _controls(name):
        cores = [pz_envs.make_batched(name, num_envs=2, control=control) for _ in range(2)]
        high, low = cores[0].action_high, cores[0].action_low
        big = np.broadcast_to(np.where(np.arange(cores[0].act_dim) % 2, 10 * low, 10 * high), (2, 3, cores[0].act_dim))
        at_limit = np.clip(big, low, high)
        results = []
        for core, a in zip(cores, (big, at_limit)):
            core.reset(seed=0)
            results.append(core.step(a))
        for x, y in zip(results[0][:5], results[1][:5]):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("name", TASKS)
def test_core_and_face_agree_step_for_step(name):
    control = _controls(name)[-1]
    env = pz_envs.make(name, n_robots=4, topology="path", control=control)
    core = pz_envs.make_batched(name, num_envs=1, n_robots=4, topology="path", control=control)
    obs_f, _ = env.reset(seed=5)
    obs_c, state_c = core.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(15):
        np.testing.assert_array_equal(np.stack([obs_f[a] for a in env.possible_agents]), obs_c[0])
        np.testing.assert_array_equal(env.state(), state_c[0])
        act = rng.uniform(core.action_low, core.action_high, (1, 4, core.act_dim)).astype(np.float32)
        obs_f, rew_f, term_f, trunc_f, info_f = env.step({a: act[0, i] for i, a in enumerate(env.possible_agents)})
        obs_c, state_c, rew_c, term_c, trunc_c, info_c = core.step(act)
        assert [rew_f[a] for a in env.possible_agents] == rew_c[0].tolist()
        assert trunc_f["robot_0"] == trunc_c[0] and term_f["robot_0"] == term_c[0]
        assert info_f["robot_3"]["success"] == info_c["success"][0]


def test_partial_reset_and_truncation():
    core = pz_envs.make_batched("formation", num_envs=3, episode_length=4)
    core.reset(seed=0)
    before = core.positions()
    for t in range(4):
        *_, truncated, info = core.step(np.zeros((3, 3, 2)))
        assert truncated.tolist() == [t == 3] * 3
    moved = core.positions()
    core.reset(ids=[1])
    after = core.positions()
    np.testing.assert_array_equal(after[[0, 2]], moved[[0, 2]])
    assert not np.allclose(after[1], before[1])
    with pytest.raises(ValueError, match=r"simulation\(s\) \[0, 2\] reached the episode end"):
        core.step(np.zeros((3, 3, 2)))  # never past the end: the ended simulations must be reset first
    core.reset(ids=[0, 2])
    *_, truncated, info = core.step(np.zeros((3, 3, 2)))
    assert truncated.tolist() == [False, False, False]
    assert set(info) >= {"success", "collisions", "collided", "errors"} and info["errors"].shape == (3, 3)


def test_unknown_names_and_keywords_list_valid_choices():
    with pytest.raises(ValueError, match="formation"):
        pz_envs.make("formaton")
    with pytest.raises(ValueError, match="n_robots"):
        pz_envs.make("formation", n_robot=3)
    with pytest.raises(ValueError, match="velocity, force"):
        pz_envs.make("formation", control="torque")
    with pytest.raises(ValueError, match="ring"):
        pz_envs.make("formation", topology="circle")


def test_linear_law_reaches_formation_when_robots_start_apart():
    core = pz_envs.make_batched("formation", num_envs=8, n_robots=3, seed=0)
    obs, _ = core.reset(seed=0)
    for _ in range(core.episode_length):
        obs, _, reward, _, truncated, info = core.step(linear_consensus(obs, core.layout))
    clean = ~info["collided"]
    assert clean.any() and info["success"][clean].all() and truncated.all()


def test_render_returns_rgb():
    env = pz_envs.make("formation", render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3 and image.std() > 0


def test_user_task_example_registers_and_passes_api_test():
    path = pathlib.Path(__file__).parents[1] / "examples" / "custom_task.py"
    spec = importlib.util.spec_from_file_location("custom_task", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert "rendezvous" in pz_envs.registered()  # the module registers its task on import
    parallel_api_test(pz_envs.make("rendezvous", n_robots=4, topology="ring"), num_cycles=40)
    assert pz_envs.make_batched("rendezvous", num_envs=4).num_envs == 4
    pz_envs.register("rendezvous", batched=module.Rendezvous)  # the same definition again: a no-op

    class Other(module.Rendezvous):
        pass

    with pytest.raises(ValueError, match="already registered"):
        pz_envs.register("rendezvous", batched=Other)


@pytest.mark.parametrize("name", ["multi_insertion", "multi_placing"])
def test_scripted_controller_solves_fixture_tasks_wherever_the_team_is(name):
    for displacement in ([0.0, 0.0, 0.0], [2.0, -1.0, 0.5]):
        core = pz_envs.make_batched(name, num_envs=10, n_robots=3)
        core.reset(seed=11, options={"displacement": displacement})
        for _ in range(core.episode_length):
            *_, info = core.step(core.scripted_actions())
        assert info["success"].mean() >= 0.9


def test_fixture_geometry_matches_offsets():
    core = pz_envs.make_batched("multi_insertion", n_robots=4, clearance=2e-3)
    assert core.hole == pytest.approx(0.011)
    goal = core.offsets[None].copy()
    assert core.achieved(goal, goal - core.offsets).all()
    assert core.count_collisions(goal).tolist() == [0]


def test_plain_parallel_env_factory_registers_without_batched_core():
    if "plain_formation" not in pz_envs.registered():
        pz_envs.register("plain_formation", lambda **kw: pz_envs.make("formation", **kw))
    parallel_api_test(pz_envs.make("plain_formation", n_robots=3), num_cycles=10)
    with pytest.raises(ValueError, match="no batched core"):
        pz_envs.make_batched("plain_formation")
    with pytest.raises(ValueError, match="already registered"):
        pz_envs.register("formation", lambda **kw: None)


@pytest.mark.parametrize("name", TASKS)
def test_robots_driven_into_each_other_collide(name):
    core = pz_envs.make_batched(name, num_envs=1, n_robots=3)
    core.reset(seed=0)
    side = np.eye(core.dim)[1]  # robots 1 and 2 face each other along y, away from robot 0
    start = np.zeros((3, core.dim))
    start[1], start[2] = 0.5, 0.5 + 0.3 * side
    core._qpos[:] = start.reshape(1, -1)
    core.batch.forward()
    push = np.zeros((1, 3, core.dim))
    push[0, 1], push[0, 2] = core.action_high * side, core.action_low * side
    for _ in range(40):
        *_, info = core.step(push)
    assert info["collided"][0] and not info["success"][0]


@pytest.mark.parametrize("name", TASKS)
def test_scales_to_32_robots(name):
    core = pz_envs.make_batched(name, num_envs=2, n_robots=32, topology="ring", seed=0)
    obs, state = core.reset(seed=0)
    assert obs.shape == (2, 32, core.obs_dim) and state.shape == (2, core.state_dim)
    assert core.count_collisions(core.positions()).tolist() == [0, 0]
    for _ in range(3):
        obs, state, reward, terminated, truncated, info = core.step(linear_consensus(obs, core.layout))
    assert np.isfinite(obs).all() and reward.shape == (2, 32) and info["errors"].shape == (2, 32)


@pytest.mark.parametrize("name", ["multi_insertion", "multi_placing"])
def test_fixture_collision_rules(name):
    core = pz_envs.make_batched(name, n_robots=3)
    a, (l0, l1) = core.axis, core.lateral
    far = np.zeros((3, 3))
    far[1, a], far[2, a] = 0.3, 0.3
    far[1, l0], far[2, l0] = -0.2, 0.2
    cases = {"apart": far}
    in_slot = far.copy()
    in_slot[1] = core.offsets[1]
    cases["in own slot"] = in_slot
    on_face = far.copy()
    on_face[1, a] = 0.0
    on_face[1, [l0, l1]] = core.slot_centres[0] + [core.hole - core.config["item_width"] / 2 + 0.003, 0.0]
    cases["on the face"] = on_face  # 3 mm off its slot's channel: on the rim
    beside = far.copy()
    beside[1, a] = -0.02
    beside[1, l0] = core.half_extent[0] + core.config["item_width"] / 2
    cases["against the side"] = beside
    stacked = far.copy()
    stacked[2] = stacked[1] + np.eye(3)[a] * core.config["item_length"]
    cases["touching items"] = stacked
    hits = {k: int(core.count_collisions(v[None])[0]) for k, v in cases.items()}
    assert hits == {
        "apart": 0,
        "in own slot": 0,
        "on the face": 0 if core.face_contact else 1,
        "against the side": 1,
        "touching items": 1,
    }


def test_linear_law_inserts_an_aligned_peg_and_sticks_on_the_face_otherwise():
    core = pz_envs.make_batched("multi_insertion", num_envs=3, n_robots=3)
    core.reset(seed=0)
    start = np.repeat(core.offsets[None], 3, axis=0)
    start[:, 1:, 0] += 0.1
    start[1, 1:, 1] += 0.0003
    start[2, 1:, 1] += 0.003
    core._qpos[:] = start.reshape(3, -1)
    core.batch.forward()
    obs, _ = core.observe()
    for _ in range(core.episode_length):
        obs, *_, info = core.step(linear_consensus(obs, core.layout, *core.linear_law))
    assert info["success"].tolist() == [True, True, False]


@settings(max_examples=15)
@given(
    st.sampled_from(TASKS),
    st.lists(st.floats(-20.0, 20.0, allow_nan=False), min_size=3, max_size=3),
    st.integers(0, 2**16),
)
def test_observation_and_state_invariant_to_any_displacement(name, displacement, seed):
    core = pz_envs.make_batched(name, num_envs=1, n_robots=3, control=_controls(name)[-1])
    base = core.reset(seed=seed)
    moved = core.reset(seed=seed, options={"displacement": displacement[: core.dim]})
    for x, y in zip(base, moved):
        np.testing.assert_allclose(x, y, atol=1e-5)


def test_demo_writes_a_png_strip(tmp_path):
    import imageio.v3 as iio

    from pz_envs import demo

    out = tmp_path / "strip.png"
    demo.main("multi_placing", ["--scripted", "--frames", "3", "--out", str(out), "--no-video"])
    image = iio.imread(out)
    assert image.shape[1] == 3 * image.shape[0] * 4 // 3 and image.std() > 5  # three 4:3 frames, not blank
    assert not out.with_suffix(".mp4").exists()


@pytest.mark.parametrize("length_scale", [None, 0.5])
def test_reward_is_eq9_with_the_tasks_length_scale(length_scale):
    """r = exp(-sum_i e_i / l) - control_cost |u| - collision_cost * collisions; l the task's own (multi_insertion
    v2: 3 cm) unless set."""
    kwargs = {} if length_scale is None else {"length_scale": length_scale}
    core = pz_envs.make_batched("multi_insertion", num_envs=3, seed=0, **kwargs)
    core.reset(seed=0)
    u = np.full((3, 3, 3), 0.3) * core.action_high
    _, _, reward, _, _, info = core.step(u)
    ell = core.length_scale
    assert ell == (length_scale or 0.03)
    expected = (
        np.exp(-info["errors"].sum(axis=1) / ell)
        - core.control_cost * np.linalg.norm(u.reshape(3, -1), axis=1)
        - core.collision_cost * info["collisions"]
    )
    np.testing.assert_allclose(reward, np.repeat(expected[:, None], 3, axis=1), rtol=1e-5)
    with pytest.raises(ValueError, match="length_scale must be > 0"):
        pz_envs.make_batched("multi_insertion", num_envs=1, length_scale=0.0)


def test_a_task_class_with_an_old_attribute_name_is_refused():
    """The core reads ``collision_cost``; a task that still sets ``beta`` would train without its penalty."""
    from pz_envs.core import BatchedMultiRobotEnv

    with pytest.raises(TypeError, match="sets 'beta', which is now called 'collision_cost'"):
        type("OldTask", (BatchedMultiRobotEnv,), {"beta": 0.1})
    assert pz_envs.make_batched("multi_placing").collision_cost == 0.1


@pytest.mark.parametrize("name", ["multi_insertion", "multi_placing"])
def test_colliding_items_agree_with_the_collision_count(name):
    """Per-item contacts (the per-item success of benchmarks/shaped_quadratic.py) flag an item exactly when the
    step's collision count includes it: some item collides iff the count is > 0, and a pair counts both."""
    core = pz_envs.make_batched(name, num_envs=400, n_robots=6, seed=0)
    core.reset(seed=0)
    x = core.positions()[:, :1] + core.offsets + np.random.default_rng(0).normal(0.0, 0.03, (400, 6, 3))
    items, count = core.colliding_items(x), core.count_collisions(x)
    assert items.shape == (400, 5) and 0 < items.any(axis=1).mean() < 1
    np.testing.assert_array_equal(items.any(axis=1), count > 0)
    assert (items.sum(axis=1) <= 2 * count).all() and (count <= items.sum(axis=1) * 5).all()


@pytest.mark.parametrize("name", ["multi_insertion", "multi_placing"])
def test_lane_starts_put_each_item_in_its_own_lane(name):
    """``starts="lanes"``: every item starts in front of the face, laterally within half a pitch of its own slot,
    and no two items touch; an unknown ``starts`` is refused at construction."""
    core = pz_envs.make_batched(name, num_envs=64, n_robots=9, seed=0, starts="lanes")
    core.reset(seed=0)
    along, lat = core.fixture_frame(core.positions())
    assert (along > 0.04).all()
    assert (np.abs(lat - core.slot_centres) < core.config["pitch"] / 2).all()
    assert not core.colliding_items(core.positions()).any()
    with pytest.raises(ValueError, match="unknown starts 'rows'.*valid: grid, lanes"):
        pz_envs.make_batched(name, starts="rows")
