"""Displacement evaluation (the paper's Figure 4 protocol, with more trials).

``python -m algos.evaluate checkpoint=runs/<run>/checkpoints/last.pt displacements=[0,0.1,0.2,0.5] trials=100``

Rebuilds the task and the policy from the checkpoint alone, runs ``trials``
episodes per displacement in one batched core with the deterministic mean
action (the same starts for every displacement, translated by
``d * direction``) - and, with ``modes=[deterministic,stochastic]``, also with the trained policy's own
exploration noise (white, or gSDE with one E per episode; seeded) - and writes ``eval.csv`` (per mode and
displacement: success rate over all trials and over the first 10 (the paper's count), return, collisions and
the rate of episodes that reach the goal with collisions ignored), ``success.png`` (bar chart) and
``episode.mp4`` (one episode at the first displacement) to ``out_dir`` (default: next to the checkpoint's
run, ``<run_dir>/eval``).
"""

from __future__ import annotations

import contextlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from omegaconf import MISSING, OmegaConf
from torchrl.envs.utils import ExplorationType, set_exploration_type
from tqdm import tqdm

from algos import files, plots
from algos.config import ConfigError, EvalConfig, check_eval, check_seed, exit_on_config_error, parse_cli
from algos.envs import make_core, make_pettingzoo_env
from algos.files import write_csv
from algos.policy import Policy, build_policy, make_actor

EVAL_SEED_OFFSET = 10_000  # evaluation starts are drawn apart from every training iteration's


@dataclass
class EvaluateArgs(EvalConfig):  # the evaluation config (algos/conf/eval/default.yaml) and what names the run
    checkpoint: str = MISSING
    out_dir: str | None = None  # None: <run_dir>/eval
    seed: int | None = None  # None: the run's seed + EVAL_SEED_OFFSET


def core_policy(cfg, core, neighbor_index=None) -> Policy:
    """The (untrained) policy of ``cfg`` for ``core``'s observation layout, actions and team; with
    ``neighbor_index`` in the team form. Load a checkpoint's ``policy`` weights into it."""
    scale = float(np.mean((core.action_high - core.action_low) / 2))
    return build_policy(
        cfg.policy, cfg.exploration, core.layout, core.act_dim, scale, core.linear_law, neighbor_index, core.n_robots
    )


def load_policy(path: str | Path):
    """``(config, policy)`` of a checkpoint: its :class:`~algos.policy.Policy` in the per-robot form."""
    state = files.load_checkpoint(path)
    cfg = OmegaConf.create(state["config"])
    core = make_core(cfg, 1)
    policy = core_policy(cfg, core)
    files.restore(policy, state["policy"], path)
    core.close()
    return cfg, policy.eval()


@dataclass
class Episodes:
    """Per simulation, at the end of one episode each: the task's success, the goal reached whatever the
    collisions, reached with no collision in the episode, the return and the collision count; and the frames
    of simulation 0 when recorded."""

    success: np.ndarray
    reached: np.ndarray
    collision_free: np.ndarray
    returns: np.ndarray
    collisions: np.ndarray
    frames: list


@contextlib.contextmanager
def acting_threads():
    """One torch thread while the policy acts, as in training's collector (algos/trainer.py): a step's batch
    (trials x robots rows) gains nothing from intra-op threads, and on busy cores they stall - the placing
    ICNN's step for 100 trials took 0.64 ms on one thread and on two alike with the cores free, 82 ms on two
    beside a two-job sweep. The caller's thread count is restored."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


@acting_threads()
def run_episodes(
    core,
    policy: Policy,
    displacement: np.ndarray,
    seed: int,
    record: bool = False,
    generator: torch.Generator | None = None,
):
    """One episode of every simulation of ``core``: the mean law, or with a ``generator`` the policy's
    trained noise (one episode noise per simulation)."""
    obs, _ = core.reset(seed=seed, options={"displacement": displacement})
    stochastic = generator is not None
    episode_noise = policy.draw_episode_noise(core.num_envs, generator) if stochastic else None
    ret = np.zeros(core.num_envs)
    hits = np.zeros(core.num_envs)
    frames = [core.render(0)] if record else []
    for _ in range(core.episode_length):
        action = policy.act(torch.from_numpy(obs), stochastic, generator, episode_noise).numpy()
        obs, _, reward, terminated, truncated, info = core.step(action)
        ret += reward.mean(axis=1)
        hits += np.asarray(info["collisions"]).reshape(core.num_envs, -1).sum(axis=1)
        if record:
            frames.append(core.render(0))
        if np.all(terminated | truncated):
            break
    x = core.positions()
    reached = np.asarray(core.achieved(x, x - core.offsets), dtype=bool)
    return Episodes(
        np.asarray(info["success"], dtype=bool),
        reached,
        np.asarray(info["collision_free_success"], dtype=bool),
        ret,
        hits,
        frames,
    )


def horizontal_directions(count: int, first=(1.0, 0.0, 0.0)) -> list[np.ndarray]:
    """``count`` unit vectors in the horizontal plane, 360/count degrees apart, the first along ``first``'s heading."""
    start = np.arctan2(first[1], first[0])
    return [np.array([np.cos(start + a), np.sin(start + a), 0.0]) for a in 2 * np.pi * np.arange(count) / count]


