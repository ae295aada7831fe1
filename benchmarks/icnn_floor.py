"""How often does the ICNN's strong-convexity floor alone break docking's speed limit at the start?

The ICNN's potential is ``P(y) = f(y) + 1/2 y^T A y`` with ``A >= mu I`` (marl_consensus/potentials.py): a
``mu``-strongly convex ``P`` with ``grad P(0) = 0`` has ``|grad P(y)| >= mu |y|``, so no training can bring
a robot's command ``|u_i| = |grad P(y_i)|`` under ``mu |y_i|``. Where ``mu |y_i| > v_dock`` at the start, the
episode cannot succeed (the velocity servo reaches the command within a few periods). For each cell this prints
the share of the certification episodes' starts (``benchmarks/certify.py``'s ``CERTIFY_SEED``) on which that
happens, for the absolute floor ``mu = 0.1`` (``policy/icnn.yaml``) and for floors relative to the task's gain,
``mu = r k`` (``strong_convexity_ratio``).

    python benchmarks/icnn_floor.py [--n 9 17 33] [--ratios 0.05] [--episodes 100]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from certify import CERTIFY_SEED, TOPOLOGIES

import pz_envs
from marl_consensus import LinearConsensusHead

ABSOLUTE = 0.1  # policy/icnn.yaml's strong_convexity


def floor_breaks_limit(n: int, topology: str, mu: float, episodes: int) -> float:
    """Share of docking's (velocity) certification starts with ``max_i mu |y_i| > v_dock``."""
    core = pz_envs.make_batched("docking", num_envs=episodes, n_robots=n, topology=topology, seed=CERTIFY_SEED)
    obs, _ = core.reset(seed=CERTIFY_SEED)
    with torch.no_grad():
        u = LinearConsensusHead(core.layout, gain=mu)(torch.from_numpy(obs)).numpy()  # -mu y_i
    core.close()
    return float(np.mean(np.linalg.norm(u, axis=-1).max(-1) > core.config["v_dock"]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[9, 17, 33])
    parser.add_argument("--ratios", type=float, nargs="+", default=[0.05])
    parser.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args()
    if args.episodes < 1 or any(n < 2 for n in args.n) or any(not 0 < r < 1 for r in args.ratios):
        parser.error("--episodes must be >= 1, every --n >= 2 and every ratio in (0, 1)")
    print("| n | graph | gain k | " + " | ".join([f"mu = {ABSOLUTE}"] + [f"mu = {r} k" for r in args.ratios]) + " |")
    print("|---|---|---|" + "---|" * (1 + len(args.ratios)))
    for n in args.n:
        for topology in TOPOLOGIES:
            k = pz_envs.make_batched("docking", num_envs=1, n_robots=n, topology=topology).linear_law.gain
            floors = [ABSOLUTE] + [r * k for r in args.ratios]
            shares = [floor_breaks_limit(n, topology, mu, args.episodes) for mu in floors]
            print(f"| {n} | {topology} | {k:.3f} | " + " | ".join(f"{s:.2f}" for s in shares) + " |")


if __name__ == "__main__":
    main()
