"""Displacement evaluation (the paper's Figure 4 protocol, with more trials).

``python -m algos.evaluate checkpoint=runs/<run>/checkpoints/last.pt displacements=[0,0.1,0.2,0.5] trials=100``

Rebuilds the task and the policy from the checkpoint (a built-in task from the registry; a user's task or a
PettingZoo env only from the ``task_module=`` or ``entry_point=`` given again here), runs ``trials``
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

import imageio_ffmpeg
import numpy as np
import torch
from omegaconf import MISSING
from torchrl.envs.utils import ExplorationType, set_exploration_type
from tqdm import tqdm

from algos import files, plots
from algos.config import (
    ConfigError,
    EvalConfig,
    as_config_error,
    check_boolean,
    check_eval,
    check_seed,
    checkpoint_config,
    exit_on_config_error,
    label_of,
    parse_cli,
)
from algos.envs import action_scale, make_core, make_pettingzoo_env
from algos.files import write_csv
from algos.policy import Policy, build_policy, make_actor
from pz_envs.memory import check_fits, observation_bytes
from pz_envs.rollout import Episode, rollout

EVAL_SEED_OFFSET = 10_000  # evaluation starts are drawn apart from every training iteration's


@dataclass
class EvaluateArgs(EvalConfig):  # the evaluation config (algos/conf/eval/default.yaml) and what names the run
    checkpoint: str = MISSING
    out_dir: str | None = None  # None: <run_dir>/eval
    seed: int | None = None  # None: the run's seed + EVAL_SEED_OFFSET
    task_module: str | None = None  # a user's task: its module, as the checkpoint records it (never imported from it)
    entry_point: str | None = None  # a PettingZoo env: its entry point, likewise


def core_policy(cfg, core, neighbor_index=None) -> Policy:
    """The (untrained) policy of ``cfg`` for ``core``'s observation layout, actions and team; with
    ``neighbor_index`` in the team form. Load a checkpoint's ``policy`` weights into it."""
    scale = action_scale(core.action_low, core.action_high)
    return build_policy(
        cfg.policy, cfg.exploration, core.layout, core.act_dim, scale, core.linear_law, neighbor_index, core.n_robots
    )


def load_policy(path: str | Path, task_module: str | None = None):
    """``(config, policy)`` of a checkpoint of a batched task: its :class:`~algos.policy.Policy` in the per-robot
    form. A user's task needs its module named again (``task_module``; :func:`algos.config.checkpoint_config`)."""
    state = files.load_checkpoint(path)
    cfg = batched_config(state, path, task_module)
    return cfg, trained_policy(state, cfg, path)


def batched_config(state: dict, path, task_module: str | None = None):
    """The config of a checkpoint whose task has a batched core (:func:`algos.config.checkpoint_config`); a
    third-party PettingZoo env's is refused in one line."""
    task = state["config"].get("task")
    if isinstance(task, dict) and task.get("entry_point"):
        raise ConfigError(
            f"{path} is of a third-party PettingZoo env (task.entry_point={task['entry_point']!r}): it has no batched "
            f"core, so no team size, graph or channel to change; evaluate it with python -m algos.evaluate"
        )
    return checkpoint_config(state["config"], path, task_module)


def trained_policy(state: dict, cfg, path) -> Policy:
    """The checkpoint's trained policy for the task of ``cfg``, per robot, in evaluation mode."""
    core = make_core(cfg, 1)
    policy = core_policy(cfg, core)
    files.restore(policy, state["policy"], path)
    core.close()
    return policy.eval()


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
) -> Episode:
    """One episode of every simulation of ``core`` (:func:`pz_envs.rollout.rollout`): the mean law, or with a
    ``generator`` the policy's trained noise (one episode noise per simulation)."""
    stochastic = generator is not None
    episode_noise = policy.draw_episode_noise(core.num_envs, generator) if stochastic else None

    def act(obs: np.ndarray) -> np.ndarray:
        return policy.act(torch.from_numpy(obs), stochastic, generator, episode_noise).numpy()

    return rollout(core, act, seed, {"displacement": displacement}, record=record)


def horizontal_directions(count: int, first=(1.0, 0.0, 0.0)) -> list[np.ndarray]:
    """``count`` unit vectors in the horizontal plane, 360/count degrees apart, the first along ``first``'s heading."""
    start = np.arctan2(first[1], first[0])
    return [np.array([np.cos(start + a), np.sin(start + a), 0.0]) for a in 2 * np.pi * np.arange(count) / count]


