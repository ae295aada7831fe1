"""A policy head of your own in one file: a saturated consensus law, registered as ``saturated``.

Its potential ``P(y) = sum_k g_k c_k^2 log cosh(y_k / c_k)`` is convex, with ``grad P(y) = g c tanh(y / c)``: near
consensus the law is the linear one, ``u_i = -g y_i`` (eq. 8), and far from it each axis' command saturates at
``g c``; under force control it is eq. (4) with a damping D. The gains g, the saturations c (metres) and D are
learned, each kept positive by a softplus. Subclass :class:`marl_consensus.Head`, say what the head can do in its
class attributes (here the defaults: decentralisable, reads a robot's own observation through the layout, learns;
not exportable: the numpy controller knows the ICNN and quadratic potentials only), and register it when the
module is imported::

    python examples/custom_head.py                  # builds it on a team and checks its law against grad P
    cd examples && python -m algos.train task.module=custom_head policy=custom policy.name=saturated
    python -m algos.evaluate checkpoint=runs/<run>/checkpoints/last.pt task_module=custom_head   # named again
    cd examples && python -m algos.bench.sweep +experiment=smoke task.module=custom_head policy=custom \\
        policy.name=saturated

``task.module`` is the one key that imports code of yours before a run (a task's, a head's, or both from one
module); a checkpoint never imports it: evaluation and execution take ``task_module=`` again. ``policy=custom``
(``algos/conf/policy/custom.yaml``) is the policy group's template: ``policy.name`` the registered name, the
head's keywords in ``policy.kwargs`` (``+policy.kwargs.saturation=0.2``).
"""

import torch
from torch.nn import functional as F

import marl_consensus
from marl_consensus import Head, ObservationLayout, local_consensus_force, local_consensus_velocity
from marl_consensus.potentials import inverse_softplus


class SaturatedPotential(torch.nn.Module):
    """``P(y) = sum_k g_k c_k^2 log cosh(y_k / c_k)``, g and c learned and positive."""

    def __init__(self, dim: int, gain: float, saturation: float):
        super().__init__()
        self.gain_raw = torch.nn.Parameter(torch.full((dim,), inverse_softplus(gain)))
        self.saturation_raw = torch.nn.Parameter(torch.full((dim,), inverse_softplus(saturation)))

    def forward(self, y: torch.Tensor) -> torch.Tensor:
        g, c = F.softplus(self.gain_raw), F.softplus(self.saturation_raw)
        return (g * c**2 * (torch.logaddexp(y / c, -y / c) - torch.log(torch.tensor(2.0)))).sum(-1)

    def gradient(self, y: torch.Tensor) -> torch.Tensor:
        g, c = F.softplus(self.gain_raw), F.softplus(self.saturation_raw)
        return g * c * torch.tanh(y / c)


class SaturatedConsensusHead(Head):
    """u_i = -grad P(y_i) (eq. 8) or tau_i = -D xdot_i - sum_j [grad P(y_i) - grad P(y_j)] (eq. 4)."""

    def __init__(self, layout: ObservationLayout, gain: float = 1.0, saturation: float = 0.5, damping: float = 1.0):
        super().__init__()
        if min(gain, saturation, damping) <= 0:
            raise ValueError(f"gain, saturation and damping must be > 0, got {gain}, {saturation}, {damping}")
        self.layout = layout
        self.potential = SaturatedPotential(layout.dim, gain, saturation)
        self.damping_raw = torch.nn.Parameter(torch.full((layout.dim,), inverse_softplus(damping)))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        o = self.layout.split(obs)
        if not self.layout.second_order:
            return local_consensus_velocity(self.potential, o["rel"], o["mask"])
        damping = F.softplus(self.damping_raw)
        return local_consensus_force(self.potential, o["rel"], o["mask"], o["vel"], o["nbr_aggregate"], damping)


marl_consensus.register_head("saturated", SaturatedConsensusHead)

if __name__ == "__main__":
    graph = marl_consensus.make_graph("ring", 5)
    layout = ObservationLayout(3, graph.max_degree)
    head = marl_consensus.make_policy("saturated", layout, saturation=0.2)
    x = torch.randn(5, 3, dtype=torch.float64)
    obs = torch.as_tensor(marl_consensus.local_observation(layout, graph, x.numpy()), dtype=torch.float32)
    y = torch.as_tensor(graph.laplacian, dtype=torch.float32) @ x.float()  # y_i = sum_j (x_i - x_j)
    y.requires_grad_(True)
    (grad,) = torch.autograd.grad(head.potential(y).sum(), y)
    torch.testing.assert_close(head(obs), -grad)  # eq. (8): the action is -grad P(y_i)
    print(f"saturated head: {sum(p.numel() for p in head.parameters())} parameters; u_i = -grad P(y_i) holds")
