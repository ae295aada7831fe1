"""Reference controllers: the untrained linear consensus law and the tasks' hand-written scripted controllers.

:func:`linear_consensus` is the untrained baseline every task reports, computed from the observation alone
(decentralised): with ``P(y) = 1/2 |y|^2`` the first-order law (8) is ``u_i = -k y_i`` and the second-order
law (4) is ``tau_i = -D xdot_i - k sum_{j in N_i} (y_i - y_j)``, where ``y_i = sum_{j in N_i} (x^_i - x^_j)
= -sum_j rel_ij``; a task's :class:`LinearLaw` holds its (k, D).

The scripted controllers are privileged (they read the true positions) and show that a task can be solved:
``benchmarks/task_success.py`` needs them to succeed >= 0.9 where a cell is a learning benchmark.

:func:`slotted_fixture_sequence` (``multi_insertion``, ``multi_placing``) is a state machine per item ``i``,
in the fixture frame (``a`` along the slot axis, ``l`` lateral; robot 0 holds still):

1. **approach** - an item beside or behind the fixture leaves its footprint sideways, then comes round
   to the front;
2. **standoff** - in front of the face it moves along ``a`` to its own standoff height
   ``0.03 + (L + 0.03) k`` (one level per item, so lateral moves never cross);
3. **align** - at its level it moves laterally until it is over its slot;
4. **insert** - once every lower-indexed item is inside its slot or aligned over it (its turn), it moves
   along ``a`` to the goal depth.

An item whose axial path is blocked by another item in its column steps outwards (the higher index) or
waits (the lower one). Gains: velocity control ``u_i = k_p / k_d (T_i - r_i)``, force control
``tau_i = k_p (T_i - r_i) - k_d (xdot_i - xdot_0)`` and ``tau_0 = -k_d xdot_0``, with ``T_i`` the current
waypoint and ``r_i = x_i - x_0``.

:func:`align_then_insert` (``insertion``) and :func:`over_then_down` (``placing``) are the two-phase versions
for the Franka tasks.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from marl_consensus import ObservationLayout
from marl_consensus.observation import own_aggregate


class LinearLaw(NamedTuple):
    """The untrained linear consensus law of a task: gain k (P = k/2 |y|^2) and damping D (force control)."""

    gain: float
    damping: float


def linear_consensus(obs: np.ndarray, layout: ObservationLayout, gain: float = 1.0, damping: float = 2.0) -> np.ndarray:
    """Actions ``[..., n, d]`` of the linear consensus law from observations ``[..., n, obs_dim]``."""
    f = layout.split(obs)
    mask = f["mask"][..., None]
    y = own_aggregate(f["rel"] * mask)
    if not layout.second_order:
        return -gain * y
    y_nbr = f["nbr_aggregate"] * mask
    return -damping * f["vel"] - gain * (mask.sum(axis=-2) * y - y_nbr.sum(axis=-2))


def slotted_fixture_sequence(env, k_p: float = 100.0, k_d: float = 20.0) -> np.ndarray:
    """The slotted-fixture state machine (module docstring): actions ``[E, n, 3]`` of ``env``, a
    :class:`pz_envs.fixtures.SlottedFixtureEnv`."""
    c, tol = env.config, env.contact_tolerance
    x, v = env.positions(), env.velocities()
    along, lat = env.fixture_frame(x)  # [E, n-1], [E, n-1, 2]
    slot, length, width = env.slot_centres, c["item_length"], c["item_width"]
    k = np.arange(env.n_robots - 1)
    standoff_height = 0.03 + (length + 0.03) * k
    clear = env.half_extent + width / 2 + 0.03
    beside = (np.abs(lat) > clear).any(axis=-1)  # outside the fixture's footprint
    in_front = along > -tol
    at_level = np.abs(along - standoff_height) < 0.01
    over_slot = (np.abs(lat - slot) < 0.6 * (env.hole - width / 2)).all(axis=-1)
    in_slot = env.in_channel(lat) & (along < 0.01)
    settled = in_slot & (along < 0) | in_front & over_slot
    its_turn = np.concatenate([np.ones_like(settled[:, :1]), np.cumprod(settled, axis=1)[:, :-1]], axis=1) > 0
    # the phases, one per item
    insert = in_slot | in_front & over_slot & its_turn
    align = ~insert & in_front & at_level
    standoff = ~insert & (
        beside | in_front & ~at_level
    )  # an axial move to the own level (from beside: round the front)
    approach = ~(insert | align | standoff)  # behind the face, inside the footprint: out sideways
    out_axis = np.argmax(np.abs(lat) / env.half_extent, axis=-1)[..., None] == np.arange(2)
    outwards = np.where(lat >= 0, 1.0, -1.0) * out_axis
    target_a = np.where(insert, -c["goal_depth"], np.where(approach, along, standoff_height))
    target_l = np.where(
        (insert | align)[..., None],
        slot,
        np.where(standoff[..., None], lat, np.where(out_axis, outwards * 1.2 * clear, lat)),
    )
    # an axial move with another item in its column: the higher index steps outwards, the lower one waits
    lo, hi = np.minimum(along, target_a)[..., None], np.maximum(along, target_a)[..., None]
    column = (np.abs(lat[:, :, None] - lat[:, None]) < width + 0.01).all(axis=-1)
    ahead = column & (along[:, None] > lo - length - 0.01) & (along[:, None] < hi + length + 0.01) & (k[:, None] != k)
    moving = standoff | insert & ~in_slot
    step_out = moving & ~insert & (ahead & (k[None, :] < k[:, None])).any(axis=-1)
    wait = moving & ahead.any(axis=-1) & ~step_out
    target_a = np.where(step_out | wait, along, target_a)
    target_l = np.where(step_out[..., None], lat + outwards * (width + 0.03), target_l)
    err = np.zeros_like(x[:, 1:])
    err[..., env.axis] = target_a - along
    err[..., list(env.lateral)] = target_l - lat
    u = np.zeros_like(x)
    if env.control == "velocity":
        u[:, 1:] = k_p / k_d * err
    else:
        u[:, 1:] = k_p * err - k_d * (v[:, 1:] - v[:, :1])
        u[:, 0] = -k_d * v[:, 0]
    return np.clip(u, env.action_low, env.action_high)


def align_then_insert(env, depth: float, k_p: float = 300.0, k_d: float = 40.0, aligned: float = 0.002) -> np.ndarray:
    """``insertion``: forces ``[E, n, 3]``; robot 0 holds still, robot ``i`` drives its error
    ``e_i = x_i - c_i - x_0`` to ``(0, s_i (depth + 0.02), 0)`` (its tip 2 cm in front of its socket) until its
    peg is within ``aligned`` of the socket axis (**align**), then to 0 (**insert**)."""
    e = env.positions() - env.offsets
    e = e - e[:, :1]
    v = env.velocities()
    lateral = np.linalg.norm(e[..., [0, 2]], axis=-1)
    side = np.sign(env.offsets[:, 1])
    target = np.zeros_like(e)
    target[..., 1] = np.where(lateral > aligned, side * (depth + 0.02), 0.0)
    force = k_p * (target - e) - k_d * v
    force[:, 0] = -k_d * v[:, 0]
    return np.clip(force, env.action_low, env.action_high)


def over_then_down(env, k_p: float = 3.0, hover: float = 0.08, above: float = 0.01) -> np.ndarray:
    """``placing``: velocities ``[E, n, 3]``; robot 0 holds still, robot ``i`` drives its error
    ``e_i = x_i - c_i - x_0`` to ``(0, 0, hover)`` until it is within ``above`` of the spot over its goal
    (**over**), then to 0 (**down**)."""
    e = env.positions() - env.offsets
    e = e - e[:, :1]
    target = np.zeros_like(e)
    target[..., 2] = np.where(np.linalg.norm(e[..., :2], axis=-1) > above, hover, 0.0)
    u = k_p * (target - e)
    u[:, 0] = 0.0
    return np.clip(u, env.action_low, env.action_high)
