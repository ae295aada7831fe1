"""Policy heads and the observation layout: interface, sharing, errors."""

import numpy as np
import pytest
import torch

from marl_consensus import (
    HEADS,
    ObservationLayout,
    RealNVP,
    local_observation,
    make_graph,
    make_policy,
)


@pytest.mark.parametrize("name", [name for name, cls in HEADS.items() if cls.decentralisable])
@pytest.mark.parametrize("second_order", [False, True])
def test_every_head_maps_observations_to_actions(name, second_order):
    g = make_graph("ring", 5)
    layout = ObservationLayout(3, g.max_degree, second_order=second_order, absolute=name in ("fcnn", "normflow"))
    torch.manual_seed(0)  # float64: the per-robot check below is exact up to rounding, whatever the draw
    head = make_policy(name, layout).double()
    obs = torch.randn(7, 5, layout.size, dtype=torch.float64)
    with torch.no_grad():
        mean = head(obs)
    assert mean.shape == (7, 5, 3) and torch.isfinite(mean).all()
    # parameters are shared: robot 2's action depends only on robot 2's observation
    torch.testing.assert_close(head(obs[:, 2]), head(obs)[:, 2])


def test_linear_head_has_no_learned_mean():
    layout = ObservationLayout(2, 2, second_order=True)
    assert not list(make_policy("linear", layout).parameters())


def test_realnvp_is_invertible_and_jacobian_is_exact():
    torch.manual_seed(0)
    phi = RealNVP(3, n_flows=2).double()
    x = torch.randn(16, 3, dtype=torch.float64)
    z, jac = phi.jacobian(x)
    torch.testing.assert_close(z, phi(x))
    auto = torch.func.vmap(torch.func.jacrev(phi))(x)
    torch.testing.assert_close(jac, auto)
    assert (torch.linalg.det(jac).abs() > 0).all()  # a local diffeomorphism everywhere


def test_layout_pack_split_round_trip():
    g = make_graph("star", 4)
    layout = ObservationLayout(3, g.max_degree, second_order=True, absolute=True)
    x, v = np.random.randn(2, 4, 3), np.random.randn(2, 4, 3)
    obs = local_observation(layout, g, x, v)
    assert obs.shape == (2, 4, layout.size)
    fields = layout.split(obs)
    np.testing.assert_allclose(fields["pos"], x)
    np.testing.assert_allclose(fields["vel"], v)
    np.testing.assert_allclose(fields["rel"][:, 1, 0], x[:, 0] - x[:, 1])  # leaf 1's neighbour is the hub
    np.testing.assert_array_equal(fields["mask"][0, 1], [1, 0, 0])
    np.testing.assert_allclose(layout.pack(**fields), obs)


