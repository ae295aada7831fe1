"""The actor (a Gaussian around a ``marl_consensus`` mean head) and the critics.

All robots share the actor's parameters: the head maps ``[..., n, obs_dim]`` to
``[..., n, act_dim]``. The MAPPO critic reads the global state (or, when an
env has none, all observations) and returns one value per robot; the IPPO
critic is one shared MLP on each robot's own observation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import IndependentNormal, ProbabilisticActor

from marl_consensus import GaussianHead, ObservationLayout, make_policy

OBS = ("agents", "observation")
ACTION = ("agents", "action")
VALUE = ("agents", "state_value")


def mlp(in_dim: int, hidden: Sequence[int], out_dim: int) -> nn.Sequential:
    layers, last = [], in_dim
    for h in hidden:
        layers += [nn.Linear(last, h), nn.Tanh()]
        last = h
    return nn.Sequential(*layers, nn.Linear(last, out_dim))


@dataclass(frozen=True)
class FlatLayout:
    """A plain observation ``[obs_dim]`` -> action ``[dim]``: all the FCNN head reads of a layout."""

    size: int
    dim: int
    absolute: bool = True


def make_actor(policy_cfg, layout: ObservationLayout | FlatLayout, act_dim: int, action_scale: float,
               linear_gains: tuple[float, float] | None = None) -> ProbabilisticActor:
    """Gaussian actor around ``make_policy(policy_cfg.name, layout)``; std = init_std * action_scale.

    A ``gain`` or ``damping`` keyword left ``None`` takes the task's ``linear_gains`` (k, D),
    the scale at which its untrained linear law acts.
    """
    kwargs = dict(policy_cfg.kwargs)
    for name, value in zip(("gain", "damping"), linear_gains or ()):
        if name in kwargs and kwargs[name] is None:
            kwargs[name] = float(value)
    head = make_policy(policy_cfg.name, layout, **{k: v for k, v in kwargs.items() if v is not None})
    gaussian = GaussianHead(head, act_dim, init_std=policy_cfg.init_std * action_scale)
    module = TensorDictModule(gaussian, in_keys=[OBS], out_keys=[("agents", "loc"), ("agents", "scale")])
    return ProbabilisticActor(
        module,
        in_keys=[("agents", "loc"), ("agents", "scale")],
        out_keys=[ACTION],
        distribution_class=IndependentNormal,
        return_log_prob=True,
    )


class CentralValue(nn.Module):
    """One value per robot from a global input ``[..., in_dim]`` (or all observations ``[..., n, o]``)."""

    def __init__(self, in_dim: int, n_agents: int, hidden: Sequence[int], flatten_agents: bool):
        super().__init__()
        self.n_agents = n_agents
        self.flatten_agents = flatten_agents
        self.net = mlp(in_dim, hidden, n_agents)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.flatten_agents:
            x = x.flatten(-2)
        return self.net(x).unsqueeze(-1)


def make_critic(algo: str, obs_dim: int, state_dim: int | None, n_agents: int, hidden: Sequence[int]) -> TensorDictModule:
    """MAPPO: centralised on ``"state"`` (all observations without one); IPPO: per robot on its own observation."""
    if algo == "ippo":
        return TensorDictModule(mlp(obs_dim, hidden, 1), in_keys=[OBS], out_keys=[VALUE])
    if state_dim is None:
        return TensorDictModule(CentralValue(n_agents * obs_dim, n_agents, hidden, True), in_keys=[OBS], out_keys=[VALUE])
    return TensorDictModule(CentralValue(state_dim, n_agents, hidden, False), in_keys=["state"], out_keys=[VALUE])
