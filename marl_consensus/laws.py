"""Consensus control laws, batched over the team and local to one robot.

Batched (the stacked forms of the paper), with x of shape [..., n, d] and the
formation offsets c_i applied as x^ = x - c (section 3.2):

* :func:`consensus_velocity` - eq. (8):  u_i = -grad P(y_i),  y = L x^
* :func:`consensus_force`    - eq. (5) without gravity (the robots' low-level
  controllers compensate it):  tau = -D xdot - L grad P~(L x^)

Local (what robot i can know, see :mod:`marl_consensus.observation`): the
relative positions ``rel_j = x^_j - x^_i`` of its neighbours, for the force law
also its own velocity and the aggregates ``y_j`` its neighbours communicate:

* :func:`local_consensus_velocity` - eq. (8) from ``rel``
* :func:`local_consensus_force`    - eq. (4): tau_i = -D_i xdot_i
  - sum_{j in N_i} [grad P(y_i) - grad P(y_j)]

Team form of the local law (every robot's observation at once, as in training):

* :func:`team_consensus_force` - eq. (4) for all robots with one grad P per
  robot, the neighbours' grad P(y_j) gathered over the neighbour table; equal to
  :func:`local_consensus_force` whenever each communicated y_j is robot j's own

and :func:`storage_function`, the V of the proof of Theorem 1.
"""

from __future__ import annotations

import numpy as np
import torch


def _as_tensor(a, like: torch.Tensor) -> torch.Tensor:
    return torch.as_tensor(a, dtype=like.dtype, device=like.device)


def _check_team(laplacian, x, dim: int | None = None) -> None:
    """One-line errors for a team state that does not fit the graph or the potential."""
    if not torch.is_tensor(x) or not x.is_floating_point() or x.dim() < 2:
        raise ValueError(
            f"x must be a floating-point tensor [..., n, d], got "
            f"{getattr(x, 'dtype', type(x).__name__)} of shape {tuple(getattr(x, 'shape', ()))}"
        )
    n = tuple(np.shape(laplacian))
    if n != (x.shape[-2], x.shape[-2]):
        raise ValueError(
            f"laplacian has shape {n}, x has {x.shape[-2]} robots: need a ({x.shape[-2]}, {x.shape[-2]}) Laplacian"
        )
    if dim is not None and x.shape[-1] != dim:
        raise ValueError(f"x has dimension {x.shape[-1]} but the potential has dim {dim}")


def aggregates(laplacian, x: torch.Tensor, offsets=None) -> torch.Tensor:
    """y = L x^, i.e. y_i = sum_{j in N_i} (x^_i - x^_j), shape [..., n, d]."""
    _check_team(laplacian, x)
    if offsets is not None:
        x = x - _as_tensor(offsets, x)
    return _as_tensor(laplacian, x) @ x


def apply_damping(damping, v: torch.Tensor) -> torch.Tensor:
    """D v for a scalar, a [d] diagonal, a [d, d] matrix or per-robot [n, d, d]."""
    damping = _as_tensor(damping, v)
    if damping.dim() == 0 or damping.dim() == 1:
        return damping * v
    return (damping @ v.unsqueeze(-1)).squeeze(-1)


def consensus_velocity(potential, laplacian, x: torch.Tensor, offsets=None) -> torch.Tensor:
    """Eq. (8): u_i = -grad P(sum_{j in N_i}(x^_i - x^_j)), x: [..., n, d]."""
    _check_team(laplacian, x, getattr(potential, "dim", None))
    return -potential.gradient(aggregates(laplacian, x, offsets))


def consensus_force(potential, laplacian, x, xdot, damping, offsets=None) -> torch.Tensor:
    """Eq. (5) without g(x): tau = -D xdot - L grad P~(L x^), x, xdot: [..., n, d]."""
    _check_team(laplacian, x, getattr(potential, "dim", None))
    if not torch.is_tensor(xdot) or xdot.shape != x.shape:
        raise ValueError(
            f"xdot must be a tensor shaped like x {tuple(x.shape)}, got {tuple(getattr(xdot, 'shape', ()))}"
        )
    grad = potential.gradient(aggregates(laplacian, x, offsets))
    return -apply_damping(damping, xdot) - _as_tensor(laplacian, x) @ grad


def local_aggregate(rel: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """y_i = sum_j (x^_i - x^_j) = -sum_j mask_j rel_j; rel: [..., K, d], mask: [..., K]."""
    return -(rel * mask.unsqueeze(-1)).sum(-2)


def local_consensus_velocity(potential, rel: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Eq. (8) for one robot from its neighbours' relative positions."""
    return -potential.gradient(local_aggregate(rel, mask))


def local_consensus_force(potential, rel, mask, vel, nbr_aggregate, damping) -> torch.Tensor:
    """Eq. (4) for one robot: tau_i = -D_i xdot_i - sum_{j in N_i}[grad P(y_i) - grad P(y_j)].

    ``nbr_aggregate`` [..., K, d] holds the y_j communicated by the neighbours.
    """
    grad_i = potential.gradient(local_aggregate(rel, mask))
    grad_j = potential.gradient(nbr_aggregate)
    coupling = ((grad_i.unsqueeze(-2) - grad_j) * mask.unsqueeze(-1)).sum(-2)
    return -apply_damping(damping, vel) - coupling


def team_consensus_force(potential, rel, mask, vel, index, damping) -> torch.Tensor:
    """Eq. (4) for the whole team: rel [..., n, K, d], mask [..., n, K], vel [..., n, d], index [n, K].

    grad P is evaluated once per robot, at y_i = -sum_k mask_ik rel_ik, and robot i's coupling
    sum_k mask_ik [grad P(y_i) - grad P(y_index_ik)] reads its neighbours' gradients from the
    team's: n potential evaluations per step instead of n (1 + K) in the per-robot form.
    """
    grad = potential.gradient(local_aggregate(rel, mask))  # [..., n, d]
    index = torch.as_tensor(index, dtype=torch.long, device=grad.device)  # a no-op for a long tensor on the device
    grad_j = grad[..., index, :]  # [..., n, K, d]
    coupling = ((grad.unsqueeze(-2) - grad_j) * mask.unsqueeze(-1)).sum(-2)
    return -apply_damping(damping, vel) - coupling


def storage_function(potential, laplacian, x, xdot, inertia, offsets=None) -> torch.Tensor:
    """V = sum_i P(L_i x^) + 1/2 xdot^T M xdot (proof of Theorem 1); inertia: [..., n, d, d]."""
    y = aggregates(laplacian, x, offsets)
    kinetic = 0.5 * (xdot.unsqueeze(-2) @ inertia @ xdot.unsqueeze(-1)).squeeze(-1).squeeze(-1)
    return potential(y).sum(-1) + kinetic.sum(-1)
