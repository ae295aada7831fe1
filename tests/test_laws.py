"""The paper's claims, numerically: Theorem 1, eq. (8), invariance, locality."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from marl_consensus import (
    ICNNPotential,
    ObservationLayout,
    QuadraticPotential,
    aggregates,
    consensus_force,
    consensus_velocity,
    local_observation,
    make_graph,
    make_policy,
    storage_function,
)
from marl_consensus.laws import apply_damping

TOPO = st.sampled_from(["complete", "ring", "path", "star", "random"])
DIM = st.sampled_from([2, 3])
SEED = st.integers(0, 10_000)


def _icnn(dim, seed, activation="softplus"):
    torch.manual_seed(seed)
    p = ICNNPotential(dim, hidden_sizes=(16, 16), activation=activation, beta=1.0).double()
    with torch.no_grad():
        for param in p.parameters():
            param.add_(0.5 * torch.randn_like(param))
    return p


def _team(n, dim, seed, scale=1.0):
    g = torch.Generator().manual_seed(seed)
    return scale * torch.randn(n, dim, generator=g, dtype=torch.float64)


def _lipschitz(potential, dim, seed):
    """Empirical Lipschitz constant of grad P (times a safety factor)."""
    a, b = _team(512, dim, seed, 3.0), _team(512, dim, seed + 1, 3.0)
    ratio = (potential.gradient(a) - potential.gradient(b)).norm(dim=-1) / (a - b).norm(dim=-1)
    return 2.0 * float(ratio.max().detach())


@pytest.mark.slow
@given(topology=TOPO, n=st.integers(2, 32), dim=DIM, seed=SEED)
def test_first_order_law_reaches_consensus(topology, n, dim, seed):
    """Eq. (8) with an untrained ICNN: |L x| falls below 1e-3 of its start.

    Rate: d/dt (x^T L x / 2) = -y^T grad P(y) <= -k |y|^2 <= -2 k lambda_2 V.
    """
    g = make_graph(topology, n, seed=seed)
    p = _icnn(dim, seed)
    lap = torch.as_tensor(g.laplacian)
    lam_max = float(np.linalg.eigvalsh(g.laplacian)[-1])
    dt = 1.0 / (lam_max * _lipschitz(p, dim, seed))
    k, lam2 = float(torch.linalg.eigvalsh(p.quadratic().detach())[0]), g.algebraic_connectivity()
    horizon = (np.log(1e6 * lam_max / lam2) + 2) / (2 * k * lam2)  # bound on the time to 1e-3
    x = _team(n, dim, seed)
    start = (lap @ x).norm()
    with torch.no_grad():
        for _ in range(int(horizon / dt) + 1):
            x = x + dt * consensus_velocity(p, lap, x)
            if (lap @ x).norm() < 1e-3 * start:
                break
    assert (lap @ x).norm() < 1e-3 * start


def _second_order_setup(n, dim, seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, dim, dim))
    inertia = torch.as_tensor(a @ a.transpose(0, 2, 1) + 0.5 * np.eye(dim))  # random SPD M_i
    b = rng.normal(size=(dim, dim))
    damping = torch.as_tensor(b @ b.T + 0.5 * np.eye(dim))  # random SPD D
    return inertia, damping


def _vdot(potential, lap, x, xdot, inertia, tau):
    """dV/dt along M xddot = tau (constant M, so C = 0), by autograd."""
    x = x.clone().requires_grad_(True)
    xd = xdot.clone().requires_grad_(True)
    v = storage_function(potential, lap, x, xd, inertia)
    gx, gv = torch.autograd.grad(v, (x, xd))
    xddot = torch.linalg.solve(inertia, tau.unsqueeze(-1)).squeeze(-1)
    return (gx * xdot).sum() + (gv * xddot).sum()


@given(topology=TOPO, n=st.integers(2, 32), dim=DIM, seed=SEED)
def test_storage_function_decreases_and_passivity(topology, n, dim, seed):
    """Proof of Theorem 1: dV/dt = -xdot^T D xdot (tau_ext = 0), and with random
    external forces dV/dt = xdot^T tau_ext - xdot^T D xdot <= xdot^T tau_ext."""
    g = make_graph(topology, n, seed=seed)
    lap = torch.as_tensor(g.laplacian)
    p = _icnn(dim, seed)
    inertia, damping = _second_order_setup(n, dim, seed)
    x, xdot, tau_ext = _team(n, dim, seed, 2.0), _team(n, dim, seed + 1), _team(n, dim, seed + 2, 5.0)
    tau = consensus_force(p, lap, x, xdot, damping)
    dissipation = (xdot * apply_damping(damping, xdot)).sum()
    vdot = _vdot(p, lap, x, xdot, inertia, tau.detach())
    assert float(vdot) == pytest.approx(-float(dissipation), rel=1e-8, abs=1e-9)
    assert vdot <= 1e-12
    vdot_ext = _vdot(p, lap, x, xdot, inertia, (tau + tau_ext).detach())
    assert vdot_ext <= (xdot * tau_ext).sum() + 1e-9 * (1 + abs(float(vdot_ext)))


@pytest.mark.slow
@settings(max_examples=10)
@given(topology=TOPO, n=st.integers(2, 8), dim=DIM, seed=SEED)
def test_second_order_law_reaches_consensus_with_V_nonincreasing(topology, n, dim, seed):
    """Simulate M xddot = tau with RK4: V never increases and the team agrees."""
    g = make_graph(topology, n, seed=seed)
    lap = torch.as_tensor(g.laplacian)
    p = _icnn(dim, seed)
    inertia, damping = _second_order_setup(n, dim, seed)
    x, xdot = _team(n, dim, seed), torch.zeros(n, dim, dtype=torch.float64)

    def f(state):
        pos, vel = state
        acc = torch.linalg.solve(inertia, consensus_force(p, lap, pos, vel, damping).unsqueeze(-1)).squeeze(-1)
        return vel, acc

    lam_max = float(np.linalg.eigvalsh(g.laplacian)[-1])
    m_min = float(torch.linalg.eigvalsh(inertia).min())
    stiff = lam_max**2 * _lipschitz(p, dim, seed) / m_min
    d_max = float(torch.linalg.eigvalsh(damping).max())
    dt = 0.5 / max(np.sqrt(stiff), d_max / m_min)
    # slowest mode: overdamped (k lambda_2^2 / d_max) or underdamped (d_min / m_max)
    k = float(torch.linalg.eigvalsh(p.quadratic().detach())[0])
    d_min = float(torch.linalg.eigvalsh(damping).min())
    m_max = float(torch.linalg.eigvalsh(inertia).max())
    rate = min(k * g.algebraic_connectivity() ** 2 / d_max, d_min / m_max)
    steps = min(int(12.0 / (rate * dt)) + 1, 100_000)
    start = (lap @ x).norm()
    v_prev = float(storage_function(p, lap, x, xdot, inertia).detach())
    with torch.no_grad():
        for _ in range(steps):
            s = (x, xdot)
            k1 = f(s)
            k2 = f(tuple(a + 0.5 * dt * b for a, b in zip(s, k1)))
            k3 = f(tuple(a + 0.5 * dt * b for a, b in zip(s, k2)))
            k4 = f(tuple(a + dt * b for a, b in zip(s, k3)))
            x, xdot = (a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4))
            v = float(storage_function(p, lap, x, xdot, inertia))
            assert v <= v_prev + 1e-9 * (1 + abs(v_prev))
            v_prev = v
            if (lap @ x).norm() < 1e-3 * start and xdot.norm() < 1e-3:
                break
    assert (lap @ x).norm() < 1e-3 * start


def _local_obs(layout, g, x, xdot):
    return torch.as_tensor(local_observation(layout, g, x.numpy(), xdot.numpy()))


@pytest.mark.parametrize("second_order", [False, True])
@given(topology=TOPO, n=st.integers(2, 32), dim=DIM, seed=SEED)
def test_local_form_equals_batched_form(second_order, topology, n, dim, seed):
    g = make_graph(topology, n, seed=seed)
    layout = ObservationLayout(dim, g.max_degree, second_order=second_order)
    offsets = _team(n, dim, seed + 3)
    x, xdot = _team(n, dim, seed), _team(n, dim, seed + 1)
    obs = torch.as_tensor(local_observation(layout, g, x.numpy(), xdot.numpy(), offsets.numpy()))
    lap = torch.as_tensor(g.laplacian)
    for name in ("icnn", "linear"):
        torch.manual_seed(seed)
        head = make_policy(name, layout).double()
        with torch.no_grad():
            local = head(obs)
            if second_order:
                batched = consensus_force(head.potential, lap, x, xdot, head.damping, offsets)
            else:
                batched = consensus_velocity(head.potential, lap, x, offsets)
        torch.testing.assert_close(local, batched, rtol=1e-9, atol=1e-10)


@pytest.mark.parametrize("second_order", [False, True])
@given(topology=TOPO, n=st.integers(2, 16), dim=DIM, seed=SEED, shift=st.floats(-50, 50))
def test_translation_invariance(second_order, topology, n, dim, seed, shift):
    """pi(x + 1 (x) c) = pi(x) for ICNN and linear; FCNN and Normflow on absolute positions change."""
    g = make_graph(topology, n, seed=seed)
    x, xdot = _team(n, dim, seed), _team(n, dim, seed + 1)
    c = torch.full((dim,), shift, dtype=torch.float64) + _team(1, dim, seed + 2)[0]
    for name, absolute in (("icnn", False), ("linear", False), ("fcnn", True), ("normflow", True)):
        layout = ObservationLayout(dim, g.max_degree, second_order=second_order, absolute=absolute)
        torch.manual_seed(seed)
        head = make_policy(name, layout).double()
        with torch.no_grad():
            a = head(_local_obs(layout, g, x, xdot))
            b = head(_local_obs(layout, g, x + c, xdot))
        if absolute:
            assert (a - b).abs().max() > 1e-6, name
        else:
            err = (a - b).norm() / max(float(a.norm()), 1e-12)
            assert err <= 1e-6, name


def test_aggregates_with_offsets_vanish_in_formation():
    g = make_graph("ring", 6)
    offsets = _team(6, 2, 0)
    x = offsets + torch.tensor([3.0, -1.0], dtype=torch.float64)  # the formation, anywhere
    torch.testing.assert_close(aggregates(g.laplacian, x, offsets), torch.zeros(6, 2, dtype=torch.float64))
    q = QuadraticPotential(2)
    assert consensus_velocity(q, g.laplacian, x, offsets).abs().max() < 1e-12


def test_damping_forms():
    v = torch.randn(4, 3)
    torch.testing.assert_close(apply_damping(2.0, v), 2 * v)
    torch.testing.assert_close(apply_damping(torch.tensor([1.0, 2.0, 3.0]), v), v * torch.tensor([1.0, 2.0, 3.0]))
    torch.testing.assert_close(apply_damping(2 * torch.eye(3), v), 2 * v)


def _switched_obs(layout, g, x, xdot, offsets, rng, p_off):
    """Team observations with each edge switched off (both ends) with probability ``p_off``; every robot
    communicates its own y_j computed from the neighbours it still sees."""
    index, mask = g.neighbor_table()
    off = np.triu(rng.random((g.n, g.n)) < p_off, 1)
    off = off | off.T
    active = mask & ~off[np.arange(g.n)[:, None], index]
    x_hat = x - offsets
    m = active[..., None].astype(np.float64)
    rel = (x_hat[index] - x_hat[:, None]) * m
    y = -rel.sum(-2)
    fields = {"rel": rel, "mask": active.astype(np.float64)}
    if layout.second_order:
        fields.update(vel=xdot, nbr_aggregate=y[index] * m)
    if layout.absolute:
        fields["pos"] = x_hat
    return torch.as_tensor(layout.pack(**fields)), index


@pytest.mark.parametrize("second_order", [False, True])
@given(topology=TOPO, n=st.integers(2, 33), dim=DIM, seed=SEED, p_off=st.sampled_from([0.0, 0.3]))
@settings(max_examples=40, deadline=None)
def test_team_form_equals_per_robot_form(second_order, topology, n, dim, seed, p_off):
    """One potential evaluation per robot (team form) gives the per-robot law (4)/(8) and its parameter
    gradients, on every graph family, up to n = 33, with switched-off edges."""
    g = make_graph(topology, n, seed=seed)
    rng = np.random.default_rng(seed)
    x, xdot, offsets = (rng.normal(size=(n, dim)) for _ in range(3))
    for name, absolute, kwargs in (
        ("icnn", False, {}),
        ("icnn", False, {"activation": "relu"}),
        ("linear", False, {}),
        ("normflow", True, {}),
    ):
        layout = ObservationLayout(dim, g.max_degree, second_order=second_order, absolute=absolute)
        obs, index = _switched_obs(layout, g, x, xdot, offsets, rng, p_off)
        obs = obs.unsqueeze(0).expand(4, -1, -1) + torch.zeros(4, 1, 1, dtype=torch.float64)
        torch.manual_seed(seed)
        head = make_policy(name, layout, **kwargs).double()
        params = [p for p in head.parameters() if p.requires_grad]
        per_robot = head(obs)
        grads = torch.autograd.grad(per_robot.square().sum(), params, allow_unused=True) if params else ()
        head.use_team_form(index)
        team = head(obs)
        torch.testing.assert_close(team, per_robot, rtol=1e-6, atol=1e-6)
        team_grads = torch.autograd.grad(team.square().sum(), params, allow_unused=True) if params else ()
        for a, b in zip(team_grads, grads):
            if a is not None or b is not None:
                torch.testing.assert_close(a, b, rtol=1e-6, atol=1e-6)
        head.use_team_form(None)
        torch.testing.assert_close(head(obs), per_robot, rtol=0, atol=0)


def test_team_form_refuses_a_single_robots_observation():
    g = make_graph("ring", 5)
    layout = ObservationLayout(3, g.max_degree, second_order=True)
    head = make_policy("icnn", layout)
    head.use_team_form(g.neighbor_table()[0])
    with pytest.raises(ValueError, match=r"team form expects observations \[\.\.\., 5, obs_dim\]"):
        head(torch.zeros(7, 4, layout.size))
    with pytest.raises(ValueError, match="neighbour table has 4 slots"):
        head.use_team_form(np.zeros((5, 4), dtype=int))
