"""One rollout helper (pz_envs/rollout.py) and one observation builder (marl_consensus.team_observation): the
batched core's observations are the reference builder's, bit for bit; the helper's episode is the plain loop's."""

import numpy as np
import pytest

import pz_envs
from marl_consensus import local_observation
from pz_envs.controllers import linear_consensus
from pz_envs.rollout import rollout


@pytest.mark.parametrize("control", ["velocity", "force"])
@pytest.mark.parametrize("absolute", [False, True])
def test_the_core_observes_through_the_reference_builder(control, absolute):
    core = pz_envs.make_batched(
        "formation", num_envs=8, n_robots=5, topology="random", control=control, absolute_positions=absolute, seed=4
    )
    obs, _ = core.reset(seed=1)
    for _ in range(3):
        x, xdot = core.positions(), core.velocities()
        reference = local_observation(core.layout, core.graph, x, xdot, core.offsets).astype(np.float32)
        assert np.array_equal(obs.view(np.uint32), reference.view(np.uint32))  # signed zeros too
        obs, *_ = core.step(linear_consensus(obs, core.layout, *core.linear_law))


def test_rollout_is_the_plain_episode_loop():
    core = pz_envs.make_batched("formation", num_envs=6, n_robots=4, topology="ring", control="force", seed=0)

    def act(obs):
        return linear_consensus(obs, core.layout, *core.linear_law)

    obs, _ = core.reset(seed=3, options={"displacement": [0.2, 0.0, 0.0]})
    returns, hits, tol, last_close = np.zeros(6), np.zeros(6), 0.05, np.full(6, np.nan)
    for t in range(1, core.episode_length + 1):
        obs, _, reward, _, _, info = core.step(act(obs))
        returns += reward.mean(axis=1)
        hits += info["collisions"]
        close = (info["errors"] < tol).all(axis=1)
        last_close = np.where(close, np.where(np.isnan(last_close), t, last_close), np.nan)
    seen = []
    episode = rollout(core, act, 3, {"displacement": [0.2, 0.0, 0.0]}, tol=tol, each_step=lambda s: seen.append(s.t))
    np.testing.assert_array_equal(episode.returns, returns)
    np.testing.assert_array_equal(episode.collisions, hits)
    np.testing.assert_array_equal(episode.converged, last_close)
    np.testing.assert_array_equal(episode.success, info["success"])
    assert seen == list(range(1, core.episode_length + 1)) and episode.steps == core.episode_length
    assert np.isfinite(episode.converged).any()  # the linear law gets there: the test sees a convergence step
    x = core.positions()
    np.testing.assert_array_equal(episode.reached, core.achieved(x, x - core.offsets))


def test_rollout_stops_when_asked():
    core = pz_envs.make_batched("formation", num_envs=2, n_robots=3, seed=0)
    episode = rollout(core, lambda obs: np.zeros((2, 3, core.act_dim)), 0, until=lambda info: True)
    assert episode.steps == 1 and episode.seconds > 0


@pytest.mark.parametrize("topology", ["complete", "ring", "star", "path", "random"])
def test_team_aggregates_are_einsums_to_the_bit(topology):
    """The observations' y = L x^ (summed over each row's nonzero entries) equals numpy's einsum bit for bit: the
    float32 observations the stored runs trained on stay what they were."""
    from marl_consensus import make_graph
    from marl_consensus.observation import team_aggregates

    rng = np.random.default_rng(7)
    for n in (2, 5, 17, 33):
        laplacian = make_graph(topology, n, seed=3).laplacian
        for shape in ((64, n, 2), (n, 3), (4, 5, n, 3)):
            x = rng.normal(size=shape) * rng.uniform(0.01, 10)
            assert np.array_equal(team_aggregates(laplacian, x), np.einsum("ij,...jd->...id", laplacian, x))
