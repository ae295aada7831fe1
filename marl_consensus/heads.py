"""Policy heads: per-robot observation -> mean action, parameters shared by all robots.

Every head takes a flat observation ``[..., obs_dim]`` laid out by an
:class:`~marl_consensus.observation.ObservationLayout` and returns the mean
action ``[..., d]`` (a velocity for first-order tasks, a force for second-order
ones). Applied to ``[..., n, obs_dim]`` the same parameters serve every robot.

The consensus heads have a team form (:meth:`TeamForm.use_team_form`): given the
graph's neighbour table they read the whole team's observations ``[..., n,
obs_dim]`` and evaluate the potential (or the flow) once per robot, taking the
neighbours' terms from the team's instead of re-evaluating them from the
communicated ``y_j``: the same law (eq. 4), O(n) instead of O(n K) evaluations.
Training and batched evaluation use it; decentralised execution and the
exported controller keep the per-robot form.

* :class:`ICNNConsensusHead` - the paper's policy: eq. (8) or eq. (4) with an
  ICNN potential and a learned positive damping.
* :class:`NormflowConsensusHead` - Consensus Normflow (Yin et al., 2022), CNF-N:
  u_i = -J(x_i)^T K^2 sum_j L_ij phi(x_j) [- J^T D J xdot_i], on absolute positions.
* :class:`FCNNHead` - an MLP with two hidden ReLU layers on the observation.
* :class:`LinearConsensusHead` - P = k/2 |y|^2, the classic protocol (2).
* :class:`HuberConsensusHead` - P the Huber function: the linear law with a capped action (an oracle's law,
  not a registered policy).
* :class:`CentralFCNNHead` - the paper's FCNN baseline as its predecessor code has it: one MLP on the
  absolute team state mapping to every robot's action (centralised: not decentralisable).

Every head is a :class:`Head` whose class states what it can do (:attr:`Head.decentralisable`, ``exportable``,
``team_input``, ``flat_input``, ``absolute_positions``, ``trainable``); the trainer, the config's checks, decentralised
execution, export and the leaderboards read these, never a head's name. ``register_head(name, cls)`` adds a head
of one's own, which ``make_policy(name, layout, **kwargs)`` then builds like the built-in ones
(``examples/custom_head.py``).
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from marl_consensus.laws import local_consensus_force, local_consensus_velocity, team_consensus_force
from marl_consensus.normflow import RealNVP
from marl_consensus.observation import ObservationLayout
from marl_consensus.potentials import HuberPotential, ICNNPotential, QuadraticPotential, inverse_softplus


class Head(nn.Module):
    """A policy head: ``head(obs)`` maps observations ``[..., obs_dim]`` (``[..., n, obs_dim]``: every robot with the
    same parameters) to mean actions ``[..., d]``; built as ``cls(layout, **kwargs)``. A subclass states its
    capabilities by overriding these class attributes."""

    decentralisable: bool = True  # one copy runs on each robot's own observation (decentralised execution)
    exportable: bool = False  # marl_consensus.export writes it as the numpy controller (a consensus law)
    team_input: bool = False  # reads the whole team's observations [..., n, obs_dim]; built with n_agents=n
    flat_input: bool = False  # reads any flat observation vector: needs no ObservationLayout from the env
    absolute_positions: bool = False  # reads the robot's own absolute position (the layout's ``pos`` field)
    trainable: bool = True  # has parameters to learn (False: its runs stand for every training budget)


class TeamForm:
    """Switch between the per-robot form (default) and the team form of a consensus head."""

    neighbor_index: torch.Tensor | None = None

    def use_team_form(self, index) -> None:
        """Read ``[..., n, obs_dim]`` team observations with neighbour table ``index`` [n, K]
        (:meth:`marl_consensus.Graph.neighbor_table`); ``None`` returns to the per-robot form."""
        self.neighbor_index = None if index is None else torch.as_tensor(np.asarray(index), dtype=torch.long)
        if self.neighbor_index is not None and self.neighbor_index.shape[1] != self.layout.max_degree:
            raise ValueError(
                f"neighbour table has {self.neighbor_index.shape[1]} slots, "
                f"layout max_degree is {self.layout.max_degree}"
            )

    def _team_index(self, obs: torch.Tensor) -> torch.Tensor | None:
        index = self.neighbor_index
        if index is None:
            return None
        if obs.dim() < 2 or obs.shape[-2] != index.shape[0]:
            raise ValueError(f"team form expects observations [..., {index.shape[0]}, obs_dim], got {tuple(obs.shape)}")
        if index.device != obs.device:  # not a buffer (the graph is not a parameter): follow the inputs
            self.neighbor_index = index = index.to(obs.device)
        return index


class _ConsensusHead(TeamForm, Head):
    """A head whose mean action is a consensus law over a potential."""

    exportable = True

    def __init__(self, layout: ObservationLayout, potential: nn.Module, damping: float, learn_damping: bool):
        super().__init__()
        if damping <= 0:
            raise ValueError(f"damping must be > 0, got {damping}")
        self.layout = layout
        self.potential = potential
        raw = torch.full((layout.dim,), inverse_softplus(damping))
        if learn_damping:
            self.damping_raw = nn.Parameter(raw)
        else:
            self.register_buffer("damping_raw", raw)

    @property
    def damping(self) -> torch.Tensor:
        """Positive diagonal damping D_i = softplus(raw) (eq. 4)."""
        return F.softplus(self.damping_raw)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        o = self.layout.split(obs)
        if not self.layout.second_order:
            return local_consensus_velocity(self.potential, o["rel"], o["mask"])
        index = self._team_index(obs)
        if index is not None:
            return team_consensus_force(self.potential, o["rel"], o["mask"], o["vel"], index, self.damping)
        return local_consensus_force(self.potential, o["rel"], o["mask"], o["vel"], o["nbr_aggregate"], self.damping)


class ICNNConsensusHead(_ConsensusHead):
    """Consensus ICNN: u = -grad P(y_i) or eq. (4), P an :class:`ICNNPotential`.

    Our two additions to the paper's policy are switches, so that each can be ablated: ``learn_quadratic`` (the
    full learned quadratic term A = mu I + F F^T instead of a fixed ``gain * I``) and ``learn_damping`` (a
    learned positive diagonal D of eq. 4 instead of a fixed ``damping * I``). Every other keyword is the
    potential's (:class:`ICNNPotential`: ``hidden_sizes``, ``activation``, ``strong_convexity``, ``gain``, ``beta``,
    ``learn_quadratic``), with its defaults.

    ``strong_convexity_ratio`` states the floor relative to the quadratic term's initial gain instead,
    mu = ratio * ``gain``: a task whose gain follows from its graph (``pz_envs.horizon``; k from 0.016 to 4 on the
    scalable tasks) keeps the same share of its law in the floor on every graph, where an absolute floor can exceed
    the law it should only bound from below."""

    def __init__(
        self,
        layout: ObservationLayout,
        damping: float = 1.0,
        learn_damping: bool = True,
        strong_convexity_ratio: float | None = None,
        **potential,
    ):
        if strong_convexity_ratio is not None:
            if "strong_convexity" in potential:
                raise ValueError("set one of strong_convexity (absolute) and strong_convexity_ratio (x gain), not both")
            if not 0 < strong_convexity_ratio < 1:
                raise ValueError(f"strong_convexity_ratio must be in (0, 1), got {strong_convexity_ratio}")
            gain = potential.get("gain", inspect.signature(ICNNPotential).parameters["gain"].default)
            potential["strong_convexity"] = strong_convexity_ratio * gain
        super().__init__(layout, ICNNPotential(layout.dim, **potential), damping, learn_damping=learn_damping)


class LinearConsensusHead(_ConsensusHead):
    """Linear consensus (2): P = 1/2 y^T A y (A = k I by default), fixed gain and damping, nothing learned."""

    trainable = False

    def __init__(self, layout: ObservationLayout, gain: float = 1.0, damping: float = 1.0):
        super().__init__(layout, QuadraticPotential(layout.dim, gain), damping, learn_damping=False)


class HuberConsensusHead(_ConsensusHead):
    """Eq. (8) or (4) with the Huber potential (:class:`HuberPotential`): the linear law with its action's norm
    capped at ``gain * radius``. A fixed hand-designed law (an in-class oracle of ``benchmarks/certify.py``),
    not a registered policy: nothing is learned and the exported controller has no form for it."""

    trainable = False
    exportable = False

    def __init__(self, layout: ObservationLayout, gain: float = 1.0, radius: float = 1.0, damping: float = 1.0):
        super().__init__(layout, HuberPotential(layout.dim, gain, radius), damping, learn_damping=False)


class NormflowConsensusHead(TeamForm, Head):
    """Consensus Normflow (CNF-N) on absolute positions x^_i (Yin et al., 2022).

    u_i = -J(x_i)^T K sum_{j} L_ij phi(x_j)  [- J(x_i)^T D J(x_i) xdot_i],
    where sum_j L_ij phi(x_j) = sum_{j in N_i} (phi(x_i) - phi(x_j)) and
    x_j = x_i + rel_j. Not translation invariant: phi sees absolute positions.

    As published, the latent gain K = ``gain`` and the damping D = ``damping`` are fixed scalars. The extras our
    ICNN head has can be given to it too, so that their effect is attributed: ``learn_gain`` (K = 0.1 k I + F F^T,
    a learned positive-definite matrix starting at ``gain * I``) and ``learn_damping`` (a learned positive
    diagonal D starting at ``damping``). The flow reads ``(x^ - input_centre) / input_scale``: the length unit
    and origin in which phi sees positions (metres at the world origin by default; the paper does not say), a
    setting of this baseline's own. K and D stay in metric units: with s = ``input_scale``,
    u_i = -J_phi^T (K s sum_j (z_i - z_j) + D J_phi xdot_i), which at phi = identity is the same linear law
    whatever the unit, so the unit changes only what the flow can bend, not the starting gain.
    """

    absolute_positions = True

    def __init__(
        self,
        layout: ObservationLayout,
        n_flows: int = 1,
        hidden: int = 16,
        gain: float = 1.0,
        damping: float = 1.0,
        max_log_scale: float | None = 3.0,
        activation: str = "selu",
        learn_gain: bool = False,
        learn_damping: bool = False,
        input_scale: float = 1.0,
        input_centre: Sequence[float] | None = None,
    ):
        super().__init__()
        if not layout.absolute:
            raise ValueError("the normflow policy needs absolute positions: build the env with absolute_positions=True")
        if gain <= 0 or damping <= 0 or input_scale <= 0:
            raise ValueError(f"gain, damping and input_scale must be > 0, got {gain}, {damping}, {input_scale}")
        centre = torch.zeros(layout.dim) if input_centre is None else torch.as_tensor(input_centre, dtype=torch.float32)
        if centre.shape != (layout.dim,):
            raise ValueError(f"input_centre must have {layout.dim} entries, got {list(centre.shape)}")
        self.layout = layout
        self.phi = RealNVP(layout.dim, n_flows, hidden, max_log_scale, activation)
        self.gain = gain
        self.damping = damping
        self.input_scale = float(input_scale)
        self.register_buffer("input_centre", centre, persistent=False)  # a setting, rebuilt from the config
        self.rescaled = input_centre is not None or input_scale != 1.0
        if learn_gain:
            self.gain_floor = 0.1 * gain
            self.gain_factor = nn.Parameter(np.sqrt(gain - self.gain_floor) * torch.eye(layout.dim))
        if learn_damping:
            self.damping_raw = nn.Parameter(torch.full((layout.dim,), inverse_softplus(damping)))

    def latent_gain(self) -> torch.Tensor | float:
        """K: the fixed scalar, or the learned matrix 0.1 k I + F F^T."""
        if not hasattr(self, "gain_factor"):
            return self.gain
        eye = torch.eye(self.layout.dim, dtype=self.gain_factor.dtype, device=self.gain_factor.device)
        return self.gain_floor * eye + self.gain_factor @ self.gain_factor.T

    def latent_damping(self) -> torch.Tensor | float:
        """D: the fixed scalar, or the learned positive diagonal softplus(raw)."""
        return F.softplus(self.damping_raw) if hasattr(self, "damping_raw") else self.damping

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        o = self.layout.split(obs)
        pos, rel, mask = o["pos"], o["rel"], o["mask"].unsqueeze(-1)
        if self.rescaled:
            pos, rel = (pos - self.input_centre.to(pos)) / self.input_scale, rel / self.input_scale
        z_i, jac = self.phi.jacobian(pos)
        index = self._team_index(obs)
        # team form: phi(x^_j) is robot j's own z_j; per robot: phi(x^_i + rel_j), one flow per neighbour
        z_j = self.phi(pos.unsqueeze(-2) + rel) if index is None else z_i[..., index, :]
        error = ((z_i.unsqueeze(-2) - z_j) * mask).sum(-2)
        if self.rescaled:  # latent errors back in metres: at phi = identity the law is K's linear law in any unit
            error = error * self.input_scale
        gain = self.latent_gain()
        latent_error = error @ gain if isinstance(gain, torch.Tensor) else gain * error
        if self.layout.second_order:
            latent_vel = (jac @ o["vel"].unsqueeze(-1)).squeeze(-1)
            latent_error = latent_error + self.latent_damping() * latent_vel
        return -(jac.transpose(-1, -2) @ latent_error.unsqueeze(-1)).squeeze(-1)


class FCNNHead(Head):
    """MLP with two hidden ReLU layers on the flat observation (paper, section 4.1)."""

    flat_input = True

    def __init__(self, layout: ObservationLayout, hidden_sizes: Sequence[int] = (64, 64)):
        super().__init__()
        if len(hidden_sizes) != 2 or min(hidden_sizes) < 1:
            raise ValueError(f"the FCNN baseline has two hidden layers of >= 1 units, got hidden_sizes={hidden_sizes}")
        self.layout = layout
        h1, h2 = hidden_sizes
        self.net = nn.Sequential(
            nn.Linear(layout.size, h1), nn.ReLU(), nn.Linear(h1, h2), nn.ReLU(), nn.Linear(h2, layout.dim)
        )

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)


class CentralFCNNHead(Head):
    """The paper's "Standard FCNN" as in its predecessor code: ONE network on the absolute team state.

    Reads every robot's absolute position x^_i (and velocity, second order) from the team's observations
    ``[..., n, obs_dim]``, concatenates them and maps them through two hidden ReLU layers to every robot's
    action ``[..., n, d]``. Centralised: it cannot run on one robot's information.
    """

    decentralisable = False
    team_input = True
    absolute_positions = True

    def __init__(self, layout: ObservationLayout, n_agents: int, hidden_sizes: Sequence[int] = (64, 64)):
        super().__init__()
        if not layout.absolute:
            raise ValueError("the central FCNN reads absolute positions: build the env with absolute_positions=True")
        if len(hidden_sizes) != 2 or min(hidden_sizes) < 1:
            raise ValueError(f"the FCNN baseline has two hidden layers of >= 1 units, got hidden_sizes={hidden_sizes}")
        self.layout, self.n_agents = layout, int(n_agents)
        per_robot = layout.dim * (2 if layout.second_order else 1)
        h1, h2 = hidden_sizes
        self.net = nn.Sequential(
            nn.Linear(self.n_agents * per_robot, h1),
            nn.ReLU(),
            nn.Linear(h1, h2),
            nn.ReLU(),
            nn.Linear(h2, self.n_agents * layout.dim),
        )

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        if obs.dim() < 2 or obs.shape[-2] != self.n_agents:
            raise ValueError(
                f"the central FCNN reads the team's observations [..., {self.n_agents}, obs_dim], "
                f"got {tuple(obs.shape)}"
            )
        o = self.layout.split(obs)
        team = [o["pos"], o["vel"]] if self.layout.second_order else [o["pos"]]
        state = torch.cat(team, dim=-1).flatten(-2)  # [..., n * per_robot]
        return self.net(state).unflatten(-1, (self.n_agents, self.layout.dim))


HEADS: dict[str, type[Head]] = {
    "icnn": ICNNConsensusHead,
    "normflow": NormflowConsensusHead,
    "fcnn": FCNNHead,
    "linear": LinearConsensusHead,
    "central_fcnn": CentralFCNNHead,
}


def register_head(name: str, cls: type[Head]) -> None:
    """Make ``make_policy(name, layout, **kwargs)`` build ``cls(layout, **kwargs)``: a head of one's own, a
    :class:`Head` subclass whose class attributes state its capabilities. The same class registered again (a module
    imported twice, or reloaded) takes its place; another class under a taken name is refused."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(
            f"a head's name is a plain identifier (it names run folders and leaderboard rows), got {name!r}"
        )
    if not (isinstance(cls, type) and issubclass(cls, Head)):
        raise ValueError(f"head '{name}' must be a subclass of marl_consensus.Head, got {cls!r}")
    taken = HEADS.get(name, cls)
    if (taken.__module__, taken.__qualname__) != (cls.__module__, cls.__qualname__):  # a reload is the same head
        raise ValueError(f"head '{name}' is already registered ({taken.__name__}); pick another name")
    HEADS[name] = cls


def head_class(name: str) -> type[Head]:
    """The class of head ``name`` (its capabilities are class attributes), or a ``ValueError`` naming the heads."""
    if name not in HEADS:
        raise ValueError(f"unknown policy '{name}'; valid: {', '.join(HEADS)}")
    return HEADS[name]


def make_policy(name: str, layout: ObservationLayout, **kwargs) -> Head:
    """Mean-action head by name (:data:`HEADS`: 'icnn', 'normflow', 'fcnn', 'linear', 'central_fcnn', and those
    :func:`register_head` added)."""
    cls = head_class(name)
    try:
        return cls(layout, **kwargs)
    except TypeError as err:
        raise ValueError(f"bad arguments for policy '{name}': {err}") from None


__all__ = [
    "HEADS",
    "Head",
    "TeamForm",
    "ICNNConsensusHead",
    "NormflowConsensusHead",
    "FCNNHead",
    "LinearConsensusHead",
    "HuberConsensusHead",
    "CentralFCNNHead",
    "register_head",
    "head_class",
    "make_policy",
]