FIRST_TRIALS = 10  # the paper's evaluation size: success_rate_10 is the success of the first 10 of the trials


def evaluate_checkpoint(
    path,
    displacements,
    trials: int,
    out_dir,
    video: bool = True,
    direction=(1.0, 0.0, 0.0),
    seed: int | None = None,
    modes=("deterministic",),
    directions: int = 1,
) -> list[dict]:
    """Success rate per mode, displacement (and direction); writes CSV, bar chart and (optionally) an MP4.

    ``modes``: ``deterministic`` (the mean law) and/or ``stochastic`` (the trained noise, seeded), each over
    the same starts. ``directions > 1``: every displacement d > 0 along that many horizontal directions,
    360/directions degrees apart starting at ``direction``'s heading, each from the same starts; a row per
    (mode, d, direction), with the success of all ``trials`` and of the first :data:`FIRST_TRIALS`."""
    modes = list(modes)
    check_eval(modes, trials, directions, displacements, direction)
    direction = np.asarray(direction, dtype=np.float64)
    direction = direction / np.linalg.norm(direction)
    out_dir = files.writable_dir(out_dir)
    state = files.load_checkpoint(path)
    if state["config"]["task"].get("entry_point"):
        return evaluate_parallel_env(path, state, trials, out_dir, seed, modes)
    cfg, policy = load_policy(path)
    seed = cfg.seed + EVAL_SEED_OFFSET if seed is None else seed
    core = make_core(cfg, trials, seed=seed)
    policy.use_team_form(core.graph.neighbor_table()[0])  # the batched core hands over the team's observations
    headings = [direction] if directions == 1 else horizontal_directions(directions, direction)
    rows = []
    for mode in modes:
        generator = torch.Generator().manual_seed(seed) if mode == "stochastic" else None
        for d in tqdm(displacements, desc=f"displacements ({mode})", unit="d", disable=len(displacements) < 2):
            per_d = []
            for heading in headings if float(d) != 0 else headings[:1]:  # d = 0: the same episodes in every direction
                record = video and mode == modes[0] and d == displacements[0] and not per_d
                ep = run_episodes(core, policy, float(d) * heading, seed, record, generator)
                per_d.append(
                    {
                        "mode": mode,
                        "displacement": float(d),
                        "direction_deg": round(float(np.degrees(np.arctan2(heading[1], heading[0]))) % 360, 3),
                        "success_rate": float(ep.success.mean()),
                        "success_rate_10": float(ep.success[:FIRST_TRIALS].mean()),
                        "return": float(ep.returns.mean()),
                        "collisions": float(ep.collisions.mean()),
                        "reached_rate": float(ep.reached.mean()),
                        "collision_free_rate": float(ep.collision_free.mean()),
                        "trials": trials,
                    }
                )
                if record:
                    import imageio.v2 as imageio  # only when a video is asked for

                    imageio.mimwrite(
                        out_dir / "episode.mp4", ep.frames, fps=round(1.0 / core.control_period), macro_block_size=8
                    )
            rows += per_d
            mean = {
                k: float(np.mean([r[k] for r in per_d]))
                for k in ("success_rate", "return", "collisions", "reached_rate")
            }
            tqdm.write(
                f"{mode}, displacement {d:g} m: success {mean['success_rate']:.2f}  return {mean['return']:.2f}  "
                f"collisions {mean['collisions']:.2f}  reached (collisions ignored) {mean['reached_rate']:.2f}"
                + (f"  (mean of {len(per_d)} directions)" if len(per_d) > 1 else "")
            )
    core.close()
    write_csv(out_dir / "eval.csv", rows, list(rows[0]))
    title = f"{cfg.task.name} {cfg.policy.get('label') or cfg.policy.name} n={cfg.n_robots} {cfg.topology.name} seed={cfg.seed}"
    ds = list(dict.fromkeys(r["displacement"] for r in rows))
    plots.success_bars(
        ds,
        {
            mode: [
                float(np.mean([r["success_rate"] for r in rows if r["displacement"] == d and r["mode"] == mode]))
                for d in ds
            ]
            for mode in modes
        },
        out_dir / "success.png",
        title,
    )
    print(
        f"results: {out_dir / 'eval.csv'}\nplot:    {out_dir / 'success.png'}"
        + (f"\nvideo:   {out_dir / 'episode.mp4'}" if video else "")
    )
    return rows


