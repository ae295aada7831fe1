"""The PettingZoo ``ParallelEnv`` face of a batched core (``num_envs = 1``).

Agents ``robot_0 .. robot_{n-1}``; Gymnasium ``Box`` spaces (observations
unbounded float32, actions the actuator range); ``state()`` is the core's
centroid-relative state. Per agent, ``infos`` carries ``success``,
``collisions`` (this step), ``collided`` (so far) and ``error`` (its ``e_i``).
Termination (never, these tasks have no terminal states) and truncation
(``episode_length`` reached) are kept apart; after either, ``agents`` is empty
and ``step`` raises until the next ``reset``. Reset options other than
``displacement`` are ignored with a warning naming them (the batched core raises).
"""

from __future__ import annotations

import warnings

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from pz_envs.core import RESET_OPTIONS, BatchedMultiRobotEnv, brief, real_array


class MultiRobotParallelEnv(ParallelEnv):
    metadata = {"render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(self, core_cls: type[BatchedMultiRobotEnv], render_mode: str | None = None, **kwargs):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if kwargs.get("num_envs", 1) != 1:
            raise ValueError("the PettingZoo face runs one simulation; use pz_envs.make_batched for num_envs > 1")
        kwargs.pop("num_envs", None)
        self.core = core_cls(num_envs=1, **kwargs)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "name": self.core.name}
        self.possible_agents = [f"robot_{i}" for i in range(self.core.n_robots)]
        self.agents = []
        obs_space = spaces.Box(-np.inf, np.inf, (self.core.obs_dim,), np.float32)
        act_space = spaces.Box(self.core.action_low, self.core.action_high, dtype=np.float32)
        self.observation_spaces = {a: obs_space for a in self.possible_agents}
        self.action_spaces = {a: act_space for a in self.possible_agents}
        self.state_space = spaces.Box(-np.inf, np.inf, (self.core.state_dim,), np.float32)
        self._state = np.zeros(self.core.state_dim, dtype=np.float32)

    def observation_space(self, agent):
        return self.observation_spaces[agent]

    def action_space(self, agent):
        return self.action_spaces[agent]

    def reset(self, seed=None, options=None):
        if options:
            unknown = sorted(set(options) - set(RESET_OPTIONS))
            if unknown:  # PettingZoo's API test passes made-up options: warn, do not fail
                warnings.warn(f"reset option(s) {unknown} ignored; valid: {', '.join(RESET_OPTIONS)}", stacklevel=2)
                options = {k: v for k, v in options.items() if k in RESET_OPTIONS}
        obs, state = self.core.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        self._state = state[0]
        return self._per_agent(obs[0]), {a: {} for a in self.agents}

    def step(self, actions):
        if not self.agents:
            raise ValueError("the episode is over (no agents left): call reset() before step()")
        if not isinstance(actions, dict):
            raise ValueError(f"actions must be a dict {{agent: action}}, got {type(actions).__name__}")
        unknown = [a for a in actions if a not in self.agents]
        if unknown:
            raise ValueError(f"action for unknown agent {unknown[0]!r}; agents: {', '.join(self.agents)}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for agent {missing[0]}")
        rows = []
        for agent in self.possible_agents:
            try:
                a = real_array(actions[agent])
            except (TypeError, ValueError):
                raise ValueError(f"action of agent {agent} must be real numbers, got {brief(actions[agent])}") from None
            if a.shape != (self.core.act_dim,):
                raise ValueError(f"action of agent {agent} has shape {a.shape}, expected ({self.core.act_dim},)")
            rows.append(a)
        obs, state, reward, terminated, truncated, info = self.core.step(np.stack(rows)[None])
        self._state = state[0]
        agents = self.possible_agents
        observations = self._per_agent(obs[0])
        rewards = {a: float(reward[0, i]) for i, a in enumerate(agents)}
        terminations = {a: bool(terminated[0]) for a in agents}
        truncations = {a: bool(truncated[0]) for a in agents}
        infos = {
            a: {
                "success": bool(info["success"][0]),
                "collisions": int(info["collisions"][0]),
                "collided": bool(info["collided"][0]),
                "error": float(info["errors"][0, i]),
            }
            for i, a in enumerate(agents)
        }
        if terminated[0] or truncated[0]:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def state(self):
        return self._state.copy()

    def render(self):
        if self.render_mode is None:
            return None
        return self.core.render(0)

    def close(self):
        self.core.close()

    def _per_agent(self, obs):
        return {a: obs[i] for i, a in enumerate(self.possible_agents)}
