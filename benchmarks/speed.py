"""Speed of the batched core, side by side (issue 3, point 9).

    python benchmarks/speed.py                      # all three sections
    pip install -e ".[bench]" && python benchmarks/speed.py --section vmas   # VMAS from the bench extra

(a) ``overhead``: the core's ``step`` (actions validated and clipped,
    observations, state, reward, success and collisions, and ``reset(ids)`` of
    the truncated envs) against raw ``mujoco.batch.Batch.step`` of the same
    model and substeps: the simulator is the floor.
(b) ``vmas``: ``formation`` with n = 8 over 1024 envs against VMAS
    ``navigation`` (n = 8, 1024 envs), in env-steps/s and in simulated seconds
    per wall second (a VMAS step is 0.1 s; ours is ``timestep x substeps``).
    Skipped with a note when ``vmas`` is not importable (``pip install -e ".[bench]"``).
(c) ``scaling``: ``formation`` on a ring, n = 4 .. 64: cost per env-step and
    per robot-step.
(d) ``face``: the PettingZoo face (one simulation, dict actions), n = 3.

Runs are interleaved in rounds (the machine is noisy); medians over rounds.
All on ``--threads`` threads (torch for VMAS, MuJoCo's batch for us).
"""

from __future__ import annotations

import argparse

import numpy as np

import pz_envs
from algos.bench.timing import interleaved_seconds


def _core_runner(core, steps, rng):
    actions = rng.uniform(core.action_low, core.action_high, (4, core.num_envs, core.n_robots, core.act_dim))

    def run():
        for k in range(steps):
            *_, truncated, _ = core.step(actions[k % 4])
            if truncated.any():
                core.reset(ids=np.flatnonzero(truncated))

    return run


def _raw_runner(core, steps, rng):
    ctrl = rng.uniform(
        np.tile(core.action_low, core.n_robots),
        np.tile(core.action_high, core.n_robots),
        (core.num_envs, core.n_robots * core.act_dim),
    )

    def run():
        for _ in range(steps):
            core._ctrl[:] = ctrl
            core.batch.step(nstep=core.substeps)

    return run


def interleaved(runners: dict, rounds: int) -> dict:
    """Median seconds per round of each runner, the runners alternating every round."""
    return {name: float(np.median(v)) for name, v in interleaved_seconds(runners, rounds).items()}


def overhead(args):
    print("## (a) core step vs raw batched mj_step (same model, same substeps)")
    print("| task | n | graph | envs | dt x substeps | raw us/env-step | core us/env-step | core / raw |")
    print("|---|---|---|---|---|---|---|---|")
    for task, n, topology, envs, control in (
        ("formation", 8, "complete", 1024, None),
        ("multi_insertion", 3, "complete", 256, None),
        ("multi_placing", 3, "complete", 256, None),
        ("crossing", 9, "complete", 1024, None),
        ("crossing", 17, "complete", 256, None),  # the densest observation: n (n - 1) neighbour slots
        ("crossing", 17, "ring", 256, None),
        ("crossing", 33, "ring", 256, None),
        ("docking", 9, "complete", 1024, None),
        ("docking", 17, "ring", 256, None),
        ("docking", 33, "ring", 256, None),
        ("docking", 17, "ring", 256, "force"),  # the force law's observation adds the neighbours' aggregates
    ):
        core = pz_envs.make_batched(
            task,
            num_envs=envs,
            n_robots=n,
            topology=topology,
            control=control,
            nthread=args.threads,
            seed=0,
            episode_length=50,
        )
        task = task if control is None else f"{task} ({control})"
        core.reset(seed=0)
        rng = np.random.default_rng(0)
        steps = args.steps
        med = interleaved({"raw": _raw_runner(core, steps, rng), "core": _core_runner(core, steps, rng)}, args.rounds)
        raw, ours = (med[k] / (steps * envs) * 1e6 for k in ("raw", "core"))
        print(
            f"| {task} | {n} | {topology} | {envs} | {core.timestep * 1e3:g} ms x {core.substeps} | {raw:.2f} | {ours:.2f} | {ours / raw:.2f} |",
            flush=True,
        )