def evaluate_parallel_env(path, state: dict, trials: int, out_dir: Path, seed: int | None, modes) -> list[dict]:
    """A run trained on a third-party PettingZoo env (``task.entry_point``): ``trials`` episodes of its policy
    per mode (the mean law, and/or with ``stochastic`` its exploration noise) at the env's own starts - such an
    env has no displacement option - through the training env (TorchRL's wrapper and the Box action map).
    Return, and success where the env's infos report a ``success`` key."""
    cfg = OmegaConf.create(state["config"])
    seed = cfg.seed + EVAL_SEED_OFFSET if seed is None else seed
    env_info = make_pettingzoo_env(cfg)
    policy = build_policy(
        cfg.policy,
        cfg.exploration,
        env_info.layout,
        env_info.act_dim,
        env_info.action_scale,
        env_info.linear_law,
        n_agents=env_info.n_agents,
    )
    files.restore(policy, state["policy"], path)
    actor = make_actor(policy)
    rows = []
    for mode in modes:
        env_info.env.set_seed(seed)  # the same episodes in every mode
        returns, successes = [], []
        kind = ExplorationType.RANDOM if mode == "stochastic" else ExplorationType.DETERMINISTIC
        with torch.no_grad(), set_exploration_type(kind), acting_threads():
            for _ in tqdm(range(trials), desc=f"episodes ({mode})", unit="ep"):
                td = env_info.env.rollout(env_info.episode_length, actor, break_when_any_done=True)
                returns.append(float(td["next", "agents", "reward"].sum(0).mean()))
                info = td["next", "agents"].get("info", None)
                if info is not None and "success" in info.keys():
                    successes.append(float(info["success"][-1].float().mean()))
        rows.append(
            {
                "mode": mode,
                "displacement": 0.0,
                "success_rate": float(np.mean(successes)) if successes else math.nan,
                "success_rate_10": float(np.mean(successes[:FIRST_TRIALS])) if successes else math.nan,
                "return": float(np.mean(returns)),
                "trials": trials,
            }
        )
        print(
            f"{cfg.task.entry_point} ({mode}): return {rows[-1]['return']:.2f}"
            + (f"  success {rows[-1]['success_rate']:.2f}" if successes else "  (the env reports no success)")
            + "; a third-party env has no displacement option: evaluated where it starts"
        )
    env_info.env.close()
    write_csv(out_dir / "eval.csv", rows, list(rows[0]))
    print(f"results: {out_dir / 'eval.csv'}")
    return rows


def main(argv: list[str]) -> None:
    args = parse_cli(
        EvaluateArgs,
        argv,
        "python -m algos.evaluate checkpoint=PATH [displacements=[0,0.1,0.2,0.5]] "
        "[trials=100] [modes=[deterministic,stochastic]]",
        defaults="eval/default.yaml",
    )
    path = Path(args.checkpoint)
    if not path.is_file():
        raise ConfigError(f"no checkpoint at {path}")
    check_seed(args.seed)
    out_dir = args.out_dir or path.parent.parent / "eval"
    evaluate_checkpoint(
        path,
        list(args.displacements),
        args.trials,
        out_dir,
        args.video,
        list(args.direction),
        args.seed,
        args.modes,
        args.directions,
    )


def cli() -> None:
    """The ``ic-evaluate`` command."""
    exit_on_config_error(lambda: main(sys.argv[1:]))


if __name__ == "__main__":
    cli()
