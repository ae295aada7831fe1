"""One episode of every simulation of a batched core under a controller: the episode loop of the displacement
evaluation, decentralised execution and the benchmark scripts, written once.

    episode = rollout(core, act, seed=0, options={"displacement": [0.5, 0, 0]}, tol=0.01)
    episode.success.mean(), episode.returns.mean(), episode.converged

``act(obs) -> actions`` maps the core's observations ``[E, n, obs_dim]`` to actions ``[E, n, act_dim]`` (numpy; a
controller that reads the core's state instead may ignore them). What a script measures beyond the
:class:`Episode` it reads from ``each_step`` (every :class:`Step`, after the core stepped).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass
class Step:
    """Control step ``t`` (1, 2, ...): the ``action`` applied and what the core's ``step`` returned."""

    t: int
    action: np.ndarray
    obs: np.ndarray
    state: np.ndarray
    reward: np.ndarray
    info: dict


@dataclass
class Episode:
    """Per simulation, at the end of the episode: the last step's ``info``, the team return (the mean reward over
    robots, summed over the steps), the collisions counted over the steps, whether the goal was reached (collisions
    ignored), with ``tol`` the first step after which every robot's error stays below it (NaN: never); the steps
    run, their wall time (the reset aside) and the frames of simulation 0 when recorded."""

    info: dict
    returns: np.ndarray
    collisions: np.ndarray
    reached: np.ndarray
    converged: np.ndarray | None
    steps: int
    seconds: float
    frames: list

    @property
    def success(self) -> np.ndarray:
        """The task's success (the goal reached and, where the task asks it, no collision in the episode)."""
        return np.asarray(self.info["success"], dtype=bool)

    @property
    def collision_free(self) -> np.ndarray:
        """The goal reached with no collision in the episode."""
        return np.asarray(self.info["collision_free_success"], dtype=bool)


def rollout(
    core,
    act: Callable[[np.ndarray], np.ndarray],
    seed: int | None = None,
    options: dict | None = None,
    tol: float | None = None,
    record: bool = False,
    until: Callable[[dict], bool] | None = None,
    each_step: Callable[[Step], None] | None = None,
) -> Episode:
    """Reset ``core`` (``seed``, reset ``options``) and step it under ``act`` until every simulation's episode
    ends, or earlier when ``until(info)`` holds (nothing after can change what the caller measures)."""
    obs, _ = core.reset(seed=seed, options=options)
    e = core.num_envs
    returns, collisions = np.zeros(e), np.zeros(e)
    converged = None if tol is None else np.full(e, np.nan)
    frames = [core.render(0)] if record else []
    start = time.perf_counter()
    t = 0
    while t < core.episode_length:
        action = act(obs)
        obs, state, reward, terminated, truncated, info = core.step(action)
        t += 1
        returns += reward.mean(axis=1)
        collisions += np.asarray(info["collisions"]).reshape(e, -1).sum(axis=1)
        if tol is not None:  # the first step of the last stretch below tol
            close = np.all(np.asarray(info["errors"]) < tol, axis=1)
            converged = np.where(np.isnan(converged) & close, t, converged)
            converged = np.where(~close, np.nan, converged)
        if record:
            frames.append(core.render(0))
        if each_step is not None:
            each_step(Step(t, action, obs, state, reward, info))
        if np.all(terminated | truncated) or (until is not None and until(info)):
            break
    seconds = time.perf_counter() - start
    x = core.positions()
    reached = np.asarray(core.achieved(x, x - core.offsets), dtype=bool)
    return Episode(info, returns, collisions, reached, converged, t, seconds, frames)
