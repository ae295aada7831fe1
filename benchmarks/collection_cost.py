"""Where a trained run's collection time goes: the policy's forward pass against MuJoCo's step, and the contacts.

    python benchmarks/collection_cost.py multirun/standard/multi_insertion_icnn_mappo_n9_star_s0/checkpoints/last.pt \
        multirun/standard/multi_insertion_fcnn_mappo_n9_star_s0/checkpoints/last.pt --envs 16 --seed 123

For each checkpoint runs one episode of ``--envs`` simulations with the trained noise (the policy as it collects,
one torch and one MuJoCo thread, as in a sweep job) and prints a Markdown row: milliseconds per control step in
``Policy.act`` and in the core's ``step`` (its ``substeps`` MuJoCo steps of every simulation), and MuJoCo's contacts
per simulation (mean and max over the episode's steps). The evidence behind the n = 9 star's cost in
benchmarks/README.md ("Wall time on this machine"): MuJoCo's step grows with the active contacts.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from algos.envs import make_core
from algos.evaluate import load_policy


def collection_cost(path: str, envs: int, seed: int) -> dict:
    """One stochastic episode of ``envs`` simulations of the checkpoint ``path``: time per control step and contacts."""
    cfg, policy = load_policy(path)
    core = make_core(cfg, envs, seed=seed)
    policy.use_team_form(core.graph.neighbor_table()[0])
    generator = torch.Generator().manual_seed(seed)
    noise = policy.draw_episode_noise(core.num_envs, generator)
    obs, _ = core.reset(seed=seed)
    policy_s = physics_s = 0.0
    contacts = []
    for _ in range(core.episode_length):
        start = time.perf_counter()
        with torch.no_grad():
            action = policy.act(torch.from_numpy(obs), True, generator, noise).numpy()
        middle = time.perf_counter()
        obs, *_ = core.step(action)
        physics_s += time.perf_counter() - middle
        policy_s += middle - start
        contacts.append(core.contact_count())
    core.close()
    contacts = np.stack(contacts)
    return {
        "run": f"{cfg.task.name} {cfg.policy.name} n={cfg.n_robots} {cfg.topology.name} seed={cfg.seed}",
        "policy_ms": 1e3 * policy_s / core.episode_length,
        "physics_ms": 1e3 * physics_s / core.episode_length,
        "contacts_mean": float(contacts.mean()),
        "contacts_max": int(contacts.max()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+", help="checkpoints/last.pt of trained runs")
    parser.add_argument("--envs", type=int, default=16, help="simulations stepped together (default 16)")
    parser.add_argument("--seed", type=int, default=123)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"{args.envs} simulations, one episode with the trained noise, seed {args.seed}\n")
    print("| run | policy ms / step | MuJoCo ms / step | contacts per simulation: mean | max |")
    print("|---|---|---|---|---|")
    for path in args.checkpoints:
        r = collection_cost(path, args.envs, args.seed)
        print(
            f"| {r['run']} | {r['policy_ms']:.2f} | {r['physics_ms']:.2f} | {r['contacts_mean']:.1f} | {r['contacts_max']} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
