"""Why ICNN failed on ``placing`` at the reward's 1 m length scale: success and return of fixed linear laws.

Deterministic laws u_i = -K y_i with K = diag(k_xy, k_xy, k_z) (the ICNN's quadratic term can take any such
K), 100 seeded episodes each: success, episodes with a collision, contact steps, and the episode return of
the consensus reward exp(-sum_i e_i / l) (plus the control cost) at several length scales l. A return that
ranks the laws as success does is a reward PPO can climb.

    python benchmarks/placing_laws.py --publish             # writes benchmarks/results/placing_laws.csv
    python benchmarks/placing_laws.py --length-scales 1 0.1 --episodes 32   # writes ./placing_laws.csv
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import pz_envs
from algos.bench.outputs import add_output_options, output_path
from algos.files import write_csv
from marl_consensus.observation import own_aggregate
from pz_envs.rollout import rollout

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "benchmarks" / "results" / "placing_laws.csv"
LAWS = ((1, 1), (1, 0.5), (1, 0.35), (1, 0.25), (1, 0.2), (1, 0.15), (1, 0.1), (2, 0.25), (0.5, 0.25), (0.5, 0.5))


def run(k_xy: float, k_z: float, length_scales, episodes: int, seed: int) -> dict:
    core = pz_envs.make_batched("placing", num_envs=episodes, seed=seed)
    gain = np.array([k_xy, k_xy, k_z])
    returns = {scale: np.zeros(episodes) for scale in length_scales}

    def act(obs):
        f = core.layout.split(obs)
        return np.clip(-gain * own_aggregate(f["rel"] * f["mask"][..., None]), core.action_low, core.action_high)

    def rescored(step) -> None:  # the return the reward would give at each length scale
        for scale in length_scales:
            returns[scale] += (
                np.exp(-step.info["errors"].sum(axis=1) / scale) + step.info["reward_terms"]["control_cost"]
            )

    episode = rollout(core, act, seed, each_step=rescored)
    info, contacts = episode.info, episode.collisions
    core.close()
    row = {
        "k_xy": k_xy,
        "k_z": k_z,
        "episodes": episodes,
        "success": float(info["success"].mean()),
        "collided": float(info["collided"].mean()),
        "contact_steps": float(contacts.mean()),
    }
    for scale in length_scales:
        row[f"return_l{scale:g}"] = float(returns[scale].mean())
        row[f"return_l{scale:g}_sem"] = float(returns[scale].std() / np.sqrt(episodes))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--length-scales", type=float, nargs="+", default=[1.0, 0.1, 0.03])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    add_output_options(parser, SHIPPED)
    args = parser.parse_args()
    args.out = output_path(parser, args, SHIPPED)
    rows = []
    print(
        "| K (xy, z) | success | collided | contact steps | "
        + " | ".join(f"return, l = {scale:g} m" for scale in args.length_scales)
        + " |"
    )
    print("|---" * (4 + len(args.length_scales)) + "|")
    for k_xy, k_z in LAWS:
        rows.append(run(k_xy, k_z, args.length_scales, args.episodes, args.seed))
        r = rows[-1]
        print(
            f"| ({k_xy:g}, {k_z:g}) | {r['success']:.2f} | {r['collided']:.2f} | {r['contact_steps']:.1f} | "
            + " | ".join(f"{r[f'return_l{scale:g}']:.1f}" for scale in args.length_scales)
            + " |",
            flush=True,
        )
        write_csv(args.out, rows, list(rows[0]))
    print(f"written: {args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out}")


if __name__ == "__main__":
    main()
