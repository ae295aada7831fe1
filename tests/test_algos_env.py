"""The native TorchRL face of the batched core."""

import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

import pz_envs
from algos.native_env import BatchedCoreEnv


@pytest.fixture
def env():
    return BatchedCoreEnv(
        pz_envs.make_batched("formation", num_envs=4, n_robots=3, topology="ring", seed=0, episode_length=10)
    )


def test_check_env_specs(env):
    check_env_specs(env)


def test_shapes_and_autoreset(env):
    rollout = env.rollout(25, break_when_any_done=False)
    assert rollout.batch_size == torch.Size([4, 25])
    assert rollout["agents", "observation"].shape == (4, 25, 3, env.core.obs_dim)
    assert rollout["next", "agents", "reward"].shape == (4, 25, 3, 1)
    done = rollout["next", "done"].squeeze(-1)
    assert done[:, 9].all() and done[:, 19].all() and done.sum() == 8
    # after a done step the next observation is a fresh start: the collision count restarts from zero
    assert (rollout["collisions"][:, 10] == 0).all()


def test_partial_reset_keeps_other_envs(env):
    td = env.reset()
    td["agents", "action"] = torch.zeros(4, 3, env.core.act_dim)
    td = env.step(td)["next"]
    before = td["agents", "observation"].clone()
    td["_reset"] = torch.tensor([[True], [False], [False], [False]])
    after = env.reset(td)
    assert torch.equal(after["agents", "observation"][1:], before[1:])
    assert not torch.equal(after["agents", "observation"][0], before[0])


def test_scheduled_seed_reproduces_starts(env):
    env.seed_next_reset(123)
    a = env.reset()["state"].clone()
    env.reset()
    env.seed_next_reset(123)
    assert torch.equal(env.reset()["state"], a)
    assert np.isfinite(a.numpy()).all()
