"""ICNN potential: convexity, strong convexity, Lemma 1, normalisation, gradients."""

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from marl_consensus import HuberPotential, ICNNPotential, QuadraticPotential

DIMS = st.sampled_from([1, 2, 3])
ACTS = st.sampled_from(["softplus", "relu"])
SEEDS = st.integers(0, 10_000)


def _potential(dim, activation, seed, mu=0.1):
    torch.manual_seed(seed)
    p = ICNNPotential(dim, hidden_sizes=(16, 16), activation=activation, strong_convexity=mu, beta=2.0).double()
    # random parameters far from the initialisation, so that the ICNN part dominates
    with torch.no_grad():
        for param in p.parameters():
            param.add_(torch.randn_like(param))
    return p


def _modulus(p):
    """Strong-convexity modulus of the quadratic part, lambda_min(A)."""
    return torch.linalg.eigvalsh(p.quadratic().detach())[0]


def _pairs(dim, seed, count=256, scale=3.0):
    g = torch.Generator().manual_seed(seed)
    a = scale * torch.randn(count, dim, generator=g, dtype=torch.float64)
    b = scale * torch.randn(count, dim, generator=g, dtype=torch.float64)
    return a, b


@given(dim=DIMS, act=ACTS, seed=SEEDS)
def test_midpoint_convexity_and_strong_convexity(dim, act, seed):
    p = _potential(dim, act, seed)
    a, b = _pairs(dim, seed)
    mid = p(0.5 * (a + b))
    chord = 0.5 * (p(a) + p(b))
    mu = _modulus(p)  # lambda_min(A) >= strong_convexity: P is that strongly convex
    # strong convexity: P((a+b)/2) <= (P(a)+P(b))/2 - mu/8 |a-b|^2
    slack = chord - mu / 8 * ((a - b) ** 2).sum(-1) - mid
    assert (slack >= -1e-9 * (1 + chord.abs())).all()


@given(dim=DIMS, act=ACTS, seed=SEEDS)
def test_gradient_is_strongly_monotone_hence_injective(dim, act, seed):
    """Lemma 1: grad P is injective; strong monotonicity gives |gP(a)-gP(b)| >= k |a-b|."""
    p = _potential(dim, act, seed)
    a, b = _pairs(dim, seed)
    ga, gb = p.gradient(a), p.gradient(b)
    inner = ((ga - gb) * (a - b)).sum(-1)
    k = _modulus(p)
    assert (inner >= k * ((a - b) ** 2).sum(-1) * (1 - 1e-9)).all()
    assert ((ga - gb).norm(dim=-1) >= k * (a - b).norm(dim=-1) * (1 - 1e-9)).all()


@given(dim=DIMS, act=ACTS, seed=SEEDS)
def test_normalisation_at_zero(dim, act, seed):
    p = _potential(dim, act, seed)
    zero = torch.zeros(1, dim, dtype=torch.float64)
    assert p(zero).abs().item() < 1e-12
    assert p.gradient(zero).abs().max().item() < 1e-12
    a, _ = _pairs(dim, seed)
    assert (p(a) >= 0).all()  # P has its minimum 0 at 0


@given(dim=DIMS, act=ACTS, seed=SEEDS)
def test_closed_form_gradient_matches_autograd(dim, act, seed):
    p = _potential(dim, act, seed)
    a, _ = _pairs(dim, seed, count=64)
    a.requires_grad_(True)
    auto = torch.autograd.grad(p(a).sum(), a)[0]
    torch.testing.assert_close(p.gradient(a), auto, rtol=1e-7, atol=1e-9)  # torch's softplus turns linear above 20


def test_gradient_any_leading_dims_and_under_no_grad():
    p = ICNNPotential(3)
    y = torch.randn(4, 5, 2, 3)
    g = p.gradient(y)
    assert g.shape == y.shape and p(y).shape == (4, 5, 2)
    with torch.no_grad():
        g_ng = p.gradient(y)
    torch.testing.assert_close(g, g_ng)
    assert not g_ng.requires_grad


