"""Time that fits the graph (pz_envs/horizon.py) and the claims of crossing and docking: isotropic laws cannot pass."""

import numpy as np
import pytest
import torch

import pz_envs
from marl_consensus import make_graph, make_policy
from pz_envs import horizon


def test_consensus_time_on_the_complete_graph_is_the_analytic_one():
    """Every nonzero eigenvalue of K_n is n: the error decays as exp(-k n t) in every robot at once."""
    graph, k, tol, dt = make_graph("complete", 6), 0.7, 0.01, 0.05
    starts = np.random.default_rng(0).normal(size=(400, 6, 2))
    centred = starts - starts.mean(axis=1, keepdims=True)
    e0 = np.quantile(np.linalg.norm(centred, axis=-1).max(axis=1), 0.99)
    expected = np.log(e0 / tol) / (k * 6)
    got = horizon.consensus_time(graph, starts, tol, k, dt)
    assert expected <= got <= expected * 1.1  # the search's geometric time grid: 10% steps


def test_second_order_mode_response_starts_at_one_and_decays():
    lam = np.array([0.5, 1.0, 2.0])
    t = np.array([0.0, 50.0])
    for damping in (0.5, 2.0, 4.0):  # under-, critically (lambda = 1) and over-damped modes
        h = horizon.mode_response(lam, t, gain=1.0, damping=damping)
        np.testing.assert_allclose(h[0], 1.0, atol=1e-9)
        assert np.all(np.isfinite(h)) and np.all(np.abs(h[1]) < 0.05)


def test_fastest_damping_is_no_slower_than_the_extremes():
    graph, k, dt = make_graph("path", 7), 4.0, 0.05
    starts = np.random.default_rng(1).normal(scale=0.3, size=(200, 7, 2))
    lam = np.linalg.eigvalsh(graph.laplacian)
    best = horizon.fastest_damping(graph, starts, 0.05, k, dt)
    t_best = horizon.consensus_time(graph, starts, 0.05, k, dt, damping=best)
    for d in (2 * np.sqrt(k) * lam[1], 2 * np.sqrt(k) * lam[-1]):
        assert t_best <= horizon.consensus_time(graph, starts, 0.05, k, dt, damping=d)


def test_the_horizon_follows_the_graph():
    steps = {t: pz_envs.make_batched("crossing", n_robots=9, topology=t).episode_length for t in ("complete", "path")}
    assert steps["complete"] < steps["path"]
    assert pz_envs.make_batched("crossing", n_robots=9, episode_length=17).episode_length == 17  # explicit wins


@pytest.mark.parametrize("control", ["velocity", "force"])
def test_isotropic_laws_never_leave_the_line_and_collide(control):
    """Under P(y) = k/2 |y|^2 at any gain every y_i lies on the line up to the jitter: the team stays on it and
    each swapped pair collides; the 45-degree shaped quadratic passes on these starts."""
    core = pz_envs.make_batched("crossing", num_envs=16, n_robots=5, topology="ring", control=control, seed=3)
    gain, damping = core.linear_law
    for factor in (0.25, 1.0, 4.0):
        head = make_policy("linear", core.layout, gain=factor * gain, damping=damping or 1.0)
        obs, _ = core.reset(seed=3)
        for _ in range(core.episode_length):
            with torch.no_grad():
                obs, *_, info = core.step(head(torch.from_numpy(obs)).numpy())
            assert np.abs(core.positions()[..., 1]).max() <= core.config["jitter"] + 1e-9
        assert info["collided"].all() and not info["success"].any()
    head = next(iter(core.oracle_laws().values()))
    obs, _ = core.reset(seed=3)
    for _ in range(core.episode_length):
        with torch.no_grad():
            obs, *_, info = core.step(head(torch.from_numpy(obs)).numpy())
    assert info["success"].mean() >= 0.9


def test_crossing_intrusion_is_every_pair_checked_in_full():
    """The pair check skips the distance of pairs apart along the line (|x_i - x_j| >= 2 r + clearance): the
    result equals the brute-force one on every pair, bit for bit - on the line, clustered, and at the boundary."""
    core = pz_envs.make_batched("crossing", num_envs=6, n_robots=9, topology="ring")
    s, rng = core.safe_distance, np.random.default_rng(0)
    line = core.offsets[None] + rng.uniform(-0.2, 0.2, (6, 9, 2))
    column = np.stack([rng.normal(0, 0.01, (6, 9)), np.linspace(0, 1.5, 9) + rng.normal(0, 0.02, (6, 9))], -1)
    boundary = np.zeros((6, 9, 2))
    boundary[:, :, 0] = np.arange(9) * s  # every neighbouring pair exactly at the safe distance: no intrusion
    for x in (line, column, boundary):
        i, j = np.triu_indices(9, k=1)
        gap = x[:, i] - x[:, j]
        gap *= gap
        expected = np.maximum(0.0, 1.0 - np.sqrt(gap[..., 0] + gap[..., 1]) / s)
        got = core.intrusion(x)
        np.testing.assert_array_equal(got, expected)
        np.testing.assert_array_equal(core.count_collisions(x), (expected > 0).sum(axis=1))
    assert core.intrusion(column).any() and not core.intrusion(boundary).any()


@pytest.mark.parametrize("control", ["velocity", "force"])
def test_docking_no_gain_keeps_the_limit_and_the_deadline_but_the_huber_law_does(control):
    """Under the linear law at every gain of the certification's search a robot breaks v_dock or the team misses
    the tolerance at the end on almost every start; the untrained law with a Huber P (under eq. 8 its action capped
    under v_dock, under eq. 4 its force under D v_dock) docks every episode, its robots never over the limit; the
    horizon includes the travel at the cruise speed."""
    core = pz_envs.make_batched("docking", num_envs=16, n_robots=5, topology="ring", control=control, seed=3)
    k, damping = core.linear_law.gain, core.linear_law.damping or 1.0

    def run(head):
        obs, _ = core.reset(seed=3)
        fastest = 0.0
        for _ in range(core.episode_length):
            with torch.no_grad():
                obs, *_, info = core.step(head(torch.from_numpy(obs)).numpy())
            fastest = max(fastest, float(np.linalg.norm(core.velocities(), axis=-1).max()))
        return info, fastest

    for factor in (0.25, 0.5, 1.0, 2.0, 4.0):
        info, fastest = run(make_policy("linear", core.layout, gain=factor * k, damping=damping))
        assert info["success"].mean() <= 0.25  # 2 of these 16 starts are mild enough for the lowest gains
        assert info["collided"].any() == (fastest > core.config["v_dock"])  # 'collided' is 'broke the limit'
    info, fastest = run(next(iter(core.oracle_laws().values())))  # eq. (4): the untrained law's damping
    assert info["success"].all() and not info["collided"].any() and fastest < core.config["v_dock"]
    assert core.episode_length * core.control_period >= core.travel_time() > 0
