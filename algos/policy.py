"""The policy, one object (the role of CleanRL's ``Agent``): the mean law mu(o) and its exploration noise.

    a = mu(o) + noise + white * eps     (algos/exploration.py: white, or gSDE on the consensus error)

``mu`` is a :mod:`marl_consensus` head (the ICNN law of eq. 8 / eq. 4, Consensus Normflow, an FCNN, the
linear law); all robots share its parameters and it maps ``[..., n, obs_dim]`` to ``[..., n, act_dim]``.
:meth:`Policy.act` is the one way to act: the mean law (``stochastic=False``, the deployable controller) or
a draw with the trained noise, seeded by a ``torch.Generator``. The trainer wraps the same object in
TorchRL's :class:`~torchrl.modules.ProbabilisticActor` (:func:`make_actor`) for the collector and the PPO
loss; evaluation, decentralised execution and export take it from a checkpoint (:func:`build_policy`).
"""

from __future__ import annotations

import copy
import itertools

import numpy as np
import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import ProbabilisticActor

from algos.exploration import NOISE, ExplorationNormal, WhiteNoise, make_exploration, sample_action
from marl_consensus import TeamForm, head_class, make_policy

OBS = ("agents", "observation")
ACTION = ("agents", "action")


class Policy(nn.Module):
    """Mean head ``mean_head`` and noise model ``exploration``; ``forward`` gives (loc, scale, noise, white)."""

    def __init__(self, mean_head: nn.Module, exploration: WhiteNoise):
        super().__init__()
        self.mean_head, self.exploration = mean_head, exploration

    @classmethod
    def of_law(cls, mean_head: nn.Module) -> Policy:
        """The policy of a bare law (an untrained linear law, a hand-set head): deterministic use only, its
        white noise at std 1 never trained."""
        noise = WhiteNoise(mean_head.layout.dim, 1.0)
        return cls(
            mean_head, noise.to(next(itertools.chain(mean_head.parameters(), mean_head.buffers()), noise.log_std).dtype)
        )

    def forward(self, obs: torch.Tensor, episode_noise: torch.Tensor | None = None):
        loc = self.mean_head(obs)
        return (loc, *self.exploration(obs, loc, episode_noise))

    @property
    def decentralisable(self) -> bool:
        """Whether one copy can run on each robot's own information, as the head's class states
        (:attr:`marl_consensus.Head.decentralisable`: every built-in head but the central FCNN)."""
        return self.mean_head.decentralisable

    @property
    def dtype(self) -> torch.dtype:
        """The mean law's dtype (observations are cast to it)."""
        return next(
            itertools.chain(self.mean_head.parameters(), self.mean_head.buffers()), self.exploration.log_std
        ).dtype

    def draw_episode_noise(self, num_envs: int, generator: torch.Generator | None = None) -> torch.Tensor | None:
        """The per-episode noise of ``num_envs`` simulations (gSDE's E), or None for white noise."""
        return self.exploration.draw(num_envs, generator)

    @torch.no_grad()
    def act(
        self,
        obs,
        stochastic: bool = False,
        generator: torch.Generator | None = None,
        episode_noise: torch.Tensor | None = None,
    ):
        """Actions for ``obs`` (a tensor, or a numpy array: numpy back): the mean law, or with ``stochastic``
        a draw of the trained noise (``episode_noise`` from :meth:`draw_episode_noise`)."""
        as_numpy = isinstance(obs, np.ndarray)
        x = torch.as_tensor(obs, dtype=self.dtype) if as_numpy else obs
        if stochastic:
            loc, _, noise, white = self(x, episode_noise)
            a = sample_action(loc, noise, white, generator)
        else:
            a = self.mean_head(x)
        return a.double().numpy() if as_numpy else a

    def use_team_form(self, index) -> None:
        """Read the whole team's observations with neighbour table ``index`` [n, K] (a consensus head's team
        form, :class:`marl_consensus.TeamForm`); ``None``: the per-robot form. Other heads are unchanged."""
        if isinstance(self.mean_head, TeamForm):
            self.mean_head.use_team_form(index)

    def per_robot(self) -> Policy:
        """A copy for one robot: the per-robot form, reading its own observation."""
        policy = copy.deepcopy(self)
        policy.use_team_form(None)
        return policy

    def stats(self) -> dict[str, float]:
        """The noise scales, for the training log (``policy/std``, and gSDE's ``policy/sde_sigma``)."""
        return self.exploration.stats()


def build_policy(
    policy_cfg,
    exploration_cfg,
    layout,
    act_dim: int,
    action_scale: float,
    linear_law=None,
    neighbor_index=None,
    n_agents: int | None = None,
) -> Policy:
    """The :class:`Policy` of a config: ``make_policy(policy_cfg.name, layout)`` and the noise of
    ``exploration_cfg``, white std ``policy_cfg.init_std * action_scale`` (gSDE: Sigma's entries of std
    ``exploration_cfg.sde_std * k``).

    A ``gain`` or ``damping`` keyword left ``None`` takes the task's ``linear_law`` (k, D), the scale at
    which its untrained linear law acts. ``neighbor_index`` (the graph's neighbour table [n, K]) puts a
    consensus head in its team form: it then reads the whole team's observations with one potential
    evaluation per robot. gSDE needs the env's :func:`algos.exploration.noise_transform`.
    """
    kwargs = dict(policy_cfg.kwargs)
    for name, value in zip(("gain", "damping"), linear_law or ()):
        if name == "damping" and not getattr(layout, "second_order", False):
            continue  # a first-order task has no damping (its linear_law may say 0)
        if name in kwargs and kwargs[name] is None:
            kwargs[name] = float(value)
    if head_class(policy_cfg.name).team_input:
        kwargs["n_agents"] = n_agents
    head = make_policy(policy_cfg.name, layout, **{k: v for k, v in kwargs.items() if v is not None})
    gain = linear_law[0] if linear_law else 1.0
    sde = (
        {}
        if exploration_cfg.name == "white"
        else {"sigma_std": exploration_cfg.sde_std * gain, "learn_sigma": exploration_cfg.sde_learn}
    )
    noise = make_exploration(exploration_cfg.name, layout, act_dim, policy_cfg.init_std * action_scale, **sde)
    policy = Policy(head, noise)
    if neighbor_index is not None:
        policy.use_team_form(neighbor_index)
    return policy


def make_actor(policy: Policy) -> ProbabilisticActor:
    """``policy`` as TorchRL's stochastic actor: observations (and gSDE's episode noise) -> action and its
    log-probability under :class:`~algos.exploration.ExplorationNormal`; deterministic mode = the mean law."""
    in_keys = [OBS, NOISE] if policy.exploration.episodic else [OBS]
    keys = {name: ("agents", name) for name in ("loc", "scale", "noise", "white")}
    module = TensorDictModule(policy, in_keys=in_keys, out_keys=list(keys.values()))
    return ProbabilisticActor(
        module, in_keys=keys, out_keys=[ACTION], distribution_class=ExplorationNormal, return_log_prob=True
    )