def check_settings_fit(core, displacements, direction, trials: int, video: bool) -> None:
    """What the displacement evaluation will ask of ``core``'s task, checked before it runs (and, with
    ``evaluate=true``, before training): no vertical direction on a planar task, no team moved beyond the
    core's bound, ``trials`` simulations that fit in memory, and a video that can be rendered and written."""
    direction = np.asarray(direction, dtype=np.float64)
    if core.dim == 2 and direction[2] != 0:
        raise ConfigError(
            f"direction {direction.tolist()} has a vertical part, but task '{core.name}' is planar: give [dx, dy, 0]"
        )
    with as_config_error():
        for d in displacements:
            core.displacement({"displacement": float(d) * direction / np.linalg.norm(direction)})
        check_fits(
            observation_bytes(trials, core.n_robots, core.graph.max_degree, core.dim),
            f"evaluating {trials} trials of {core.n_robots} robots",
            "lower trials",
        )
    if video:
        try:
            core.render(0)
            imageio_ffmpeg.get_ffmpeg_exe()
        except Exception as err:  # no EGL / GL context, no ffmpeg: each fails in its own way
            raise ConfigError(
                f"video=true, but no video can be made here ({type(err).__name__}: {first_line(err)}); "
                f"pass video=false or install the rendering libraries (README, Install)"
            ) from None
        finally:
            core.close()


def first_line(err: Exception) -> str:
    return (str(err).strip().splitlines() or [""])[0][:160]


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
    task_module: str | None = None,
    entry_point: str | None = None,
    progress: bool = True,
) -> list[dict]:
    """Success rate per mode, displacement (and direction); writes CSV, bar chart and (optionally) an MP4;
    ``progress=False`` prints result lines only, no bars (a sweep's jobs, side by side).

    ``modes``: ``deterministic`` (the mean law) and/or ``stochastic`` (the trained noise, seeded), each over
    the same starts. ``directions > 1``: every displacement d > 0 along that many horizontal directions,
    360/directions degrees apart starting at ``direction``'s heading, each from the same starts; a row per
    (mode, d, direction), with the success of all ``trials`` and of the first :data:`FIRST_TRIALS`. A user's task
    or a PettingZoo env is built only from the module or entry point named here again, equal to the checkpoint's
    (:func:`algos.config.checkpoint_config`)."""
    modes = list(modes)
    check_eval(modes, trials, directions, displacements, direction)
    check_boolean("video", video)
    direction = np.asarray(direction, dtype=np.float64)
    direction = direction / np.linalg.norm(direction)
    out_dir = files.writable_dir(out_dir)
    state = files.load_checkpoint(path)
    cfg = checkpoint_config(state["config"], path, task_module, entry_point)
    if cfg.task.entry_point:
        return evaluate_parallel_env(path, state, cfg, trials, out_dir, seed, modes, progress)
    policy = trained_policy(state, cfg, path)
    seed = cfg.seed + EVAL_SEED_OFFSET if seed is None else seed
    core = make_core(cfg, trials, seed=seed)
    check_settings_fit(core, displacements, direction, trials, video)
    policy.use_team_form(core.graph.neighbor_table()[0])  # the batched core hands over the team's observations
    headings = [direction] if directions == 1 else horizontal_directions(directions, direction)
    rows = []
    for mode in modes:
        generator = torch.Generator().manual_seed(seed) if mode == "stochastic" else None
        bars = progress and len(displacements) > 1
        for d in tqdm(displacements, desc=f"displacements ({mode})", unit="d", disable=not bars):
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
    title = f"{cfg.task.name} {label_of(cfg.policy)} n={cfg.n_robots} {cfg.topology.name} seed={cfg.seed}"
    plots.success_bars(rows, out_dir / "success.png", title)
    print(
        f"results: {out_dir / 'eval.csv'}\nplot:    {out_dir / 'success.png'}"
        + (f"\nvideo:   {out_dir / 'episode.mp4'}" if video else "")
    )
    return rows


def evaluate_parallel_env(
    path, state: dict, cfg, trials: int, out_dir: Path, seed: int | None, modes, progress: bool = True
) -> list[dict]:
    """A run trained on a third-party PettingZoo env (``task.entry_point``, named again by the caller): ``trials``
    episodes of its policy per mode (the mean law, and/or with ``stochastic`` its exploration noise) at the env's
    own starts - such an env has no displacement option - through the training env (TorchRL's wrapper and the
    Box action map). Return, and success where the env's infos report a ``success`` key."""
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
            for _ in tqdm(range(trials), desc=f"episodes ({mode})", unit="ep", disable=not progress):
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
        "[trials=100] [modes=[deterministic,stochastic]] [task_module=MODULE | entry_point=MODULE:FUNCTION]",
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
        args.task_module,
        args.entry_point,
    )


def cli() -> None:
    """The ``ic-evaluate`` command."""
    exit_on_config_error(lambda: main(sys.argv[1:]))


if __name__ == "__main__":
    cli()
