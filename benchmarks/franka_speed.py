"""Env-steps/s of the Franka tasks vs raw batched ``mj_step`` of the same model.

For each task: ``num_envs`` simulations on ``nthread`` threads. ``env`` times ``core.step`` with
random actions (kinematics, low-level controller, physics, observation, reward); ``raw`` times
``Batch.step(nstep=substeps)`` of the same model from the same start, replaying the joint
controls the env's controller wrote, i.e. the identical physics without the Python around it.
Env and raw alternate every ``--chunk`` steps along the same trajectory (the machine is noisy);
rates are medians over chunks, the ratio is the median of the per-chunk time ratios.

    python benchmarks/franka_speed.py [--num-envs 64] [--nthread 2] [--steps 100] [--rounds 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from mujoco.batch import Batch

import pz_envs


def measure(task: str, num_envs: int, nthread: int, steps: int, rounds: int, chunk: int) -> dict:
    core = pz_envs.make_batched(task, num_envs=num_envs, seed=0, nthread=nthread)
    core.reset(seed=0)
    start = core.batch.state.copy()
    raw = Batch(core.model, num_envs, nthread=nthread)
    raw.expand("body_pos")[:] = core.batch.expand("body_pos")
    rng = np.random.default_rng(0)
    actions = rng.uniform(core.action_low, core.action_high, (steps, num_envs, core.n_robots, core.act_dim))
    controls = np.empty((steps,) + core.batch.ctrl.shape)
    for k, a in enumerate(actions):
        core.step(a)
        controls[k] = core.batch.ctrl
    raw_ctrl = raw.bind("ctrl")
    env_time, raw_time = [], []
    for _ in range(rounds):
        core.reset(seed=0)
        raw.state[:] = start
        for k in range(0, steps, chunk):
            t0 = time.perf_counter()
            for a in actions[k : k + chunk]:
                core.step(a)
            env_time.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            for c in controls[k : k + chunk]:
                raw_ctrl[:] = c
                raw.step(nstep=core.substeps)
            raw_time.append(time.perf_counter() - t0)
    env_time, raw_time = np.array(env_time), np.array(raw_time)
    env_rate = chunk * num_envs / float(np.median(env_time))
    raw_rate = chunk * num_envs / float(np.median(raw_time))
    return {
        "task": task,
        "env_steps_per_s": env_rate,
        "raw_steps_per_s": raw_rate,
        "ratio": float(np.median(env_time / raw_time)),
        "sim_s_per_s": env_rate * core.control_period,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--nthread", type=int, default=2)
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--chunk", type=int, default=10, help="env and raw alternate every this many steps")
    parser.add_argument("--tasks", nargs="+", default=["placing", "insertion"])
    args = parser.parse_args(argv)
    print(f"{'task':<10} {'env steps/s':>12} {'raw steps/s':>12} {'raw/env':>8} {'sim s/s':>8}")
    for task in args.tasks:
        r = measure(task, args.num_envs, args.nthread, args.steps, args.rounds, args.chunk)
        print(
            f"{task:<10} {r['env_steps_per_s']:>12.0f} {r['raw_steps_per_s']:>12.0f} {r['ratio']:>8.3f} {r['sim_s_per_s']:>8.1f}"
        )


if __name__ == "__main__":
    main()
