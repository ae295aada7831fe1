"""Which (task, n, topology) cells are learning cells: certification inside the policy class.

    python benchmarks/certify.py crossing --publish                  # velocity control (eq. 8), the 25 cells
    python benchmarks/certify.py crossing --control force --publish  # force control (eq. 4)
    python benchmarks/certify.py crossing --table                    # the verdicts from the CSV, as Markdown
    python benchmarks/certify.py docking --publish                   # the speed-limited docking task (eq. 8)

A cell is a learning cell when, over ``--episodes`` (100) seeded episodes on a seed no training or evaluation
uses (``CERTIFY_SEED``; training draws iteration seeds from a SeedSequence, evaluation uses seed + 10,000):

* (a) possible: the task's in-class oracle succeeds >= 0.9 - a fixed law of the policies' own form (eq. 8 or
  eq. 4 with a hand-designed convex ``P``, applied by each robot to its own observation: no privileged state;
  the task's ``oracle_laws()``, e.g. crossing's quadratics ``P(y) = 1/2 y^T A y`` with a damping, docking's Huber
  function; where it offers several, the
  one with the highest success on ``--episodes`` selection episodes of seed ``SELECT_SEED`` is the cell's
  oracle, and its rate is measured on the certification seed's episodes, apart from the choice);
* (b) learning matters: the untrained linear law (the task's ``linear_law``) succeeds <= 0.3;
* (c) the shape of P, not a gain, must be learned: the best isotropic linear law over the scalar gains
  ``GAIN_FACTORS`` x the untrained gain succeeds <= 0.5 (the search is over the same episodes as the rate it
  reports, so it favours the linear law: a conservative test).

A task's scripted controller (where it has one) is run beside as a reference row, not part of the verdict.
Rows (one per cell and controller, with the cell's horizon, lambda_2, lambda_max and the wall time of an
episode) go to ``certification.csv`` in the current folder, ``--out PATH``, or with ``--publish`` the shipped
``benchmarks/results/certification.csv``, as cells finish; a rerun skips the rows already in that file at the
task's current version. ``--table`` reads the shipped CSV (or ``--out PATH``) and writes nothing. An isotropic
law's batch stops at the step where every episode has collided (its success is then 0 whatever follows).
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np
import torch
from tqdm import tqdm

import pz_envs
import pz_envs.rollout
from algos.bench.outputs import add_output_options, output_path
from algos.files import read_csv, write_csv
from marl_consensus import make_policy

ROOT = pathlib.Path(__file__).resolve().parents[1]
CSV = ROOT / "benchmarks" / "results" / "certification.csv"
N_ROBOTS = (3, 5, 9, 17, 33)
TOPOLOGIES = ("complete", "ring", "star", "path", "random")
GAIN_FACTORS = (0.25, 0.5, 2.0, 4.0)  # with 1 (the untrained law): the scalar-gain search of rule (c)
CERTIFY_SEED = 20_000
SELECT_SEED = 20_001  # the episodes that choose among a task's oracle laws (not those that certify)
POSSIBLE, MATTERS, SHAPE = 0.9, 0.3, 0.5
KEY = ["task", "task_version", "control", "n_robots", "topology", "controller"]


def rollout(core, head, seed: int, scripted: bool = False) -> dict:
    """One batch of seeded episodes under ``head`` (or the task's scripted controller): rates and wall time."""

    def act(obs):
        if scripted:
            return core.scripted_actions()
        with torch.no_grad():
            return head(torch.from_numpy(obs)).numpy()

    def failed(info) -> bool:  # every episode has failed: nothing after this step can change the rates
        return core.success_needs_no_collision and info["collided"].all()

    episode = pz_envs.rollout.rollout(core, act, seed, until=failed)
    return {
        "success": float(episode.success.mean()),
        "collided": float(episode.info["collided"].mean()),
        "steps_run": episode.steps,
        "episode_s": episode.seconds / core.num_envs * core.episode_length / episode.steps,
    }


def oracle(core) -> tuple[str, object]:
    """The cell's oracle: the task's only oracle law, or the best of its candidates on ``SELECT_SEED``."""
    heads = core.oracle_laws()
    if len(heads) == 1:
        return next(iter(heads.items()))
    rates = {name: rollout(core, head, SELECT_SEED)["success"] for name, head in heads.items()}
    best = max(rates, key=rates.get)  # the first of equals: the lightest damping
    return best, heads[best]


def laws(core) -> dict:
    """The controllers of a cell: oracle, untrained law, the isotropic gain search, the scripted reference."""
    gain, damping = core.linear_law
    damping = damping or 1.0  # a first-order head ignores it (it must be > 0)
    out = {
        "oracle": oracle(core),
        "untrained": make_policy("linear", core.layout, gain=gain, damping=damping),
    }
    for f in GAIN_FACTORS:
        out[f"isotropic_x{f:g}"] = make_policy("linear", core.layout, gain=f * gain, damping=damping)
    if hasattr(core, "scripted_actions"):
        out["scripted"] = None
    return out


def certify(task: str, control: str, episodes: int, seed: int, out: pathlib.Path) -> list[dict]:
    version = pz_envs.task_version(task)
    rows = [r for _, r in read_csv(out, KEY)] if out.is_file() else []
    have = {tuple(str(r[k]) for k in KEY) for r in rows}
    cells = [(n, g) for n in N_ROBOTS for g in TOPOLOGIES]
    for n, topology in tqdm(cells, desc=f"{task} ({control}) cells"):
        core = pz_envs.make_batched(task, num_envs=episodes, n_robots=n, topology=topology, control=control, seed=seed)
        lam = np.linalg.eigvalsh(core.graph.laplacian)
        for name, head in laws(core).items():
            key = (task, str(version), control, str(n), topology, name)
            if key in have:
                continue
            law = ""
            if name == "oracle":
                law, head = head
            result = rollout(core, head, seed, scripted=head is None)
            rows.append(
                dict(zip(KEY, (task, version, control, n, topology, name)))
                | {
                    "episodes": episodes,
                    "seed": seed,
                    "episode_length": core.episode_length,
                    "control_period": core.control_period,
                    "lambda_2": float(lam[1]),
                    "lambda_max": float(lam[-1]),
                    "max_degree": core.graph.max_degree,
                    "oracle_law": law,
                }
                | result
            )
            write_csv(out, rows, list(rows[-1]))  # as rows finish: an interrupted run continues
        core.close()
    return rows


def verdicts(rows: list[dict], task: str, control: str) -> list[dict]:
    """Per cell of ``task`` at its current version: the rates of rules (a)-(c) and whether it is a learning cell."""
    version = str(pz_envs.task_version(task))
    cells: dict[tuple, dict] = {}
    for r in rows:
        if (r["task"], str(r["task_version"]), r["control"]) == (task, version, control):
            cells.setdefault((int(r["n_robots"]), r["topology"]), {})[r["controller"]] = r
    out = []
    for (n, topology), c in sorted(cells.items(), key=lambda kv: (kv[0][0], TOPOLOGIES.index(kv[0][1]))):
        rate = {name: float(r["success"]) for name, r in c.items()}
        tuned = max(v for name, v in rate.items() if name == "untrained" or name.startswith("isotropic"))
        ok = rate.get("oracle", 0) >= POSSIBLE and rate.get("untrained", 1) <= MATTERS and tuned <= SHAPE
        first = next(iter(c.values()))
        out.append(
            {
                "n": n,
                "topology": topology,
                "lambda_2": float(first["lambda_2"]),
                "steps": int(first["episode_length"]),
                "episode_s": float(c["oracle"]["episode_s"]) if "oracle" in c else float("nan"),
                "oracle": rate.get("oracle", float("nan")),
                "untrained": rate.get("untrained", float("nan")),
                "tuned": tuned,
                "scripted": rate.get("scripted"),
                "learning": ok,
            }
        )
    return out


def table(rows: list[dict], task: str, control: str) -> str:
    cells = verdicts(rows, task, control)
    lines = [
        f"{task} ({control}), version {pz_envs.task_version(task)}: "
        f"{sum(c['learning'] for c in cells)} of {len(cells)} cells are learning cells",
        "",
        "| n | graph | lambda_2 | steps | s per episode | oracle | untrained | best isotropic | learning cell |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for c in cells:
        lines.append(
            f"| {c['n']} | {c['topology']} | {c['lambda_2']:.3f} | {c['steps']} | {c['episode_s']:.3f} | "
            f"{c['oracle']:.2f} | {c['untrained']:.2f} | {c['tuned']:.2f} | {'yes' if c['learning'] else 'no'} |"
        )
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", help="a registered task with oracle_laws(), e.g. crossing")
    parser.add_argument("--control", default=None, help="the task's control (default: its first)")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=CERTIFY_SEED)
    parser.add_argument("--table", action="store_true", help="print the verdicts already in the CSV, run nothing")
    add_output_options(parser, CSV)
    args = parser.parse_args(argv)
    # --table reads (the shipped rows unless --out names others); a run writes
    out = CSV if args.table and args.out is None else output_path(parser, args, CSV)
    probe = pz_envs.make_batched(args.task)
    if not hasattr(probe, "oracle_laws"):
        parser.error(f"task '{args.task}' has no oracle_laws(): no in-class oracle to certify its cells with")
    control = args.control or probe.controls[0]
    if control not in probe.controls:
        parser.error(f"task '{args.task}' has no control '{control}'; valid: {', '.join(probe.controls)}")
    if args.table:
        rows = [r for _, r in read_csv(out, KEY)]
    else:
        rows = certify(args.task, control, args.episodes, args.seed, out)
    print(table(rows, args.task, control))


if __name__ == "__main__":
    main()
