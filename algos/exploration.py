"""Exploration noise of the policy: white (per step) or gSDE on the consensus error (per episode).

``white``: a_i = mu(o_i) + s * eps_t, eps_t ~ N(0, I) drawn every step, s learned and state-independent.

``gsde``: generalised state-dependent exploration (Raffin et al., 2022, "Smooth exploration for robotic
reinforcement learning") with the consensus error y_i = sum_{j in N_i} (x^_i - x^_j) of eq. (8) as its
feature:

    a_i = mu(o_i) + (Sigma o E) y_i + s * eps_t,   E ~ N(0, I)^{d x d} drawn once per episode,

one E per simulation, shared by its robots (one perturbation of the one shared law). Over an episode the
noise is a random change of the law's gain matrix, -grad P(y) -> -grad P(y) + (Sigma o E) y: still a
function of relative positions only, and zero at consensus. Per step, given o_i, the action is Gaussian,
a_i ~ N(mu, s^2 + sum_j Sigma_kj^2 y_j^2) per component, which is the likelihood PPO uses (as in gSDE).
White per-step noise is low-passed by the robots' inertia and averaged away in the policy gradient
(``benchmarks/TRAINING.md``, round 3); a per-episode gain perturbation moves the return coherently.

Both noises give ``(scale, noise, white)`` around the mean ``loc``: the action is
:func:`sample_action` ``= loc + noise + white * eps`` (white noise: ``noise = 0``, ``white = scale``), its
likelihood N(loc, scale) (:class:`ExplorationNormal`). E lives in the env's tensordict under
``"gsde_noise"``, drawn at every reset by a TorchRL :class:`~torchrl.envs.transforms.TensorDictPrimer`
(:func:`noise_transform`; TorchRL's own ``gSDENoise`` primer uses a private key, which collectors drop from
the batch that the PPO loss reads). Heads without a consensus layout (a third-party env's flat observation)
use the observation itself as the feature.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torchrl.data import Composite, Unbounded
from torchrl.envs.transforms import TensorDictPrimer
from torchrl.modules import IndependentNormal

from marl_consensus import ObservationLayout
from marl_consensus.laws import local_aggregate

NOISE = "gsde_noise"


def sample_action(
    loc: torch.Tensor, noise: torch.Tensor, white: torch.Tensor, generator: torch.Generator | None = None
) -> torch.Tensor:
    """a = loc + noise + white * eps, eps ~ N(0, I): the one sampling rule of training and evaluation."""
    eps = torch.randn(loc.shape, dtype=loc.dtype, device=loc.device, generator=generator)
    return loc + noise + white * eps


class ExplorationNormal(IndependentNormal):
    """N(loc, scale) whose samples are :func:`sample_action` ``(loc, noise, white)``: ``noise`` (gSDE's
    per-episode part) and ``white`` together have the per-step variance ``scale**2``; log_prob, entropy and
    mode are N(loc, scale)'s."""

    def __init__(self, loc, scale, noise, white, **kwargs):
        super().__init__(loc, scale, tanh_loc=False, **kwargs)
        self.noise, self.white = noise, white

    def sample(self, sample_shape=()):
        with torch.no_grad():
            return self.rsample(sample_shape)

    def rsample(self, sample_shape=()):
        loc = self.base_dist.loc
        return sample_action(loc.expand(torch.Size(sample_shape) + loc.shape), self.noise, self.white)


def feature_dim(layout) -> int:
    """Size of the gSDE feature: y_i (``layout.dim``) for a consensus layout, else the flat observation."""
    return layout.dim if isinstance(layout, ObservationLayout) else layout.size


class WhiteNoise(nn.Module):
    """``white``: a learned state-independent std s = exp(log_std), fresh noise every step, starting at ``white_std``
    (in action units; a config's ``policy.init_std`` is a fraction of the action half-range)."""

    episodic = False  # no per-episode draw

    def __init__(self, act_dim: int, white_std: float):
        super().__init__()
        if white_std <= 0:
            raise ValueError(f"white_std must be > 0, got {white_std}")
        self.log_std = nn.Parameter(torch.full((act_dim,), math.log(white_std)))

    def forward(self, obs: torch.Tensor, loc: torch.Tensor, episode_noise: torch.Tensor | None = None):
        """(scale, noise, white) around ``loc``."""
        white = self.log_std.exp().expand_as(loc)
        return white, torch.zeros_like(loc), white

    def draw(self, num_envs: int, generator: torch.Generator | None = None) -> None:
        return None

    def stats(self) -> dict[str, float]:
        return {"policy/std": self.log_std.exp().mean().item()}


