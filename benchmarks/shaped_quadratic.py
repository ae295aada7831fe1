"""How far does shaping alone go? The linear law with an anisotropic quadratic potential.

P(y) = 1/2 y^T A y with A = diag(k_axial on the approach axis, k_lateral across it):
a large k_lateral / k_axial aligns the robots across the insertion (placing)
axis before they close in along it - the "align first" that the scripted
controllers do, expressed as a consensus law. The ICNN policy's learned
quadratic term (A = mu I + F F^T) contains every such law, so this is a floor
for what training can reach with the quadratic part alone, and a check that the
tasks are solvable within the policy class. 100 seeded episodes per row;
writes benchmarks/results/shaped_quadratic.csv.

    python benchmarks/shaped_quadratic.py [--episodes 100]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

import pz_envs
from algos.files import write_csv
from marl_consensus import make_policy

# task, keywords, approach axis (insertion / placing direction)
TASKS = [
    ("multi_insertion", {"n_robots": 3, "topology": "complete"}, 0),
    ("insertion", {}, 1),
    ("multi_placing", {"n_robots": 3, "topology": "complete"}, 2),
    ("placing", {}, 2),
]
RATIOS = [(1, 1), (1 / 3, 1), (1 / 3, 3), (1, 10), (1 / 3, 10)]  # (axial, lateral) multiples of the task's gain


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "shaped_quadratic.csv"))
    args = parser.parse_args()
    rows = []
    for task, kwargs, axis in TASKS:
        core = pz_envs.make_batched(task, num_envs=args.episodes, seed=args.seed, **kwargs)
        k, damping = core.linear_law
        for axial, lateral in RATIOS:
            gains = np.full(core.dim, lateral * k)
            gains[axis] = axial * k
            law_kwargs = {"gain": gains.tolist()} | ({"damping": damping} if core.layout.second_order else {})
            head = make_policy("linear", core.layout, **law_kwargs)
            obs, _ = core.reset(seed=args.seed)
            for _ in range(core.episode_length):
                with torch.no_grad():
                    obs, _, _, _, _, info = core.step(head(torch.from_numpy(obs)).numpy())
            rows.append(
                {
                    "task": task,
                    "n_robots": core.n_robots,
                    "control": core.control,
                    "k": k,
                    "k_axial": axial * k,
                    "k_lateral": lateral * k,
                    "episodes": args.episodes,
                    "success_rate": float(info["success"].mean()),
                    "collided": float(info["collided"].mean()),
                }
            )
            r = rows[-1]
            print(
                f"{task:>16} k_axial {r['k_axial']:7.2f} k_lateral {r['k_lateral']:7.2f}: "
                f"success {r['success_rate']:.2f} collided {r['collided']:.2f}",
                flush=True,
            )
        core.close()
    print(f"wrote {write_csv(args.out, rows, list(rows[0]))}")


if __name__ == "__main__":
    main()
