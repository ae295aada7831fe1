"""Success rates of the reference controllers on the scalable tasks.

    python benchmarks/task_success.py --episodes 100 --seed 0
    python benchmarks/task_success.py --displacement 5 -3 2   # the team moved by d

For every (task, control, n, topology) runs ``--episodes`` seeded episodes in
one batch under (a) the untrained linear consensus law with the task's
``linear_gains`` and (b) the hand-written scripted controller (fixture tasks),
and prints a Markdown table: success (goal reached at the last step and no
collision in the episode), goal reached regardless of collisions, and the
share of episodes with a collision.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import pz_envs  # noqa: E402
from pz_envs.controllers import linear_consensus  # noqa: E402

CASES = [
    ("multi_insertion", "force", 3, "complete"),
    ("multi_insertion", "force", 5, "ring"),
    ("multi_insertion", "force", 9, "ring"),
    ("multi_placing", "velocity", 3, "complete"),
    ("multi_placing", "velocity", 5, "ring"),
    ("multi_placing", "velocity", 9, "ring"),
    ("formation", "velocity", 3, "complete"),
    ("formation", "force", 3, "complete"),
    ("formation", "velocity", 8, "ring"),
    ("formation", "force", 8, "ring"),
]


def run(task, control, n, topology, controller, episodes, seed, displacement=(0.0, 0.0, 0.0)):
    core = pz_envs.make_batched(task, num_envs=episodes, n_robots=n, topology=topology, control=control, seed=seed)
    obs, _ = core.reset(seed=seed, options={"displacement": displacement})
    gain, damping = core.linear_gains
    for _ in range(core.episode_length):
        action = core.scripted_actions() if controller == "scripted" else linear_consensus(obs, core.layout, gain, damping)
        obs, *_, info = core.step(action)
    x = core.positions()
    reached = core.achieved(x, x - core.offsets)
    return info["success"].mean(), reached.mean(), info["collided"].mean()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--displacement", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("DX", "DY", "DZ"))
    args = parser.parse_args(argv)
    print("| task | control | n | topology | controller | success | goal reached | collided |")
    print("|---|---|---|---|---|---|---|---|")
    for task, control, n, topology in CASES:
        controllers = ["linear"] + (["scripted"] if hasattr(pz_envs.make_batched(task), "scripted_actions") else [])
        for controller in controllers:
            s, r, c = run(task, control, n, topology, controller, args.episodes, args.seed, args.displacement)
            print(f"| {task} | {control} | {n} | {topology} | {controller} | {s:.0%} | {r:.0%} | {c:.0%} |", flush=True)


if __name__ == "__main__":
    main()
