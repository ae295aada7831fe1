"""How much does a trained law change when the whole team is moved by d? - the open-loop cause of claim (ii).

A consensus law on relative positions is the same law anywhere (Theorem 1's invariance); one that reads absolute
positions (Consensus Normflow's flow phi(x), the centralised FCNN) is a different law at every location. For each
checkpoint this script runs one episode of the mean law from the evaluation's own starts (seed = run seed +
10,000, ``--trials`` simulations), keeps every observation on the way, and asks the policy again with the team's
absolute positions (the ``pos`` field) moved by ``d`` along each of ``--directions`` horizontal directions - the
observation the displaced team would have in the same configuration (relative positions, velocities and
aggregates do not change under a translation). It reports the relative change of the applied action (clipped to
the actuator's range, as the core does), ``||a(x + d) - a(x)|| / ||a(x)||`` over robot-steps, and beside it the
run's deterministic success at d = 0 and at the largest d from the leaderboard rows (``--runs``). Across seeds of
one policy it gives the rank correlation between the change at the largest d and the success lost there.

    python benchmarks/law_invariance.py multirun/paper/placing_normflow_relu_mappo_n3_complete_s*/checkpoints/last.pt \
        --runs benchmarks/leaderboard/paper_runs.csv --out benchmarks/results/law_invariance.csv

An ICNN checkpoint gives 0 at every d (it reads no absolute position): the control of the measurement.
"""

from __future__ import annotations

import argparse
import csv

import numpy as np
import torch

from algos import files
from algos.config import ConfigError, exit_on_config_error, label_of
from algos.envs import make_core
from algos.evaluate import EVAL_SEED_OFFSET, horizontal_directions, load_policy
from pz_envs.rollout import rollout


def displaced(layout, obs: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """``obs`` [..., obs_dim] of a team moved by ``shift`` [dim]: only the absolute ``pos`` field changes."""
    fields = layout.split(obs)
    if "pos" not in fields:
        return obs
    fields["pos"] = fields["pos"] + shift
    return layout.pack(**fields, dtype=obs.dtype)


def evaluated_displacements(path: str) -> list[float]:
    """The distances d > 0 a run was evaluated at (its config's ``eval.displacements``)."""
    return [float(d) for d in files.load_checkpoint(path)["config"]["eval"]["displacements"] if d > 0]


def action_change(path: str, displacements, directions: int, trials: int) -> dict:
    """``{d: relative action change over robot-steps and directions (median, mean)}`` and the run's identity."""
    cfg, policy = load_policy(path)
    core = make_core(cfg, trials, seed=cfg.seed + EVAL_SEED_OFFSET)
    policy.use_team_form(core.graph.neighbor_table()[0])
    clip = lambda a: np.clip(a, core.action_low, core.action_high)  # noqa: E731 - what the core applies
    seen, acted = [], []

    def act(obs):  # the episode's observations and the law's actions, kept
        seen.append(obs)
        acted.append(policy.act(obs))
        return acted[-1]

    rollout(core, act, cfg.seed + EVAL_SEED_OFFSET)
    obs, base = np.stack(seen), clip(np.stack(acted))  # [T, E, n, obs_dim], [T, E, n, act_dim]
    scale = np.linalg.norm(base, axis=-1)
    out = {"task": cfg.task.name, "policy": label_of(cfg.policy), "seed": int(cfg.seed)}
    for d in displacements:
        ratios = []
        for u in horizontal_directions(directions):
            shift = core.displacement({"displacement": d * u})
            moved = clip(policy.act(displaced(core.layout, obs, shift)))
            ratios.append(np.linalg.norm(moved - base, axis=-1) / np.maximum(scale, 1e-9))
        ratios = np.concatenate([r.ravel() for r in ratios])
        out[f"change_median@{d:g}"] = float(np.median(ratios))
        out[f"change_mean@{d:g}"] = float(np.mean(ratios))
    core.close()
    return out


def average_ranks(x) -> np.ndarray:
    """Ranks 0..n-1 of ``x``, tied values sharing their mean rank."""
    x = np.asarray(x, dtype=float)
    r = np.empty(len(x))
    r[np.argsort(x, kind="stable")] = np.arange(len(x))
    for v in np.unique(x):
        r[x == v] = r[x == v].mean()
    return r


def spearman(a, b) -> float | None:
    """Spearman's rank correlation of two equal-length sequences; None when either has no spread."""
    ra, rb = average_ranks(a), average_ranks(b)
    if ra.std() == 0 or rb.std() == 0:
        return None
    return float(np.corrcoef(ra, rb)[0, 1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+", help="checkpoints/last.pt of trained runs")
    parser.add_argument("--runs", help="a leaderboard's per-run CSV (its success@0 and success@<largest d> join in)")
    parser.add_argument(
        "--displacements", type=float, nargs="+", help="d in m (default: the first checkpoint's eval.displacements > 0)"
    )
    parser.add_argument("--directions", type=int, default=8, help="horizontal directions (default 8)")
    parser.add_argument("--trials", type=int, default=16, help="simulations of the episode (default 16)")
    parser.add_argument("--out", help="write the rows to this CSV too")
    args = parser.parse_args()
    if args.directions < 1 or args.trials < 1:
        parser.error(f"--directions and --trials must be >= 1, got {args.directions}, {args.trials}")
    torch.set_num_threads(1)
    args.displacements = args.displacements or evaluated_displacements(args.checkpoints[0])
    if not args.displacements or min(args.displacements) <= 0:
        parser.error(f"--displacements must be distances > 0 m, got {args.displacements}")
    runs = {}
    if args.runs:
        with open(args.runs, newline="") as f:
            runs = {(r["task"], r["policy"], int(r["seed"])): r for r in csv.DictReader(f)}
    far = f"{max(args.displacements):g}"
    print(
        f"| task | policy | seed | {' | '.join(f'change @ {d:g} m' for d in args.displacements)} | success@0 | @{far} |"
    )
    print("|---|---|---|" + "---|" * (len(args.displacements) + 2))
    rows = []
    for path in args.checkpoints:
        row = action_change(path, args.displacements, args.directions, args.trials)
        run = runs.get((row["task"], row["policy"], row["seed"]), {})
        if args.runs and not run:
            raise ConfigError(f"{path}: no row for {row['task']} {row['policy']} seed {row['seed']} in {args.runs}")
        for column in ("success@0", f"success@{far}"):
            row[column] = float(run[column]) if run else None
        rows.append(row)
        changes = " | ".join(f"{row[f'change_median@{d:g}']:.3f}" for d in args.displacements)
        print(
            f"| {row['task']} | {row['policy']} | {row['seed']} | {changes} | {row['success@0']} | {row[f'success@{far}']} |"
        )
    for task, policy in sorted({(r["task"], r["policy"]) for r in rows} if args.runs else ()):
        group = [r for r in rows if (r["task"], r["policy"]) == (task, policy)]
        if len(group) >= 3:
            rho = spearman(
                [r[f"change_median@{far}"] for r in group], [r["success@0"] - r[f"success@{far}"] for r in group]
            )
            said = "undefined (no spread)" if rho is None else f"{rho:+.2f}"
            print(f"{task} {policy}: Spearman(change @ {far} m, success lost by {far} m) = {said}, {len(group)} seeds")
    if args.out:
        files.write_csv(args.out, rows, list(rows[0]))


if __name__ == "__main__":
    exit_on_config_error(main)