class ConsensusSDE(WhiteNoise):
    """``gsde``: the per-episode gain perturbation (Sigma o E) y_i plus the white term (module docstring); Sigma's
    entries start at ``sigma_std`` (in action units per unit of y; a config's ``exploration.sde_std`` is a fraction of
    the task gain k)."""

    episodic = True  # E is drawn once per episode and simulation

    def __init__(self, layout, act_dim: int, white_std: float, sigma_std: float, learn_sigma: bool):
        super().__init__(act_dim, white_std)
        if sigma_std <= 0:
            raise ValueError(f"sigma_std must be > 0, got {sigma_std}")
        self.layout = layout
        self.feature_dim = feature_dim(layout)
        log_sigma = torch.full((act_dim, self.feature_dim), math.log(sigma_std))
        if learn_sigma:
            self.log_sigma = nn.Parameter(log_sigma)
        else:  # a fixed exploration scale: PPO cannot shrink the perturbation that carries the gradient
            self.register_buffer("log_sigma", log_sigma)

    def features(self, obs: torch.Tensor) -> torch.Tensor:
        """y_i (eq. 8) from the neighbour observations, or the flat observation."""
        if not isinstance(self.layout, ObservationLayout):
            return obs
        o = self.layout.split(obs)
        return local_aggregate(o["rel"], o["mask"])

    def forward(self, obs: torch.Tensor, loc: torch.Tensor, episode_noise: torch.Tensor | None = None):
        if episode_noise is None:
            raise ValueError("gSDE exploration needs the episode's noise E (draw it with Policy.draw_episode_noise)")
        y = self.features(obs)  # [..., n, F]
        sigma, white = self.log_sigma.exp(), self.log_std.exp()
        eps = episode_noise
        if eps.dim() == y.dim():  # [..., A, F] of the simulation -> shared by its robots
            eps = eps.unsqueeze(-3)
        noise = ((sigma * eps) @ y.unsqueeze(-1)).squeeze(-1)
        scale = (white**2 + (sigma**2 * y.unsqueeze(-2) ** 2).sum(-1)).sqrt()
        return scale, noise, white.expand_as(loc)

    def draw(self, num_envs: int, generator: torch.Generator | None = None) -> torch.Tensor:
        """One E ~ N(0, I)^{act_dim x F} per simulation ``[num_envs, act_dim, F]``."""
        return torch.randn((num_envs, *self.log_sigma.shape), generator=generator, dtype=self.log_sigma.dtype)

    def stats(self) -> dict[str, float]:
        return {**super().stats(), "policy/sde_sigma": self.log_sigma.exp().mean().item()}


EXPLORATIONS = {"white": WhiteNoise, "gsde": ConsensusSDE}  # the registry: config name -> noise model


def make_exploration(
    name: str, layout, act_dim: int, white_std: float, sigma_std: float | None = None, learn_sigma: bool | None = None
) -> WhiteNoise:
    """The noise model ``name`` (``white`` or ``gsde``; ``sigma_std`` and ``learn_sigma`` are gSDE's); stds in action
    units (:func:`algos.policy.build_policy` scales a config's to them)."""
    if name not in EXPLORATIONS:
        raise ValueError(f"unknown exploration '{name}'; valid: {', '.join(EXPLORATIONS)}")
    if name == "white":
        return WhiteNoise(act_dim, white_std)
    return ConsensusSDE(layout, act_dim, white_std, sigma_std, learn_sigma)


def noise_transform(act_dim: int, feature_dim: int) -> TensorDictPrimer:
    """TorchRL primer drawing one E ~ N(0, I)^{act_dim x feature_dim} per simulation at every reset."""
    return TensorDictPrimer(
        Composite({NOISE: Unbounded(shape=(act_dim, feature_dim))}), random=True, expand_specs=True, reset_key="_reset"
    )  # the simulation's reset (PettingZoo adds a group one)
