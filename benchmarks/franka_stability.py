"""Long random-action runs of the Franka tasks: no NaN, no MuJoCo warning, no blow-up.

    python benchmarks/franka_stability.py --num-envs 64 --episodes 10 --seed 0

Each env runs ``--episodes`` episodes of actions drawn uniformly within the action bounds
(a new draw every step; the worst case for the low-level controllers), resetting at
truncation. Prints, per task: env-steps run, non-finite entries in observations, states and
rewards, MuJoCo warnings raised (``Batch.warning``, by type), the largest TCP speed and joint
speed seen, and how many steps had a collision.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

import pz_envs
from pz_envs.rollout import rollout


def run(task: str, num_envs: int, episodes: int, seed: int) -> dict:
    core = pz_envs.make_batched(task, num_envs=num_envs, seed=seed)
    rng = np.random.default_rng(seed)
    seen = {"nonfinite": 0, "tcp_speed": 0.0, "joint_speed": 0.0, "collisions": 0}

    def act(_):
        return rng.uniform(core.action_low, core.action_high, (num_envs, core.n_robots, core.act_dim))

    def check(step) -> None:
        seen["nonfinite"] += int(sum((~np.isfinite(a)).sum() for a in (step.obs, step.state, step.reward)))
        seen["tcp_speed"] = max(seen["tcp_speed"], float(np.linalg.norm(core.velocities(), axis=-1).max()))
        seen["joint_speed"] = max(seen["joint_speed"], float(np.abs(core.joints()[1][..., -7:]).max()))
        seen["collisions"] += int((step.info["collisions"] > 0).sum())

    for k in range(episodes):  # seeded once, then each reset draws on from the core's generator
        rollout(core, act, seed if k == 0 else None, each_step=check)
    counts = core.batch.warning[..., 1].sum(axis=0)
    warnings = {mujoco.mjtWarning(k).name: int(c) for k, c in enumerate(counts) if c}
    return {
        "steps": episodes * core.episode_length * num_envs,
        "nonfinite": seen["nonfinite"],
        "warnings": warnings,
        "tcp_speed": seen["tcp_speed"],
        "joint_speed": seen["joint_speed"],
        "collision_steps": seen["collisions"],
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tasks", nargs="+", default=["placing", "insertion"])
    args = parser.parse_args(argv)
    for task in args.tasks:
        r = run(task, args.num_envs, args.episodes, args.seed)
        print(
            f"{task}: {r['steps']} env-steps, non-finite {r['nonfinite']}, warnings {r['warnings'] or 'none'}, "
            f"max TCP speed {r['tcp_speed']:.2f} m/s, max joint speed {r['joint_speed']:.2f} rad/s, "
            f"env-steps with a collision {r['collision_steps']}"
        )


if __name__ == "__main__":
    main()
