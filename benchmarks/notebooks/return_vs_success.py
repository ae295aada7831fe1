"""multi_insertion n=3: does the eq. (9) return rank laws by success? Deterministic linear laws
A = diag(k_axial, k_lat, k_lat), damping 20, 100 episodes (seed 0), for reward length scales l (metres).

    python benchmarks/notebooks/return_vs_success.py 1.0 0.1 0.03
"""
import sys

import torch

import pz_envs
from marl_consensus import make_policy

torch.set_num_threads(1)
LAWS = [(10, 10), (5, 20), (5.5, 17), (3.3, 30), (3, 20), (2, 20), (2, 30), (1, 20)]
for ell in [float(a) for a in sys.argv[1:] or ["1.0", "0.03"]]:
    core = pz_envs.make_batched("multi_insertion", num_envs=100, seed=0, n_robots=3, length_scale=ell, nthread=1)
    for axial, lateral in LAWS:
        law = make_policy("linear", core.layout, gain=[axial, lateral, lateral], damping=20.0)
        obs, _ = core.reset(seed=0)
        ret = 0.0
        for _ in range(core.episode_length):
            with torch.no_grad():
                obs, _, reward, _, _, info = core.step(law(torch.from_numpy(obs)).numpy())
            ret = ret + reward.mean(-1)
        print(f"l={ell:g} A=({axial:g}, {lateral:g}): success {info['success'].mean():.2f} collided "
              f"{info['collided'].mean():.2f} return {ret.mean():.1f} (sem {ret.std() / len(ret) ** 0.5:.1f})", flush=True)