@pytest.mark.parametrize(
    "call, match",
    [
        (
            lambda: make_policy("transformer", ObservationLayout(2, 2)),
            "unknown policy 'transformer'; valid: icnn, normflow, fcnn, linear",
        ),
        (lambda: make_policy("normflow", ObservationLayout(2, 2)), "needs absolute positions"),
        (lambda: make_policy("icnn", ObservationLayout(2, 2), hiden_sizes=(4,)), "bad arguments for policy 'icnn'"),
        (lambda: make_policy("fcnn", ObservationLayout(2, 2), hidden_sizes=(8, 8, 8)), "two hidden layers"),
        (lambda: make_policy("linear", ObservationLayout(2, 2), damping=-1.0), "damping must be > 0"),
        (lambda: RealNVP(1), "dim >= 2"),
        (lambda: ObservationLayout(2, 2).split(torch.zeros(5)), "layout .* expects 6"),
        (lambda: ObservationLayout(2, 2).pack(np.zeros((2, 2)), np.zeros(2), vel=np.zeros(2)), "not part of layout"),
        (lambda: ObservationLayout(2, 2, second_order=True).pack(np.zeros((2, 2)), np.zeros(2)), "needs field 'vel'"),
        (lambda: ObservationLayout(0, 2), "must be >= 1"),
    ],
)
def test_bad_input_raises_clear_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize("second_order", [False, True])
def test_central_fcnn_reads_the_absolute_team_state(second_order):
    """The paper's FCNN: one network from every robot's absolute state to every robot's action."""
    from marl_consensus import CentralFCNNHead, head_class

    g = make_graph("ring", 4)
    layout = ObservationLayout(3, g.max_degree, second_order=second_order, absolute=True)
    head = CentralFCNNHead(layout, n_agents=4)
    x, xdot = np.random.default_rng(0).normal(size=(2, 4, 3))
    obs = torch.as_tensor(local_observation(layout, g, x, xdot), dtype=torch.float32)
    a = head(obs.expand(5, -1, -1))
    assert a.shape == (5, 4, 3) and torch.isfinite(a).all()
    moved = x.copy()
    moved[2] += 1.0  # one robot elsewhere: every robot's action changes (centralised)
    b = head(torch.as_tensor(local_observation(layout, g, moved, xdot), dtype=torch.float32))
    assert (a[0] - b).abs().min(dim=-1).values.gt(0).all()
    a.square().sum().backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in head.parameters())
    assert not head_class("central_fcnn").decentralisable
    assert [name for name, cls in HEADS.items() if not cls.decentralisable] == ["central_fcnn"]
    with pytest.raises(ValueError, match=r"reads the team's observations \[\.\.\., 4, obs_dim\]"):
        head(obs[0])
    with pytest.raises(ValueError, match="reads absolute positions"):
        CentralFCNNHead(ObservationLayout(3, 2), n_agents=4)


@pytest.mark.parametrize("second_order", [False, True])
def test_icnn_extras_are_switches_that_start_from_the_same_law(second_order):
    """The ablation switches (issue 31): a fixed quadratic term and a fixed damping are not parameters, and every
    combination starts from the same mean action."""
    layout = ObservationLayout(3, 2, second_order=second_order)
    obs = torch.randn(6, 3, layout.size)
    actions, learned = [], []
    for quadratic in (True, False):
        for damping in (True, False):
            torch.manual_seed(0)
            head = make_policy("icnn", layout, gain=2.0, damping=3.0, learn_quadratic=quadratic, learn_damping=damping)
            actions.append(head(obs))
            learned.append({n.split(".")[-1] for n, _ in head.named_parameters()})
    for a in actions[1:]:
        torch.testing.assert_close(a, actions[0])
    assert [("quad_factor" in names, "damping_raw" in names) for names in learned] == [
        (True, True),
        (True, False),
        (False, True),
        (False, False),
    ]


@pytest.mark.parametrize("second_order", [False, True])
def test_normflow_extras_and_input_unit(second_order):
    """Normflow with the ICNN's extras starts from the published law; at the identity flow the law is the same
    linear law in every input unit and origin (the unit changes what phi can bend, not the gain)."""
    layout = ObservationLayout(3, 2, second_order=second_order, absolute=True)
    obs = torch.randn(6, 3, layout.size, dtype=torch.float64)
    torch.manual_seed(0)
    plain = make_policy("normflow", layout, gain=2.0, damping=3.0).double()
    torch.manual_seed(0)
    extras = make_policy("normflow", layout, gain=2.0, damping=3.0, learn_gain=True, learn_damping=True).double()
    torch.testing.assert_close(extras(obs), plain(obs), rtol=1e-5, atol=1e-5)  # K, D built in float32
    assert {"gain_factor", "damping_raw"} <= {n for n, _ in extras.named_parameters()}
    identity = []
    for scale, centre in ((1.0, None), (0.1, [0.0, 0.0, 0.8]), (0.01, [0.5, 0.0, 0.35])):
        head = make_policy("normflow", layout, gain=2.0, damping=3.0, input_scale=scale, input_centre=centre).double()
        with torch.no_grad():
            for coupling in head.phi.layers:
                coupling.net[-1].weight.zero_()  # s = t = 0: phi is the identity
        identity.append(head(obs))
    for a in identity[1:]:
        torch.testing.assert_close(a, identity[0])
    with pytest.raises(ValueError, match="input_centre"):
        make_policy("normflow", layout, input_centre=[0.0, 1.0])
