"""Slotted-fixture tasks: robot 0 carries a fixture with n-1 slots along one axis.

The shared geometry of ``multi_insertion`` (sockets opening along +x, force
control) and ``multi_placing`` (compartments open from above, +z, velocity
control). In the fixture frame (origin at robot 0, ``a`` the slot axis, ``l``
the two lateral axes):

* the fixture is a block ``a in [-depth - plate, 0]`` whose front face
  ``a = 0`` holds a grid of square slots (pitch ``pitch``, half-width
  ``h = item_width / 2 + clearance / 2``, i.e. ``clearance`` is hole width
  minus item width), closed at ``a = -depth`` by a plate;
* robot ``i >= 1`` carries an axis-aligned box item (length ``item_length``
  along ``a``, square cross-section ``item_width``); its position ``x_i`` is
  the item's leading face (the tip that enters the slot);
* offsets: ``c_0 = 0`` and ``c_i`` = slot ``i``'s centre at depth
  ``goal_depth`` below the face, so consensus ``x^_i = x^_0`` is "every item
  in its slot"; the error of eq. (9) is ``e_i = ||x^_i - x^_0||`` (``e_0 = 0``).

Slide joints never rotate a body, so all geoms stay axis-aligned and contacts
are classified exactly with box overlap tests (1 mm tolerance for MuJoCo's
soft contacts):

* collision = two items touching, or an item touching the fixture anywhere
  but inside its own slot channel (its side, back, another slot; with
  ``face_contact=False`` also the front face / rim). ``info['collisions']``
  counts the colliding items and item pairs in this step;
* success = every item inside its own channel deeper than ``success_depth``
  at the current step, and no collision in the episode.

Starts: robot 0 at the origin; each item tip in its own cell of a jittered
3-D grid in front of the face (tips 3 to 37 cm out along the axis, laterally
up to 12 cm beyond the fixture's edges; neighbouring items at least 2 cm
apart). A straight-line approach from there arrives obliquely: it lands on
the face or a rim instead of entering the slot, or cuts the fixture's edge;
only an approach that aligns first gets in.

:meth:`SlottedFixtureEnv.scripted_actions` is the hand-written reference
(privileged: it reads the true positions): items beside or behind the fixture
first leave its footprint sideways and come round to the front, then move to
its own standoff height (one level per robot, so lateral moves do not
cross), align laterally there, and move along the slot axis into the slot
once every lower-indexed item is inside its slot or aligned over it (so no
item still crosses the column below). An item
whose axial path is blocked by another steps outwards (higher index) or
waits (lower index).
"""

from __future__ import annotations

from functools import cached_property

import mujoco
import numpy as np

from pz_envs.core import BatchedMultiRobotEnv, mjcf, robot_actuators, robot_body, sample_cells

TOL = 1e-3
JITTER = 0.02
COLOURS = ("0.85 0.3 0.25", "0.25 0.5 0.85", "0.3 0.7 0.35", "0.9 0.7 0.2", "0.6 0.35 0.75")


