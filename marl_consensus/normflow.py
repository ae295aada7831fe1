"""RealNVP diffeomorphism phi: R^d -> R^d of the Consensus Normflow baseline.

Yin et al. (2022): a stack of RealNVP modules, each two affine couplings that
split the coordinates into a low and a high part (no permutation), with scale
``exp(s)`` and coupling nets Linear-SELU-Linear-SELU-Linear.

One deviation, for numerical safety: the log-scale is soft-clamped,
``s <- s_max * tanh(s / s_max)`` (``s_max = 3`` by default). With the original
unbounded ``exp(s)`` the composed couplings overflow to inf/NaN a few metres
away from the training region (the displacement test of Figure 4), which would
crash an episode instead of letting the baseline fail it. ``max_log_scale=None``
restores the original. :meth:`RealNVP.jacobian`
returns d phi / dx, which the consensus law pulls the latent error back through.
"""

from __future__ import annotations

import torch
from torch import nn

ACTIVATIONS = {"selu": nn.SELU, "relu": nn.ReLU}  # selu: the predecessor code's; relu: the L4DC paper's networks


def _coupling_net(n_in: int, n_out: int, hidden: int, activation: str = "selu") -> nn.Sequential:
    if activation not in ACTIVATIONS:
        raise ValueError(f"unknown coupling activation '{activation}'; valid: {', '.join(ACTIVATIONS)}")
    act = ACTIVATIONS[activation]
    net = nn.Sequential(nn.Linear(n_in, hidden), act(), nn.Linear(hidden, hidden), act(), nn.Linear(hidden, 2 * n_out))
    for m in net:
        if isinstance(m, nn.Linear):
            nn.init.xavier_uniform_(m.weight)
            nn.init.zeros_(m.bias)
    return net


class AffineCoupling(nn.Module):
    """x_b <- x_b * exp(s(x_a)) + t(x_a), with (a, b) = (low, high) or (high, low)."""

    def __init__(self, dim: int, hidden: int, flip: bool, max_log_scale: float | None, activation: str = "selu"):
        super().__init__()
        self.split = dim // 2
        self.flip = flip
        self.max_log_scale = max_log_scale
        n_cond = dim - self.split if flip else self.split
        self.net = _coupling_net(n_cond, dim - n_cond, hidden, activation)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        lo, hi = x[..., : self.split], x[..., self.split :]
        cond, moved = (hi, lo) if self.flip else (lo, hi)
        s, t = self.net(cond).chunk(2, dim=-1)
        if self.max_log_scale is not None:
            s = self.max_log_scale * torch.tanh(s / self.max_log_scale)
        moved = moved * torch.exp(s) + t
        return torch.cat((moved, cond) if self.flip else (cond, moved), dim=-1)


class RealNVP(nn.Module):
    """phi = composition of ``n_flows`` RealNVP modules (two couplings each)."""

    def __init__(
        self, dim: int, n_flows: int = 1, hidden: int = 16, max_log_scale: float | None = 3.0, activation: str = "selu"
    ):
        super().__init__()
        if dim < 2:
            raise ValueError(f"RealNVP needs dim >= 2 to split coordinates, got {dim}")
        if n_flows < 1 or hidden < 1:
            raise ValueError(f"n_flows and hidden must be >= 1, got {n_flows}, {hidden}")
        self.dim = dim
        self.layers = nn.ModuleList(
            AffineCoupling(dim, hidden, flip, max_log_scale, activation)
            for _ in range(n_flows)
            for flip in (False, True)
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for layer in self.layers:
            x = layer(x)
        return x

    def jacobian(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(phi(x) [..., d], d phi/dx [..., d, d]) by d backward passes.

        Differentiable with respect to the parameters whenever grad mode is on;
        computed under ``enable_grad`` so that it also works inside ``no_grad``.
        """
        build_graph = torch.is_grad_enabled()
        with torch.enable_grad():
            x = x.detach().requires_grad_(True)
            z = self(x)
            rows = [
                torch.autograd.grad(z[..., k].sum(), x, create_graph=build_graph, retain_graph=True)[0]
                for k in range(self.dim)
            ]
        jac = torch.stack(rows, dim=-2)
        return (z, jac) if build_graph else (z.detach(), jac.detach())
