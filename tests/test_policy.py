"""The policy object: one sampling rule, gradients through the law and the noise, the mean law as controller."""

import numpy as np
import pytest
import torch

from algos.exploration import ConsensusSDE, WhiteNoise, make_exploration
from algos.policy import Policy
from marl_consensus import ObservationLayout, make_graph, make_policy


def _layout(name="icnn"):
    return ObservationLayout(3, make_graph("complete", 3).max_degree, second_order=True, absolute=name != "icnn")


@pytest.mark.parametrize("name", ["icnn", "normflow", "fcnn"])
def test_learned_heads_get_gradients_even_if_sampled_under_no_grad(name):
    layout = _layout(name)
    policy = Policy(make_policy(name, layout), WhiteNoise(3, 0.5))
    obs = torch.randn(32, 3, layout.size)
    with torch.no_grad():
        loc, scale, noise, white = policy(obs)
    torch.testing.assert_close(scale, torch.full_like(loc, 0.5))
    assert torch.equal(noise, torch.zeros_like(loc)) and torch.equal(white, scale)
    loc, scale, _, _ = policy(obs)
    (loc.square().sum() + scale.sum()).backward()
    mean_params = [p for n, p in policy.named_parameters() if n.startswith("mean_head")]
    assert mean_params and all(p.grad is not None for p in mean_params)
    assert any(p.grad.abs().sum() > 0 for p in mean_params)
    assert policy.exploration.log_std.grad.abs().sum() > 0


@pytest.mark.parametrize("exploration", ["white", "gsde"])
def test_act_is_the_mean_law_or_a_seeded_draw_of_the_trained_noise(exploration):
    layout = _layout()
    policy = Policy(make_policy("icnn", layout), make_exploration(exploration, layout, 3, 0.2, 0.5, True))
    obs = torch.randn(4, 3, layout.size)
    torch.testing.assert_close(policy.act(obs), policy.mean_head(obs))
    draws = []
    for _ in range(2):
        g = torch.Generator().manual_seed(7)
        e = policy.draw_episode_noise(4, g)
        assert (e is None) == (exploration == "white")
        draws.append(policy.act(obs, stochastic=True, generator=g, episode_noise=e))
    torch.testing.assert_close(draws[0], draws[1])  # seeded
    residual = draws[0] - policy.mean_head(obs)
    assert residual.abs().max() > 1e-3
    np.testing.assert_allclose(policy.act(obs.numpy()), policy.act(obs).double().numpy())  # numpy in, numpy out


def test_gsde_without_its_episode_noise_is_one_line():
    layout = _layout()
    policy = Policy(make_policy("icnn", layout), ConsensusSDE(layout, 3, 0.1, 0.3, True))
    with pytest.raises(ValueError, match="needs the episode's noise E"):
        policy(torch.randn(2, 3, layout.size))


@pytest.mark.parametrize(
    "bad, match",
    [
        (lambda: WhiteNoise(2, 0.0), "white_std must be > 0"),
        (lambda: ConsensusSDE(_layout(), 3, 0.1, 0.0, True), "sigma_std must be > 0"),
        (lambda: make_exploration("ou", _layout(), 3, 0.1), "unknown exploration 'ou'; valid: white, gsde"),
    ],
)
def test_bad_noise_parameters_are_one_line(bad, match):
    with pytest.raises(ValueError, match=match):
        bad()