class SlottedFixtureEnv(BatchedMultiRobotEnv):
    """Base class of the fixture tasks; subclasses fix ``axis`` and the geometry."""

    dim = 3
    axis: int = 0
    face_contact: bool = True
    fixture_defaults = {
        "clearance": 1e-3,
        "item_length": 0.08,
        "item_width": 0.02,
        "pitch": 0.08,
        "depth": 0.04,
        "plate": 0.01,
        "goal_depth": 0.03,
        "success_depth": 0.02,
        "mass": 1.0,
        "v_max": 0.5,
        "f_max": 10.0,
        "kv": 50.0,
        "friction": 0.5,
    }

    # ---------------------------------------------------------------- geometry
    @cached_property  # fixed at construction; read on every step
    def lateral(self) -> tuple[int, int]:
        return tuple(k for k in range(3) if k != self.axis)

    @cached_property
    def grid(self) -> tuple[int, int]:
        """(columns along lateral axis 0, rows along lateral axis 1) of the slot grid."""
        k = self.n_robots - 1
        cols = int(np.ceil(np.sqrt(k)))
        return cols, int(np.ceil(k / cols))

    @cached_property
    def slot_centres(self) -> np.ndarray:
        """Lateral centres ``[n-1, 2]`` of the slots, robot-major."""
        cols, rows = self.grid
        p = self.config["pitch"]
        k = np.arange(self.n_robots - 1)
        return np.stack([(k % cols - (cols - 1) / 2) * p, (k // cols - (rows - 1) / 2) * p], axis=1)

    @property
    def half_extent(self) -> np.ndarray:
        """Lateral half-extents ``[2]`` of the fixture's face."""
        return np.array(self.grid, dtype=np.float64) * self.config["pitch"] / 2

    @property
    def hole(self) -> float:
        """Slot half-width ``h``."""
        return self.config["item_width"] / 2 + self.config["clearance"] / 2

    def _vec(self, along: float, lat0: float, lat1: float) -> np.ndarray:
        v = np.zeros(3)
        v[self.axis], v[self.lateral[0]], v[self.lateral[1]] = along, lat0, lat1
        return v

    def _box(self, lo: np.ndarray, hi: np.ndarray, rgba: str, extra: str = "") -> str:
        centre, half = (lo + hi) / 2, (hi - lo) / 2
        return (
            f'<geom type="box" pos="{" ".join(f"{v:.6f}" for v in centre)}" '
            f'size="{" ".join(f"{v:.6f}" for v in half)}" rgba="{rgba}" {extra}/>'
        )

    def fixture_geoms(self) -> str:
        """Walls around every slot cell, solid filler cells, and the closing plate."""
        c = self.config
        p, h, d, rgba = c["pitch"], self.hole, c["depth"], "0.55 0.55 0.6 1"
        cols, rows = self.grid
        out = []
        for k in range(cols * rows):
            u = (k % cols - (cols - 1) / 2) * p
            v = (k // cols - (rows - 1) / 2) * p
            if k >= self.n_robots - 1:
                out.append(self._box(self._vec(-d, u - p / 2, v - p / 2), self._vec(0, u + p / 2, v + p / 2), rgba))
                continue
            for lo, hi in (
                ((u - p / 2, v - p / 2), (u - h, v + p / 2)),
                ((u + h, v - p / 2), (u + p / 2, v + p / 2)),
                ((u - h, v - p / 2), (u + h, v - h)),
                ((u - h, v + h), (u + h, v + p / 2)),
            ):
                out.append(self._box(self._vec(-d, *lo), self._vec(0, *hi), rgba))
        e = self.half_extent
        out.append(self._box(self._vec(-d - c["plate"], -e[0], -e[1]), self._vec(-d, e[0], e[1]), rgba))
        return "".join(out)

    def item_geoms(self, i: int) -> str:
        c = self.config
        w, L = c["item_width"] / 2, c["item_length"]
        colour = COLOURS[(i - 1) % len(COLOURS)]
        hand = self._vec(L + 0.015, 0, 0)
        return self._box(self._vec(0, -w, -w), self._vec(L, w, w), f"{colour} 1") + (
            f'<geom type="sphere" size="0.015" pos="{" ".join(map(str, hand))}" rgba=".2 .2 .2 1" '
            'contype="0" conaffinity="0"/>'
        )

    def build_model(self):
        c = self.config
        bodies = robot_body(0, 3, self.fixture_geoms(), c["mass"], 0.01) + "".join(
            robot_body(i, 3, self.item_geoms(i), c["mass"], 0.01) for i in range(1, self.n_robots)
        )
        actuators = robot_actuators(self.n_robots, 3, self.control, c["v_max"], c["f_max"], c["kv"])
        reach = float(self.half_extent.max()) + 0.25
        eye = self._vec(1.4 * reach, -1.2 * reach, 0.9 * reach)
        camera = (
            f'<camera name="overview" mode="targetbody" target="robot0" '
            f'pos="{" ".join(f"{v:.3f}" for v in eye)}"/>'
        )
        xml = mjcf(self.name, self.timestep, bodies, actuators, camera)
        spec = mujoco.MjSpec.from_string(xml)
        for geom in spec.geoms:
            geom.friction[0] = c["friction"]
            geom.solref = [2 * self.timestep, 1.0]
        return spec.compile()

    # ------------------------------------------------------------- task API
    def goal_offsets(self):
        out = np.zeros((self.n_robots, 3))
        out[1:, self.axis] = -self.config["goal_depth"]
        out[1:, list(self.lateral)] = self.slot_centres
        return out

    def sample_positions(self, rng, m):
        c = self.config
        L, w = c["item_length"], c["item_width"]
        step_a, step_l = L + 2 * JITTER + 0.02, w + 2 * JITTER + 0.03
        e = self.half_extent + 0.12
        ticks_a = np.arange(0.05, 0.4, step_a)  # tips >= 3 cm in front of the face
        ticks_l = [np.arange(-e[k], e[k] + 1e-9, step_l) for k in range(2)]
        cells = np.stack(np.meshgrid(ticks_a, *ticks_l, indexing="ij"), axis=-1).reshape(-1, 3)
        tips = sample_cells(rng, m, self.n_robots - 1, cells, JITTER)
        x = np.zeros((m, self.n_robots, 3))
        x[:, 1:, self.axis] = tips[..., 0]
        x[:, 1:, list(self.lateral)] = tips[..., 1:]
        return x

    def errors(self, xh):
        return np.linalg.norm(xh - xh[:, :1], axis=-1)

    def _frame(self, x):
        """Items' tips in the fixture frame: along-axis ``[E, n-1]`` and lateral ``[E, n-1, 2]``."""
        r = x[:, 1:] - x[:, :1]
        return r[..., self.axis], r[..., list(self.lateral)]

    def _in_channel(self, lat):
        return (np.abs(lat - self.slot_centres) <= self.hole - self.config["item_width"] / 2 + TOL).all(axis=-1)

    def achieved(self, x, xh):
        along, lat = self._frame(x)
        return (self._in_channel(lat) & (along < -self.config["success_depth"])).all(axis=1)

    def count_collisions(self, x):
        c = self.config
        L, w, d = c["item_length"], c["item_width"], c["depth"] + c["plate"]
        along, lat = self._frame(x)
        touches = (
            (along < TOL)
            & (along + L > -d - TOL)
            & (np.abs(lat) < self.half_extent + w / 2 + TOL).all(axis=-1)
        )
        allowed = self._in_channel(lat)
        if self.face_contact:
            allowed = allowed | (along > -TOL)
        hits = (touches & ~allowed).sum(axis=1)
        i, j = np.triu_indices(self.n_robots - 1, k=1)
        pair = (np.abs(along[:, i] - along[:, j]) < L + TOL) & (
            np.abs(lat[:, i] - lat[:, j]) < w + TOL
        ).all(axis=-1)
        return hits + pair.sum(axis=1)

    # ------------------------------------------------------ reference controller
    def scripted_actions(self, kp: float = 100.0, kd: float = 20.0) -> np.ndarray:
        """Hand-written approach-shaping controller, actions ``[E, n, 3]``.

        Velocity control: ``u_i = kp / kd (T_i - r_i)`` (robot 0 still);
        force control: ``tau_i = kp (T_i - r_i) - kd (xdot_i - xdot_0)``,
        ``tau_0 = -kd xdot_0``; ``T_i`` is the current waypoint in the fixture
        frame and ``r_i = x_i - x_0``.
        """
        c = self.config
        x, v = self.positions(), self.velocities()
        along, lat = self._frame(x)
        slot, L, w = self.slot_centres, c["item_length"], c["item_width"]
        k = np.arange(self.n_robots - 1)
        standoff = 0.03 + (L + 0.03) * k
        clear = self.half_extent + w / 2 + 0.03
        outside = (np.abs(lat) > clear).any(axis=-1)
        front = along > -TOL
        level = np.abs(along - standoff) < 0.01
        aligned = (np.abs(lat - slot) < 0.6 * (self.hole - w / 2)).all(axis=-1)
        inside = self._in_channel(lat) & (along < 0.01)
        settled = inside & (along < 0) | front & aligned
        turn = np.concatenate([np.ones_like(settled[:, :1]), np.cumprod(settled, axis=1)[:, :-1]], axis=1) > 0
        insert = inside | front & aligned & turn
        # waypoints: insert -> the goal; in front -> the own standoff height,
        # then over the slot; beside the fixture -> straight to the front;
        # behind it -> sideways out of its footprint
        target_a = np.where(insert, -c["goal_depth"], np.where(front | outside, standoff, along))
        out_axis = np.argmax(np.abs(lat) / self.half_extent, axis=-1)[..., None] == np.arange(2)
        direction = np.where(lat >= 0, 1.0, -1.0) * out_axis
        sideways = np.where(out_axis, direction * 1.2 * clear, lat)
        axial = ~insert & (outside | front & ~level)
        target_l = np.where((insert | front & level)[..., None], slot, np.where(axial[..., None], lat, sideways))
        # an axial move with another item in its column: the higher index
        # steps outwards, the lower one waits
        lo, hi = np.minimum(along, target_a)[..., None], np.maximum(along, target_a)[..., None]
        column = (np.abs(lat[:, :, None] - lat[:, None]) < w + 0.01).all(axis=-1)
        ahead = column & (along[:, None] > lo - L - 0.01) & (along[:, None] < hi + L + 0.01) & (k[:, None] != k)
        axial_or_in = axial | insert & ~inside
        step_out = axial_or_in & ~insert & (ahead & (k[None, :] < k[:, None])).any(axis=-1)
        wait = axial_or_in & ahead.any(axis=-1) & ~step_out
        target_a = np.where(step_out | wait, along, target_a)
        target_l = np.where(step_out[..., None], lat + direction * (w + 0.03), target_l)
        err = np.zeros_like(x[:, 1:])
        err[..., self.axis] = target_a - along
        err[..., list(self.lateral)] = target_l - lat
        u = np.zeros_like(x)
        if self.control == "velocity":
            u[:, 1:] = kp / kd * err
        else:
            u[:, 1:] = kp * err - kd * (v[:, 1:] - v[:, :1])
            u[:, 0] = -kd * v[:, 0]
        return np.clip(u, self.action_low, self.action_high)
