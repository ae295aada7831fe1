"""The paper's own training stack as a client of our envs: PettingZoo -> SuperSuit's vector wrappers ->
Stable-Baselines3's PPO, parameters shared by all robots (the recipe of pz_envs/README.md)."""

import numpy as np
import supersuit as ss
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecMonitor

import pz_envs


def test_sb3_ppo_trains_through_supersuit():
    set_random_seed(0)
    env = pz_envs.make("formation", n_robots=3, control="force")
    vec = ss.pettingzoo_env_to_vec_env_v1(env)  # one vector entry per robot
    vec = ss.concat_vec_envs_v1(vec, 2, base_class="stable_baselines3")  # copies the env (pickle)
    starts = vec.venv.reset(seed=0)[0]  # copy k is seeded k: the copies differ
    vec = VecMonitor(vec)
    assert vec.num_envs == 6 and not np.array_equal(starts[:3], starts[3:])
    model = PPO("MlpPolicy", vec, n_steps=200, batch_size=600, n_epochs=2, device="cpu")
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(total_timesteps=4800)
    assert model.num_timesteps == 4800
    episodes = list(model.ep_info_buffer)  # 800 steps of each entry = 4 episodes of 200 steps
    assert len(episodes) == 24 and all(e["l"] == env.core.episode_length for e in episodes)
    assert all(np.isfinite(e["r"]) for e in episodes)
    assert any(not torch.equal(a, b) for a, b in zip(before, model.policy.parameters()))
    assert np.isfinite(model.logger.name_to_value["train/value_loss"])
