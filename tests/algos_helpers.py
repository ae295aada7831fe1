"""Shared helpers of the algos tests: a tiny config on a real task, for training or a sweep job."""

from __future__ import annotations

from hydra import compose, initialize_config_dir

from algos.bench.settings import SWEEP, register_sweep_schema
from algos.config import CONF_DIR

register_sweep_schema()

TINY = [
    "task=formation",
    "task.episode_length=25",
    "n_robots=3",
    "num_envs=4",
    "total_frames=300",
    "algo.epochs=2",
    "algo.minibatch_size=50",
    "checkpoint_every_frames=100",
    "wandb.mode=disabled",
    "progress=false",
]


def tiny_config(run_dir, *overrides, config_name="config"):
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return compose(config_name, overrides=[*TINY, f"run_dir={run_dir}", *overrides])


def sweep_config(run_dir, *overrides):
    """A tiny sweep job's config: the training keys and the sweep's own (store, transfer)."""
    return tiny_config(run_dir, *overrides, config_name=SWEEP)


class ToyParallelEnv:
    """A third-party style PettingZoo ParallelEnv without neighbour observations: each agent drives x to 0."""

    def __new__(cls, n_agents: int = 2):
        import numpy as np
        from gymnasium import spaces
        from pettingzoo import ParallelEnv

        class Toy(ParallelEnv):
            metadata = {"name": "toy"}

            def __init__(self):
                self.possible_agents = [f"agent_{i}" for i in range(n_agents)]
                self.agents = []
                self._x = np.zeros((n_agents, 2), dtype=np.float32)
                self._rng = np.random.default_rng(0)

            def observation_space(self, agent):
                return spaces.Box(-np.inf, np.inf, (2,), np.float32)

            def action_space(self, agent):
                return spaces.Box(-1.0, 1.0, (2,), np.float32)

            def reset(self, seed=None, options=None):
                if seed is not None:
                    self._rng = np.random.default_rng(seed)
                self.agents = list(self.possible_agents)
                self._x = self._rng.uniform(-1, 1, (n_agents, 2)).astype(np.float32)
                self._t = 0
                return {a: self._x[i].copy() for i, a in enumerate(self.agents)}, {a: {} for a in self.agents}

            def step(self, actions):
                for i, a in enumerate(self.possible_agents):
                    self._x[i] += 0.1 * np.clip(actions[a], -1, 1)
                self._t += 1
                obs = {a: self._x[i].copy() for i, a in enumerate(self.possible_agents)}
                rew = {a: float(-np.linalg.norm(self._x[i])) for i, a in enumerate(self.possible_agents)}
                trunc = {a: self._t >= 10 for a in self.possible_agents}
                term = {a: False for a in self.possible_agents}
                if self._t >= 10:
                    self.agents = []
                return obs, rew, term, trunc, {a: {} for a in self.possible_agents}

        return Toy()


def simple_spread(**kwargs):
    """mpe2's simple_spread_v4 with continuous actions (a third-party PettingZoo ParallelEnv, Box(0, 1) actions)."""
    from mpe2 import simple_spread_v4

    return simple_spread_v4.parallel_env(**{"continuous_actions": True, **kwargs})
