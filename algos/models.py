"""The critics (the actor is :mod:`algos.policy`).

The MAPPO critic reads the global state (or, when an env has none, all
observations) and returns one value per robot; the IPPO critic is one shared
MLP on each robot's own observation.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict.nn import TensorDictModule
from torch import nn

from algos.policy import OBS

VALUE = ("agents", "state_value")


class RunningNorm(nn.Module):
    """Standardise inputs by their running mean and variance over all batches seen (critic inputs).

    The critic reads positions and velocities whose spread is ~1 cm and ~1 cm/s: unscaled, a tanh MLP
    trained with Adam fits almost none of the return's variance (explained variance ~0 after 100k
    env steps on multi_insertion). The statistics are buffers (checkpointed); :meth:`update` is
    called by the trainer once per collected batch, before GAE.
    """

    def __init__(self, dim: int, eps: float = 1e-8, clip: float = 10.0):
        super().__init__()
        self.eps, self.clip = eps, clip
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("var", torch.ones(dim))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        x = x.reshape(-1, self.mean.shape[0]).to(torch.float64)
        n, m, v = x.shape[0], x.mean(0), x.var(0, unbiased=False)
        total = self.count + n
        delta = m - self.mean.double()
        mean = self.mean.double() + delta * n / total
        var = (self.var.double() * self.count + v * n + delta**2 * self.count * n / total) / total
        self.mean.copy_(mean.to(self.mean.dtype))  # in place: the loss's functional copy shares these tensors
        self.var.copy_(var.to(self.var.dtype))
        self.count.copy_(total)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return ((x - self.mean) / torch.sqrt(self.var + self.eps)).clamp(-self.clip, self.clip)


class ValueOffset(nn.Module):
    """Add a constant to the critic's output, set once from the first batch (:func:`init_critic_offset`).

    With rewards of order 1 per step the values are ~1 / (1 - gamma) (~90 at gamma 0.99 on
    multi_insertion); an MLP starting near 0 and trained by Adam at lr 3e-3 spends most of a short run
    reaching that level (explained variance ~0 at 100k env steps). Scaling the output by 1 / (1 - gamma)
    fixes the level but multiplies the critic's step in value units and slowed FCNN's learning; a
    data-driven offset does neither.
    """

    def __init__(self):
        super().__init__()
        self.register_buffer("offset", torch.zeros(()))
        self.register_buffer("initialised", torch.zeros((), dtype=torch.bool))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.offset


def mlp(in_dim: int, hidden: Sequence[int], out_dim: int, normalize: bool = False) -> nn.Sequential:
    layers, last = ([RunningNorm(in_dim)] if normalize else []), in_dim
    for h in hidden:
        layers += [nn.Linear(last, h), nn.Tanh()]
        last = h
    layers.append(nn.Linear(last, out_dim))
    if normalize:
        layers.append(ValueOffset())
    return nn.Sequential(*layers)


class CentralValue(nn.Module):
    """One value per robot from a global input ``[..., in_dim]`` (or all observations ``[..., n, o]``)."""

    def __init__(
        self, in_dim: int, n_agents: int, hidden: Sequence[int], flatten_agents: bool, normalize: bool = False
    ):
        super().__init__()
        self.n_agents = n_agents
        self.flatten_agents = flatten_agents
        self.net = mlp(in_dim, hidden, n_agents, normalize)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.flatten_agents:
            x = x.flatten(-2)
        return self.net(x).unsqueeze(-1)


def make_critic(
    algo: str, obs_dim: int, state_dim: int | None, n_agents: int, hidden: Sequence[int], normalize: bool = False
) -> TensorDictModule:
    """MAPPO: centralised on ``"state"`` (all observations without one); IPPO: per robot on its own observation.

    ``normalize``: standardise the critic's input with a :class:`RunningNorm` (see :func:`update_critic_norm`)
    and add a :class:`ValueOffset` set from the first batch's value targets (:func:`init_critic_offset`).
    """
    if algo == "ippo":
        return TensorDictModule(mlp(obs_dim, hidden, 1, normalize), in_keys=[OBS], out_keys=[VALUE])
    if state_dim is None:
        return TensorDictModule(
            CentralValue(n_agents * obs_dim, n_agents, hidden, True, normalize), in_keys=[OBS], out_keys=[VALUE]
        )
    return TensorDictModule(
        CentralValue(state_dim, n_agents, hidden, False, normalize), in_keys=["state"], out_keys=[VALUE]
    )


def update_critic_norm(critic: TensorDictModule, batch) -> None:
    """Update the critic's input statistics (if it has a :class:`RunningNorm`) with a collected batch."""
    norms = [m for m in critic.modules() if isinstance(m, RunningNorm)]
    if not norms:
        return
    x = batch[critic.in_keys[0]]
    inner = critic.module
    if isinstance(inner, CentralValue) and inner.flatten_agents:
        x = x.flatten(-2)
    norms[0].update(x)


def init_critic_offset(critic: TensorDictModule, batch, gamma: float) -> bool:
    """Once per run: shift the critic's :class:`ValueOffset` so that its mean value on a batch (that has
    been through GAE) is the bootstrapped level ``mean reward / (1 - gamma)`` (episodes are truncated,
    not terminated). Returns True when it set it (GAE must then be recomputed)."""
    offsets = [m for m in critic.modules() if isinstance(m, ValueOffset)]
    if not offsets or bool(offsets[0].initialised) or gamma >= 1:
        return False
    level = batch["next", "agents", "reward"].mean() / (1.0 - gamma)
    gap = level - batch[VALUE].mean()
    offsets[0].offset.copy_(offsets[0].offset + gap)  # in place: the loss's functional copy shares the buffer
    offsets[0].initialised.fill_(True)
    return True
