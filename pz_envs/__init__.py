"""pz_envs: batched MuJoCo multi-robot tasks with a PettingZoo face."""
