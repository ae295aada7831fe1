"""Convex potentials P: R^d -> R whose gradient drives the consensus laws.

:class:`ICNNPotential` is the input-convex neural network of eq. (3) (Amos et
al., 2017), normalised so that consensus is an equilibrium and made strongly
convex by a quadratic term:

    P(y) = beta * [f(y) - f(0) - grad f(0)^T y] + 1/2 y^T A y,     A = mu I + F F^T

with ``f`` the ICNN, ``beta >= 0`` and the factor ``F`` (d x d) learned. Then P
is convex (every term is), mu-strongly convex, ``P(0) = 0`` and ``grad P(0) = 0``.
The learned quadratic term is the "ICNN augmented with a quadratic term" of the
paper (section 2.3) with a full positive-definite matrix instead of a scalar
gain: an anisotropic quadratic is the simplest shaped approach (align fast
across an insertion axis, move slowly along it), and a d x d factor makes it
directly learnable instead of leaving it to the ICNN's hidden units.

The gradient is written in closed form (a hand-written backward pass through
the ICNN layers) instead of calling ``torch.autograd.grad``. It is therefore an
ordinary differentiable function of the parameters - PPO's loss can back-propagate
through it - and it also works under ``torch.no_grad()`` (the collector's
rollouts), without a second-order autograd graph.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn
from torch.nn import functional as F

ACTIVATIONS = ("softplus", "relu")


def inverse_softplus(x: float) -> float:
    """softplus^-1(x) = log(exp(x) - 1), written to stay finite for large x."""
    if x <= 0:
        raise ValueError(f"softplus^-1 needs x > 0, got {x}")
    return x + math.log(-math.expm1(-x))


class QuadraticPotential(nn.Module):
    """P(y) = 1/2 y^T A y: the gradient A y gives the linear consensus law (2).

    ``gain`` is a scalar k (A = k I, the classic protocol), a length-d diagonal,
    or a symmetric positive-definite d x d matrix (an anisotropic law).
    """

    def __init__(self, dim: int, gain=1.0):
        super().__init__()
        a = torch.as_tensor(gain, dtype=torch.float64)
        if a.dim() == 0:
            a = a * torch.eye(dim, dtype=torch.float64)
        elif a.dim() == 1:
            a = torch.diag(a)
        if a.shape != (dim, dim):
            raise ValueError(
                f"gain must be a scalar, a length-{dim} diagonal or a {dim}x{dim} matrix, got shape {tuple(a.shape)}"
            )
        if not torch.allclose(a, a.T) or torch.linalg.eigvalsh(a)[0] <= 0:
            raise ValueError(f"gain must be > 0 (symmetric positive definite), got {gain}")
        self.dim = dim
        self.register_buffer("matrix", a.to(torch.get_default_dtype()))

    def quadratic(self) -> torch.Tensor:
        return self.matrix

    def forward(self, y: torch.Tensor) -> torch.Tensor:
        return 0.5 * ((y @ self.matrix.to(y.dtype)) * y).sum(-1)

    def gradient(self, y: torch.Tensor) -> torch.Tensor:
        return y @ self.matrix.to(y.dtype)


class HuberPotential(nn.Module):
    """The Huber function, P(y) = k/2 |y|^2 for |y| <= c and k c (|y| - c/2) beyond: convex, C^1, its gradient
    k y min(1, c / |y|) the linear law (2) near consensus and of norm k c (a speed limit under eq. 8) far from it.
    A hand-designed P for tasks whose robots must approach at a bounded speed (``pz_envs.docking``'s oracle)."""

    def __init__(self, dim: int, gain: float = 1.0, radius: float = 1.0):
        super().__init__()
        if gain <= 0 or radius <= 0:
            raise ValueError(f"gain and radius must be > 0, got gain {gain}, radius {radius}")
        self.dim, self.gain, self.radius = dim, float(gain), float(radius)

    def forward(self, y: torch.Tensor) -> torch.Tensor:
        r = torch.linalg.vector_norm(y, dim=-1)
        k, c = self.gain, self.radius
        return torch.where(r <= c, 0.5 * k * r * r, k * c * (r - 0.5 * c))

    def gradient(self, y: torch.Tensor) -> torch.Tensor:
        r = torch.linalg.vector_norm(y, dim=-1, keepdim=True)
        return self.gain * y * torch.clamp(self.radius / r.clamp_min(1e-30), max=1.0)


class ICNNPotential(nn.Module):
    """Strongly convex ICNN potential with P(0) = 0 and grad P(0) = 0 (eq. 3).

    Layers: z_1 = g(W_0^x y + b_0), z_{k+1} = g(W_k^z z_k + W_k^x y + b_k),
    f(y) = w^z . z_K. The z-weights are ``softplus(raw) / fan_in`` (nonnegative),
    ``g`` is softplus (smooth, default) or ReLU (the paper's choice); both are
    convex and non-decreasing, so f is convex.

    ``strong_convexity`` is the floor mu of the quadratic term; ``gain`` its
    initial value (A = gain * I); ``beta`` the initial weight of the ICNN part.
    A small ``beta`` starts training close to the linear law with gain ``gain``.
    ``learn_quadratic=False`` keeps ``A = gain * I`` fixed: the scalar quadratic term for strong convexity
    that the paper describes (section 2.3), with only the ICNN ``f`` and ``beta`` learned.
    """

    def __init__(
        self,
        dim: int,
        hidden_sizes: Sequence[int] = (64, 64),
        activation: str = "softplus",
        strong_convexity: float = 0.1,
        gain: float = 1.0,
        beta: float = 0.1,
        learn_quadratic: bool = True,
    ):
        super().__init__()
        if activation not in ACTIVATIONS:
            raise ValueError(f"unknown activation '{activation}'; valid: {', '.join(ACTIVATIONS)}")
        if dim < 1:
            raise ValueError(f"dim must be >= 1, got {dim}")
        if not hidden_sizes or any(h < 1 for h in hidden_sizes):
            raise ValueError(f"hidden_sizes must be a non-empty list of positive ints, got {hidden_sizes}")
        if strong_convexity <= 0:
            raise ValueError(f"strong_convexity must be > 0, got {strong_convexity}")
        if gain <= strong_convexity:
            raise ValueError(f"gain ({gain}) must exceed strong_convexity ({strong_convexity})")
        if beta <= 0:
            raise ValueError(f"beta must be > 0, got {beta}")
        self.dim = dim
        self.activation = activation
        self.strong_convexity = float(strong_convexity)
        sizes = list(hidden_sizes)
        self.wx = nn.ModuleList(nn.Linear(dim, h) for h in sizes)  # W_k^x, b_k
        self.wz_raw = nn.ParameterList(
            nn.Parameter(torch.randn(h_out, h_in) * 0.1 - 1.0) for h_in, h_out in zip(sizes[:-1], sizes[1:])
        )
        self.out_raw = nn.Parameter(torch.randn(sizes[-1]) * 0.1 - 1.0)
        factor = math.sqrt(gain - strong_convexity) * torch.eye(dim)
        if learn_quadratic:
            self.quad_factor = nn.Parameter(factor)
        else:
            self.register_buffer("quad_factor", factor)
        self.beta_raw = nn.Parameter(torch.tensor(inverse_softplus(beta)))

    # -- parameters in their constrained form ---------------------------------
    def _wz(self, k: int) -> torch.Tensor:
        raw = self.wz_raw[k]
        return F.softplus(raw) / raw.shape[1]

    def _out(self) -> torch.Tensor:
        return F.softplus(self.out_raw) / self.out_raw.shape[0]

    def quadratic(self) -> torch.Tensor:
        """A = mu I + F F^T, symmetric with eigenvalues >= mu."""
        mu = torch.diag_embed(torch.full_like(self.quad_factor[0], self.strong_convexity))
        return mu + self.quad_factor @ self.quad_factor.T

    @property
    def beta(self) -> torch.Tensor:
        return F.softplus(self.beta_raw)

    def _g(self, a: torch.Tensor) -> torch.Tensor:
        return F.softplus(a) if self.activation == "softplus" else F.relu(a)

    def _dg(self, a: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(a) if self.activation == "softplus" else (a > 0).to(a.dtype)

    # -- the ICNN f, its value and input gradient ------------------------------
    def _f_and_grad(self, y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        wz = [self._wz(k) for k in range(len(self.wz_raw))]  # constrained once per call
        out = self._out()
        pre, z = [], None
        for k, layer in enumerate(self.wx):
            a = layer(y) if z is None else layer(y) + z @ wz[k - 1].T
            pre.append(a)
            z = self._g(a)
        f = z @ out
        upstream = out.expand_as(pre[-1])  # df/dz_K
        grad = None
        for k in range(len(pre) - 1, -1, -1):
            delta = upstream * self._dg(pre[k])  # df/da_k
            step = delta @ self.wx[k].weight
            grad = step if grad is None else grad + step
            if k > 0:
                upstream = delta @ wz[k - 1]
        return f, grad

    def _with_origin(self, y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """f and grad f at the rows of y and at 0, in one pass over the layers."""
        flat = y.reshape(-1, self.dim)
        rows = torch.cat([flat, flat.new_zeros(1, self.dim)])
        f, g = self._f_and_grad(rows)
        lead = y.shape[:-1]
        return f[:-1].reshape(lead), g[:-1].reshape(y.shape), f[-1], g[-1]

    def forward(self, y: torch.Tensor) -> torch.Tensor:
        """P(y) for y of shape [..., dim] -> [...]."""
        f, _, f0, g0 = self._with_origin(y)
        icnn = f - f0 - y @ g0
        return self.beta * icnn + 0.5 * ((y @ self.quadratic()) * y).sum(-1)

    def gradient(self, y: torch.Tensor) -> torch.Tensor:
        """grad P(y) = beta [grad f(y) - grad f(0)] + A y, shape [..., dim]."""
        _, g, _, g0 = self._with_origin(y)
        return self.beta * (g - g0) + y @ self.quadratic()