@pytest.mark.parametrize("activation", ["softplus", "relu"])
def test_gradient_is_differentiable_in_the_parameters(activation):
    """PPO back-propagates through u = -grad P(y): the parameters get gradients.

    With ReLU, grad f is piecewise constant in the biases (they only select the
    active units), so only the smooth activation gives every parameter a gradient.
    """
    torch.manual_seed(0)
    p = ICNNPotential(3, activation=activation)
    loss = (p.gradient(torch.randn(256, 3)) ** 2).sum()
    loss.backward()
    for name, param in p.named_parameters():
        if activation == "relu" and name.endswith("bias"):
            assert param.grad is None or param.grad.abs().sum() == 0, name
            continue
        assert param.grad is not None and param.grad.abs().sum() > 0, name


def test_quadratic_potential_is_the_linear_law():
    q = QuadraticPotential(2, gain=2.5)
    y = torch.randn(7, 2)
    torch.testing.assert_close(q.gradient(y), 2.5 * y)
    torch.testing.assert_close(q(y), 1.25 * (y * y).sum(-1))
    aniso = QuadraticPotential(2, gain=[1.0, 4.0])
    torch.testing.assert_close(aniso.gradient(y), y * torch.tensor([1.0, 4.0]))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"activation": "tanh"}, "unknown activation 'tanh'; valid: softplus, relu"),
        ({"strong_convexity": 0.0}, "strong_convexity must be > 0"),
        ({"hidden_sizes": ()}, "hidden_sizes"),
        ({"gain": 0.05, "strong_convexity": 0.1}, "must exceed strong_convexity"),
        ({"beta": -1.0}, "beta must be > 0"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ICNNPotential(3, **kwargs)
    with pytest.raises(ValueError, match="gain must be > 0"):
        QuadraticPotential(3, gain=0.0)
    with pytest.raises(ValueError, match="gain must be > 0"):
        QuadraticPotential(2, gain=[[1.0, 2.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="length-3 diagonal"):
        QuadraticPotential(3, gain=[1.0, 2.0])


@pytest.mark.parametrize("gain", [1.0, 100.0, 1e4])
def test_large_gains_initialise_finite_in_float32(gain):
    """The gain of a stiff task (e.g. 100 N/m) must not overflow softplus^-1 in float32."""
    p = ICNNPotential(3, gain=gain)
    assert torch.isfinite(p.gradient(torch.randn(8, 3))).all()
    torch.testing.assert_close(p.quadratic().detach(), gain * torch.eye(3), rtol=1e-5, atol=1e-6)


def test_quadratic_term_is_positive_definite_with_floor_mu():
    torch.manual_seed(0)
    p = ICNNPotential(3, strong_convexity=0.2)
    with torch.no_grad():
        p.quad_factor.copy_(torch.randn(3, 3))
    a = p.quadratic().detach()
    torch.testing.assert_close(a, a.T)
    assert torch.linalg.eigvalsh(a)[0] >= 0.2 - 1e-6


@given(DIMS, SEEDS)
def test_huber_gradient_is_its_derivative_and_is_capped(dim, seed):
    """grad P is the autograd derivative of P (across the kink at |y| = c), equals k y inside the radius and has
    norm k c beyond it: the linear law with a speed limit."""
    gen = torch.Generator().manual_seed(seed)
    p = HuberPotential(dim, gain=0.7, radius=0.4)
    y = (torch.randn(64, dim, generator=gen, dtype=torch.float64) * 0.6).requires_grad_(True)
    (auto,) = torch.autograd.grad(p(y).sum(), y)
    grad = p.gradient(y)
    torch.testing.assert_close(grad, auto, rtol=1e-12, atol=1e-12)
    r = torch.linalg.vector_norm(y, dim=-1)
    inside = r <= 0.4
    torch.testing.assert_close(grad[inside], 0.7 * y[inside], rtol=1e-12, atol=1e-12)
    torch.testing.assert_close(torch.linalg.vector_norm(grad[~inside], dim=-1), torch.full_like(r[~inside], 0.28))
    assert torch.all(p(y) >= 0) and float(p(torch.zeros(1, dim, dtype=torch.float64))) == 0.0