def vmas_comparison(args):
    print("## (b) formation n=8 vs VMAS navigation n=8, 1024 envs")
    try:
        import torch
        import vmas  # optional (the bench extra): the section is skipped without it
    except ImportError:
        print("vmas not importable: section skipped (see the module docstring)")
        return
    torch.set_num_threads(args.threads)
    core = pz_envs.make_batched("formation", num_envs=1024, n_robots=8, nthread=args.threads, seed=0)
    core.reset(seed=0)
    env = vmas.make_env("navigation", num_envs=1024, device="cpu", continuous_actions=True, n_agents=8, seed=0)
    env.reset()
    actions = [env.get_random_action(a) for a in env.agents]
    steps = max(1, args.steps // 4)

    def run_vmas():
        for _ in range(steps):
            env.step(actions)

    med = interleaved({"ours": _core_runner(core, steps, np.random.default_rng(0)), "vmas": run_vmas}, args.rounds)
    print("| simulator | control period | physics dt | env-steps/s | simulated s / wall s |")
    print("|---|---|---|---|---|")
    vmas_period, vmas_dt = env.world._dt, env.world._sub_dt
    for name, period, dt in (
        ("pz_envs formation", core.control_period, core.timestep),
        ("VMAS navigation", vmas_period, vmas_dt),
    ):
        rate = steps * 1024 / med["ours" if name.startswith("pz") else "vmas"]
        print(f"| {name} | {period:g} s | {dt:g} s | {rate:,.0f} | {rate * period:,.0f} |", flush=True)


def scaling(args):
    print("## (c) formation, ring topology, cost vs n")
    print("| n | envs | raw us/env-step | core us/env-step | core us/robot-step | core / raw |")
    print("|---|---|---|---|---|---|")
    for n in (4, 8, 16, 32, 64):
        core = pz_envs.make_batched(
            "formation", num_envs=args.scaling_envs, n_robots=n, topology="ring", nthread=args.threads, seed=0
        )
        core.reset(seed=0)
        rng = np.random.default_rng(0)
        med = interleaved(
            {"raw": _raw_runner(core, args.steps, rng), "core": _core_runner(core, args.steps, rng)}, args.rounds
        )
        raw, ours = (med[k] / (args.steps * args.scaling_envs) * 1e6 for k in ("raw", "core"))
        print(f"| {n} | {args.scaling_envs} | {raw:.2f} | {ours:.2f} | {ours / n:.2f} | {ours / raw:.2f} |", flush=True)


def face(args):
    print("## (d) PettingZoo face, one simulation, n = 3")
    print("| task | dt x substeps | steps/s |")
    print("|---|---|---|")
    for task in ("formation", "multi_insertion", "multi_placing"):
        env = pz_envs.make(task, n_robots=3, nthread=1)
        env.reset(seed=0)
        actions = {a: env.action_space(a).sample() for a in env.possible_agents}

        def run():
            for _ in range(50 * args.steps):
                env.step(actions)
                if not env.agents:
                    env.reset()

        sec = interleaved({"face": run}, args.rounds)["face"]
        print(
            f"| {task} | {env.core.timestep * 1e3:g} ms x {env.core.substeps} | {50 * args.steps / sec:,.0f} |",
            flush=True,
        )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--section", choices=("all", "overhead", "vmas", "scaling", "face"), default="all")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--steps", type=int, default=20, help="env steps per round")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--scaling-envs", type=int, default=256)
    args = parser.parse_args(argv)
    for name, section in (("overhead", overhead), ("vmas", vmas_comparison), ("scaling", scaling), ("face", face)):
        if args.section in ("all", name):
            section(args)


if __name__ == "__main__":
    main()
