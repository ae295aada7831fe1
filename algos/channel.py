"""The communication channel between neighbouring robots.

Robot j broadcasts its aggregate y_j = sum_{l in N_j}(x^_j - x^_l) every control
step; what robot i receives is shaped by three effects:

* ``delay`` - a message sent at step t arrives at step t + delay;
* ``drop``  - each message on each directed edge is lost with this probability;
* ``switch_prob`` - time-varying topology: every ``switch_every`` steps each
  edge of the graph is independently switched off with probability
  ``switch_prob`` (on otherwise) until the next switch. An edge that is off
  carries no messages and its two robots do not sense each other.

A receiver keeps the last message that arrived on each edge (zero-order hold);
before the first arrival it holds zeros. Everything is seeded.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ChannelModel:
    delay: int = 0
    drop: float = 0.0
    switch_prob: float = 0.0
    switch_every: int = 10

    def __post_init__(self):
        if int(self.delay) != self.delay or self.delay < 0:
            raise ValueError(f"delay must be a non-negative integer number of steps, got {self.delay}")
        if not 0.0 <= self.drop < 1.0:
            raise ValueError(f"drop must be a probability in [0, 1), got {self.drop}")
        if not 0.0 <= self.switch_prob < 1.0:
            raise ValueError(f"switch_prob must be a probability in [0, 1), got {self.switch_prob}")
        if self.switch_every < 1:
            raise ValueError(f"switch_every must be >= 1, got {self.switch_every}")


class Channel:
    """Messages on the directed edges (i <- index[i, k]) of a padded neighbour table, over E envs.

    ``index``/``mask`` [n, K] come from :meth:`marl_consensus.Graph.neighbor_table`.
    """

    def __init__(self, model: ChannelModel, index: np.ndarray, mask: np.ndarray, num_envs: int, dim: int, seed: int):
        self.model = model
        self.index, self.mask = index, mask
        self.num_envs, self.dim = num_envs, dim
        self.rng = np.random.default_rng(seed)
        n = index.shape[0]
        # an undirected edge {i, j} switches as one: a symmetric draw per env, read through the table
        self._edge_slot = np.minimum(np.arange(n)[:, None], index) * n + np.maximum(np.arange(n)[:, None], index)
        self.reset()

    def reset(self):
        e, (n, k) = self.num_envs, self.index.shape
        self.held = np.zeros((e, n, k, self.dim))
        self.in_flight = deque()
        self.t = 0
        self.active = np.broadcast_to(self.mask, (e, n, k)).copy()

    def topology(self) -> np.ndarray:
        """Active edges [E, n, K] at the current step (resampled every ``switch_every`` steps)."""
        m = self.model
        if m.switch_prob > 0 and self.t % m.switch_every == 0:
            n = self.index.shape[0]
            off = self.rng.random((self.num_envs, n * n)) < m.switch_prob
            self.active = self.mask & ~off[:, self._edge_slot]
        return self.active

    def transmit(self, aggregates: np.ndarray) -> np.ndarray:
        """Send every robot's y [E, n, d]; return what each robot holds of its neighbours' [E, n, K, d]."""
        sent = aggregates[:, self.index]  # [E, n, K, d]: what j = index[i, k] sends to i
        delivered = self.active.copy()
        if self.model.drop > 0:
            delivered &= self.rng.random(delivered.shape) >= self.model.drop
        self.in_flight.append((sent, delivered))
        if len(self.in_flight) > self.model.delay:
            arrived, ok = self.in_flight.popleft()
            self.held = np.where(ok[..., None], arrived, self.held)
        self.t += 1
        return self.held * self.active[..., None]
