"""What trained laws do step by step: where a control step's time goes, MuJoCo's contacts, and the speed limit.

    python benchmarks/rollout_stats.py multirun/hard/multi_insertion_icnn_mappo_n9_star_s0/checkpoints/last.pt \
        multirun/hard/multi_insertion_fcnn_mappo_n9_star_s0/checkpoints/last.pt --modes stochastic
    python benchmarks/rollout_stats.py multirun/hard/multi_placing_icnn_mappo_n3_complete_s0/checkpoints/last.pt \
        --modes deterministic stochastic

For each checkpoint and mode (the mean law, or the trained noise as the policy collects) runs one episode of
``--envs`` simulations from seeded starts, with one torch and one MuJoCo thread (as a sweep job), and prints a
Markdown row: milliseconds per control step in ``Policy.act`` and in the core's ``step`` (its ``substeps`` MuJoCo
steps of every simulation); MuJoCo's contacts per simulation (mean and max over the steps); the share of
robot-steps whose action has a component at the actuator's limit (the core clips there), over the episode and
over its first and last quarters; the team return; the success rate; and the median over simulations of the team's
largest error ``max_i e_i`` (how far the farthest robot is from its goal) a quarter, half way and at the end of the
episode - how fast the law converges. The evidence behind the n = 9 star's cost ("Wall time on
this machine") and behind the multi_placing reading ("The standard sweep") in benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from algos.config import EVAL_MODES, exit_on_config_error
from algos.envs import make_core
from algos.evaluate import load_policy
from pz_envs.rollout import rollout


def rollout_stats(path: str, mode: str, envs: int, seed: int, episode_length: int | None = None) -> dict:
    """One episode of ``envs`` simulations of the checkpoint ``path`` in ``mode``: time per step, contacts, limit;
    ``episode_length`` replaces the task's horizon (does the law get there given more time?)."""
    cfg, policy = load_policy(path)
    if episode_length is not None:
        cfg.task.episode_length = episode_length
    core = make_core(cfg, envs, seed=seed)
    policy.use_team_form(core.graph.neighbor_table()[0])
    stochastic = mode == "stochastic"
    generator = torch.Generator().manual_seed(seed) if stochastic else None
    noise = policy.draw_episode_noise(core.num_envs, generator) if stochastic else None
    clock = {"policy": 0.0, "physics": 0.0, "acted": 0.0}  # seconds in Policy.act, in the core's step; the last act
    contacts, at_limit, worst = [], [], []

    def act(obs):
        start = time.perf_counter()
        with torch.no_grad():
            action = policy.act(torch.from_numpy(obs), stochastic, generator, noise).numpy()
        clock["acted"] = time.perf_counter()
        clock["policy"] += clock["acted"] - start
        return action

    def measure(step) -> None:  # right after the core's step (and the loop's sums of return and collisions)
        clock["physics"] += time.perf_counter() - clock["acted"]
        contacts.append(core.contact_count())
        at_limit.append(((step.action <= core.action_low) | (step.action >= core.action_high)).any(axis=2).mean())
        worst.append(float(np.median(step.info["errors"].max(axis=1))))

    episode = rollout(core, act, seed, each_step=measure)
    policy_s, physics_s, team_return, info = clock["policy"], clock["physics"], episode.returns, episode.info
    core.close()
    contacts, at_limit, quarter = np.stack(contacts), np.array(at_limit), max(1, core.episode_length // 4)
    return {
        "run": f"{cfg.task.name} {cfg.policy.name} n={cfg.n_robots} {cfg.topology.name} seed={cfg.seed}, {mode}",
        "policy_ms": 1e3 * policy_s / core.episode_length,
        "physics_ms": 1e3 * physics_s / core.episode_length,
        "contacts": f"{contacts.mean():.1f} | {contacts.max()}",
        "at_limit": f"{at_limit.mean():.2f} | {at_limit[:quarter].mean():.2f} | {at_limit[-quarter:].mean():.2f}",
        "return": float(team_return.mean()),
        "success": float(np.mean(info["success"])),
        "worst_error": f"{worst[quarter - 1]:.3f} | {worst[core.episode_length // 2 - 1]:.3f} | {worst[-1]:.3f}",
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+", help="checkpoints/last.pt of trained runs")
    parser.add_argument("--modes", nargs="+", choices=EVAL_MODES, default=["stochastic"], help="default: stochastic")
    parser.add_argument("--envs", type=int, default=16, help="simulations stepped together (default 16)")
    parser.add_argument("--seed", type=int, default=123)
    parser.add_argument("--episode-length", type=int, help="control steps per episode (default: the task's)")
    args = parser.parse_args()
    if args.envs < 1:
        parser.error(f"--envs must be >= 1, got {args.envs}")
    if args.episode_length is not None and args.episode_length < 4:
        parser.error(f"--episode-length must be >= 4 (its quarters are reported), got {args.episode_length}")
    torch.set_num_threads(1)
    horizon = f"{args.episode_length} steps" if args.episode_length else "the task's length"
    print(f"{args.envs} simulations, one episode of {horizon} per mode, seed {args.seed}\n")
    print(
        "| run | policy ms / step | MuJoCo ms / step | contacts per simulation: mean | max "
        "| at the action limit: episode | first quarter | last quarter | return | success | max_i e_i, median [m]: at 1/4 | 1/2 | the end |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for path in args.checkpoints:
        for mode in args.modes:
            r = rollout_stats(path, mode, args.envs, args.seed, args.episode_length)
            print(
                f"| {r['run']} | {r['policy_ms']:.2f} | {r['physics_ms']:.2f} | {r['contacts']} | {r['at_limit']} "
                f"| {r['return']:.1f} | {r['success']:.2f} | {r['worst_error']} |",
                flush=True,
            )


if __name__ == "__main__":
    exit_on_config_error(main)
