"""The native TorchRL face of a batched core: one ``EnvBase`` over all ``num_envs`` simulations.

``batch_size=[num_envs]`` and one agent group ``"agents"`` with a leading agent
dim. Keys (``E`` = num_envs, ``n`` = robots):

=================================  ================  =====================================
``("agents", "observation")``      [E, n, obs_dim]   per-robot observation (decentralised)
``("agents", "action")``           [E, n, act_dim]   clipped by the core to its range
``("agents", "reward")``           [E, n, 1]         the core's reward
``"state"``                        [E, state_dim]    global state for a centralised critic
``"done"/"terminated"/"truncated"`` [E, 1]           team flags
``"success"``                      [E, 1]            the core's success now (read at done)
``"collisions"``                   [E, 1]            collisions so far in the episode
=================================  ================  =====================================

The core's named reward terms are averaged in the env (:meth:`BatchedCoreEnv.reward_term_means`),
not carried per step. Done envs are reset through ``_reset`` with a ``"_reset"`` mask (TorchRL's
partial reset) calling ``core.reset(ids)``. A full reset draws the core's seed
from :meth:`seed_next_reset` when one was scheduled, which is how the trainer
makes every iteration's episodes reproducible across a resume.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase


class BatchedCoreEnv(EnvBase):
    """TorchRL ``EnvBase`` over a :class:`pz_envs.BatchedMultiRobotEnv`-like core."""

    batch_locked = True

    def __init__(self, core):
        super().__init__(batch_size=torch.Size([core.num_envs]), device="cpu")
        self.core = core
        self.layout = core.layout
        self.n_agents = core.n_robots
        self._next_seed = None
        self._collisions = np.zeros(core.num_envs, dtype=np.float64)
        e, n = core.num_envs, core.n_robots
        self._term_sums: dict[str, float] = {}  # the reward's named terms summed over the steps since last read
        self._term_steps = 0
        self.observation_spec = Composite(
            agents=Composite(observation=Unbounded((e, n, core.obs_dim), dtype=torch.float32), shape=(e, n)),
            state=Unbounded((e, core.state_dim), dtype=torch.float32),
            success=Categorical(2, (e, 1), dtype=torch.bool),
            collisions=Unbounded((e, 1), dtype=torch.float32),
            shape=(e,),
        )
        low = torch.as_tensor(core.action_low, dtype=torch.float32).expand(e, n, core.act_dim)
        high = torch.as_tensor(core.action_high, dtype=torch.float32).expand(e, n, core.act_dim)
        self.action_spec = Composite(
            agents=Composite(action=Bounded(low, high, (e, n, core.act_dim), dtype=torch.float32), shape=(e, n)),
            shape=(e,),
        )
        self.reward_spec = Composite(
            agents=Composite(reward=Unbounded((e, n, 1), dtype=torch.float32), shape=(e, n)), shape=(e,)
        )
        self.done_spec = Composite(
            done=Categorical(2, (e, 1), dtype=torch.bool),
            terminated=Categorical(2, (e, 1), dtype=torch.bool),
            truncated=Categorical(2, (e, 1), dtype=torch.bool),
            shape=(e,),
        )

    def seed_next_reset(self, seed: int) -> None:
        """Seed the core at the next full reset (all envs)."""
        self._next_seed = int(seed)

    def _set_seed(self, seed: int | None):
        self.core.reset(seed=seed)

    def reward_term_means(self) -> dict[str, float]:
        """Mean of each named reward term (per simulation and step) since the last call; the trainer logs them."""
        means = {name: total / max(self._term_steps, 1) for name, total in self._term_sums.items()}
        self._term_sums, self._term_steps = {}, 0
        return means

    def _observation(self, obs, state, success) -> dict:
        e = self.core.num_envs
        return {
            ("agents", "observation"): torch.from_numpy(obs),
            "state": torch.from_numpy(state),
            "success": torch.from_numpy(np.asarray(success, dtype=bool)).view(e, 1),
            "collisions": torch.from_numpy(self._collisions.astype(np.float32)).view(e, 1),
        }

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        e = self.core.num_envs
        mask = None if tensordict is None else tensordict.get("_reset", None)
        if mask is None or bool(mask.all()):
            ids, seed = None, self._next_seed
            self._next_seed = None
            self._collisions[:] = 0.0
            success = np.zeros(e, dtype=bool)
        else:
            ids, seed = np.flatnonzero(mask.view(e).numpy()), None
            self._collisions[ids] = 0.0
            success = tensordict.get("success").view(e).numpy().copy()
            success[ids] = False
        obs, state = self.core.reset(ids=ids, seed=seed)
        out = self._observation(obs, state, success)
        false = torch.zeros((e, 1), dtype=torch.bool)
        out.update(done=false, terminated=false.clone(), truncated=false.clone())
        return self._td(out)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        e = self.core.num_envs
        action = tensordict.get(("agents", "action")).numpy()
        obs, state, reward, terminated, truncated, info = self.core.step(action)
        self._collisions += np.asarray(info["collisions"], dtype=np.float64).reshape(e, -1).sum(axis=1)
        for name, value in info["reward_terms"].items():
            self._term_sums[name] = self._term_sums.get(name, 0.0) + float(np.mean(value))
        self._term_steps += 1
        out = self._observation(obs, state, info["success"])
        term = torch.from_numpy(np.asarray(terminated, dtype=bool)).view(e, 1)
        trunc = torch.from_numpy(np.asarray(truncated, dtype=bool)).view(e, 1)
        out.update(
            {
                ("agents", "reward"): torch.from_numpy(reward).unsqueeze(-1),
                "done": term | trunc,
                "terminated": term,
                "truncated": trunc,
            }
        )
        return self._td(out)

    def _td(self, entries: dict) -> TensorDict:
        agents = {k[1]: entries.pop(k) for k in [k for k in entries if isinstance(k, tuple)]}
        e, n = self.core.num_envs, self.n_agents
        return TensorDict({**entries, "agents": TensorDict(agents, batch_size=(e, n))}, batch_size=(e,))
