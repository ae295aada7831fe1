"""Does the soft clamp of Normflow's log-scale decide its success under displacement?

Consensus Normflow's RealNVP couplings scale by ``exp(s)``; ours soft-clamp ``s`` to ``3 tanh(s / 3)``
(marl_consensus/normflow.py: the unbounded scale overflows a few metres from the training region). A policy
trained with the clamp is evaluated as trained and with the clamp removed (``max_log_scale=None``, the
predecessor's flow), over the evaluation's own starts (seed = run seed + 10,000), the mean law, d = 0 and each
``--displacements`` entry along ``--directions`` horizontal directions; success is the mean over directions.
With the clamp on it reproduces the run's ``eval/eval.csv``.

    python benchmarks/normflow_clamp.py runs/<placing_normflow_relu run>/checkpoints/last.pt [...]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from algos.config import ConfigError, exit_on_config_error
from algos.envs import make_core
from algos.evaluate import EVAL_SEED_OFFSET, horizontal_directions, load_policy, run_episodes
from marl_consensus.normflow import AffineCoupling

CLAMPS = (3.0, None)  # the trained flow's s_max, and none (exp(s) unbounded)


def success_by_clamp(path: str, displacements: list[float], directions: int, trials: int) -> dict:
    """``{s_max: [success at d = 0, at each displacement]}`` of one Normflow checkpoint."""
    cfg, policy = load_policy(path)
    couplings = [m for m in policy.modules() if isinstance(m, AffineCoupling)]
    if not couplings:
        raise ConfigError(
            f"{path}: policy '{cfg.policy.name}' has no flow; this diagnostic needs a Normflow checkpoint"
        )
    seed = cfg.seed + EVAL_SEED_OFFSET
    core = make_core(cfg, trials, seed=seed)
    policy.use_team_form(core.graph.neighbor_table()[0])
    out = {}
    for s_max in CLAMPS:
        for coupling in couplings:
            coupling.max_log_scale = s_max
        out[s_max] = [
            float(np.mean([run_episodes(core, policy, d * h, seed).success.mean() for h in headings]))
            for d, headings in [(0.0, horizontal_directions(1))]
            + [(d, horizontal_directions(directions)) for d in displacements]
        ]
    core.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+", help="checkpoints/last.pt of Normflow runs")
    parser.add_argument("--displacements", type=float, nargs="+", default=[0.2, 0.5, 1.0], help="m (d > 0)")
    parser.add_argument("--directions", type=int, default=8)
    parser.add_argument("--trials", type=int, default=100)
    args = parser.parse_args()
    if args.directions < 1 or args.trials < 1 or any(d <= 0 for d in args.displacements):
        parser.error("--directions and --trials must be >= 1 and every displacement > 0")
    torch.set_num_threads(1)
    ds = ", ".join(f"{d:g}" for d in [0.0, *args.displacements])
    print(f"| run | s_max | success at d = {ds} m |\n|---|---|---|")
    for path in args.checkpoints:
        for s_max, success in success_by_clamp(path, args.displacements, args.directions, args.trials).items():
            run = path.split("/")[-3] if path.count("/") >= 2 else path
            print(f"| {run} | {s_max if s_max else 'none'} | {' / '.join(f'{s:.2f}' for s in success)} |", flush=True)


if __name__ == "__main__":
    exit_on_config_error(main)
