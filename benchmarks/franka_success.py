"""Success rates of the reference controllers on the Franka tasks (seeded).

    python benchmarks/franka_success.py --episodes 100 --seed 0

For each task runs ``--episodes`` episodes in one batch (episode ``k`` is simulation ``k`` of
a batch reset with ``--seed``) under (a) the hand-written scripted controller
(``scripted_actions``: align-then-insert, over-then-down) and (b) the untrained linear
consensus law (:func:`pz_envs.controllers.linear_consensus` with the task's ``linear_law``),
at each team displacement of ``--displacements``, and prints a Markdown table: success (goal
reached at the last step, no collision in the episode), goal reached regardless of collisions,
share of episodes with a collision, and the median final error ``e_i`` of robots 1, 2.
"""

from __future__ import annotations

import argparse

import numpy as np

import pz_envs
from pz_envs.controllers import linear_consensus
from pz_envs.rollout import rollout


def run(task: str, controller: str, episodes: int, seed: int, displacement: float) -> dict:
    core = pz_envs.make_batched(task, num_envs=episodes, seed=seed)
    gain, damping = core.linear_law

    def act(obs):
        return (
            core.scripted_actions() if controller == "scripted" else linear_consensus(obs, core.layout, gain, damping)
        )

    episode = rollout(core, act, seed, {"displacement": [displacement, displacement, 0.0]})
    return {
        "success": float(episode.success.mean()),
        "reached": float(episode.reached.mean()),
        "collided": float(episode.info["collided"].mean()),
        "error": float(np.median(episode.info["errors"][:, 1:])),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tasks", nargs="+", default=["placing", "insertion"])
    parser.add_argument("--displacements", nargs="+", type=float, default=[0.0, 0.5])
    args = parser.parse_args(argv)
    print(f"{args.episodes} episodes, seed {args.seed}; displacement d moves the team by (d, d, 0) m\n")
    print("| task | controller | d [m] | success | reached | collided | median e_i [m] |")
    print("|---|---|---|---|---|---|---|")
    for task in args.tasks:
        for controller in ("scripted", "linear"):
            for d in args.displacements:
                r = run(task, controller, args.episodes, args.seed, d)
                print(
                    f"| {task} | {controller} | {d:g} | {r['success']:.2f} | {r['reached']:.2f} | "
                    f"{r['collided']:.2f} | {r['error']:.4f} |"
                )


if __name__ == "__main__":
    main()
