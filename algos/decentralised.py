"""Decentralised execution: one controller per robot, fed by its own sensing and its neighbours' messages.

Robot i senses the relative positions x^_j - x^_i of the neighbours it can see
now, its own velocity (and, for the absolute-position baselines, its own
position); it computes its aggregate y_i, broadcasts it on the
:class:`~algos.channel.Channel`, and builds its observation from what it sensed
and what it holds of its neighbours' y_j - the layout of
:mod:`marl_consensus.observation`. Its controller (a copy of the trained mean
policy's mean law, :meth:`algos.policy.Policy.act`, or the exported numpy controller's ``act``) maps that
observation to its action.

With an ideal channel the observations equal the batched core's and the
actions equal the centralised policy's (``tests/test_decentralised.py``).
"""

from __future__ import annotations

import copy

import numpy as np

from algos.channel import Channel, ChannelModel
from algos.policy import Policy
from marl_consensus.observation import own_aggregate
from pz_envs.rollout import Episode, rollout


class RobotController:
    """Robot i's own controller instance: observation -> action, from local information only."""

    def __init__(self, i: int, policy, layout, neighbours: np.ndarray, offset_i: np.ndarray, offsets_nbr: np.ndarray):
        self.i = i
        self.policy = policy
        self.layout = layout
        self.neighbours = neighbours  # padded indices [K]
        self.offset_i, self.offsets_nbr = offset_i, offsets_nbr

    def sense(self, x: np.ndarray, active: np.ndarray) -> np.ndarray:
        """rel [E, K, d] = x^_j - x^_i of the neighbours seen now (``active`` [E, K]), zero elsewhere."""
        rel = (x[:, self.neighbours] - self.offsets_nbr) - (x[:, self.i] - self.offset_i)[:, None]
        return rel * active[..., None]

    def observation(self, rel, active, xdot_i, x_i, nbr_aggregate) -> np.ndarray:
        fields = {"rel": rel, "mask": active.astype(np.float64)}
        if self.layout.second_order:
            fields["vel"] = xdot_i
            fields["nbr_aggregate"] = nbr_aggregate
        if self.layout.absolute:
            fields["pos"] = x_i - self.offset_i
        return self.layout.pack(**fields)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.policy.act(obs)


class DecentralisedTeam:
    """n :class:`RobotController` instances and the channel between them, over a batched core."""

    def __init__(self, core, policy, channel: ChannelModel, seed: int = 0):
        """``policy``: a :class:`~algos.policy.Policy` (each robot runs its own per-robot copy of the mean
        law) or an exported controller (``act(obs) -> action`` in numpy)."""
        if isinstance(policy, Policy) and not policy.decentralisable:
            raise ValueError(
                f"{type(policy.mean_head).__name__} is centralised (one network on the whole team): "
                f"it cannot run one copy per robot"
            )
        index, mask = core.graph.neighbor_table()
        self.core = core
        self.channel = Channel(channel, index, mask, core.num_envs, core.dim, seed)
        offsets = np.asarray(core.offsets, dtype=np.float64)
        self.robots = [
            RobotController(
                i,
                policy.per_robot() if isinstance(policy, Policy) else copy.deepcopy(policy),
                core.layout,
                index[i],
                offsets[i],
                offsets[index[i]],
            )
            for i in range(core.n_robots)
        ]

    def act(self) -> tuple[np.ndarray, np.ndarray]:
        """(actions [E, n, d], observations [E, n, obs_dim]) from the core's current physical state."""
        x, xdot = self.core.positions(), self.core.velocities()
        active = self.channel.topology()
        rel = [r.sense(x, active[:, r.i]) for r in self.robots]
        y = np.stack([own_aggregate(s) for s in rel], axis=1)  # each robot's own aggregate y_i
        held = self.channel.transmit(y) if self.core.layout.second_order else None
        obs = np.stack(
            [
                r.observation(rel[r.i], active[:, r.i], xdot[:, r.i], x[:, r.i], None if held is None else held[:, r.i])
                for r in self.robots
            ],
            axis=1,
        )
        actions = np.stack([r.act(obs[:, r.i]) for r in self.robots], axis=1)
        return actions, obs

    def run_episode(self, seed: int, displacement=None, tol: float = 0.01, record: bool = False) -> Episode:
        """One episode of every simulation, each robot acting on its own (:func:`pz_envs.rollout.rollout`);
        ``converged``: the first step after which every error stays below ``tol``."""
        self.channel.reset()
        options = None if displacement is None else {"displacement": displacement}
        return rollout(self.core, lambda _: self.act()[0], seed, options, tol=tol, record=record)
