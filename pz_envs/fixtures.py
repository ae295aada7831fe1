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

Starts: robot 0 at the origin; with ``starts="grid"`` (the fixture default;
multi_placing) each item tip in its own cell of a jittered 3-D grid in front
of the face shared by all items (by default tips 3 to 37 cm out along the axis,
laterally up to 12 cm beyond the fixture's edges: ``start_far``,
``start_margin``; neighbouring items at least 2 cm apart). A straight-line
approach from there arrives obliquely: it lands on the face or a rim instead of
entering the slot, or cuts the fixture's edge; only an approach that aligns
first gets in; the items' paths cross. ``starts="lanes"`` (multi_insertion
v2) instead starts each item in front of its own slot
(:meth:`SlottedFixtureEnv.lane_positions`).

:meth:`SlottedFixtureEnv.scripted_actions` is the hand-written reference (privileged: it reads the true
positions), the approach -> standoff -> align -> insert state machine of
:func:`pz_envs.controllers.slotted_fixture_sequence`.
"""

from __future__ import annotations

from functools import cached_property

import mujoco
import numpy as np

from pz_envs import controllers
from pz_envs.core import BatchedMultiRobotEnv
from pz_envs.mjcf import box_between, mjcf, robot_actuators, robot_body, sample_cells

TOL = 1e-3  # contact tolerance of the box overlap tests (MuJoCo's soft contacts), m
JITTER = 0.02
STARTS = ("grid", "lanes")  # the start distributions (``starts``)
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
        "start_far": 0.4,  # item tips start between 5 cm (jittered to 3 cm) and this far in front of the face
        "start_margin": 0.12,  # and laterally up to this far beyond the fixture's edges
        "starts": "grid",  # "grid": the cells above, shared by all items; "lanes": each item in front of its own slot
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
                out.append(box_between(self._vec(-d, u - p / 2, v - p / 2), self._vec(0, u + p / 2, v + p / 2), rgba))
                continue
            for lo, hi in (
                ((u - p / 2, v - p / 2), (u - h, v + p / 2)),
                ((u + h, v - p / 2), (u + p / 2, v + p / 2)),
                ((u - h, v - p / 2), (u + h, v - h)),
                ((u - h, v + h), (u + h, v + p / 2)),
            ):
                out.append(box_between(self._vec(-d, *lo), self._vec(0, *hi), rgba))
        e = self.half_extent
        out.append(box_between(self._vec(-d - c["plate"], -e[0], -e[1]), self._vec(-d, e[0], e[1]), rgba))
        return "".join(out)

    def item_geoms(self, i: int) -> str:
        c = self.config
        w, L = c["item_width"] / 2, c["item_length"]
        colour = COLOURS[(i - 1) % len(COLOURS)]
        hand = self._vec(L + 0.015, 0, 0)
        return box_between(self._vec(0, -w, -w), self._vec(L, w, w), f"{colour} 1") + (
            f'<geom type="sphere" size="0.015" pos="{" ".join(map(str, hand))}" rgba=".2 .2 .2 1" '
            'contype="0" conaffinity="0"/>'
        )

    def build_model(self):
        c = self.config
        if c["starts"] not in STARTS:
            raise ValueError(f"unknown starts '{c['starts']}' for task '{self.name}'; valid: {', '.join(STARTS)}")
        bodies = robot_body(0, 3, self.fixture_geoms(), c["mass"], 0.01) + "".join(
            robot_body(i, 3, self.item_geoms(i), c["mass"], 0.01) for i in range(1, self.n_robots)
        )
        actuators = robot_actuators(self.n_robots, 3, self.control, c["v_max"], c["f_max"], c["kv"])
        reach = float(self.half_extent.max()) + 0.25
        eye = self._vec(1.4 * reach, -1.2 * reach, 0.9 * reach)
        camera = (
            f'<camera name="overview" mode="targetbody" target="robot0" pos="{" ".join(f"{v:.3f}" for v in eye)}"/>'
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
        if c["starts"] == "lanes":
            return self.lane_positions(rng, m)
        L, w = c["item_length"], c["item_width"]
        step_a, step_l = L + 2 * JITTER + 0.02, w + 2 * JITTER + 0.03
        e = self.half_extent + c["start_margin"]
        ticks_a = np.arange(0.05, c["start_far"], step_a)  # tips >= 3 cm in front of the face
        ticks_l = [np.arange(-e[k], e[k] + 1e-9, step_l) for k in range(2)]
        cells = np.stack(np.meshgrid(ticks_a, *ticks_l, indexing="ij"), axis=-1).reshape(-1, 3)
        tips = sample_cells(rng, m, self.n_robots - 1, cells, JITTER)
        x = np.zeros((m, self.n_robots, 3))
        x[:, 1:, self.axis] = tips[..., 0]
        x[:, 1:, list(self.lateral)] = tips[..., 1:]
        return x

    def lane_positions(self, rng, m):
        """``starts="lanes"``: item i's tip 5 cm to ``start_far`` in front of the face and laterally inside slot i's
        lane (within ``pitch / 2`` of its centre, 5 mm from the lane's edge), so that no two items' straight paths
        to their slots cross; still off the slot axis by up to ``pitch / 2 - item_width / 2 - 5 mm``."""
        c = self.config
        half = c["pitch"] / 2 - c["item_width"] / 2 - 0.005
        x = np.zeros((m, self.n_robots, 3))
        x[:, 1:, self.axis] = rng.uniform(0.05, c["start_far"], (m, self.n_robots - 1))
        x[:, 1:, list(self.lateral)] = self.slot_centres + rng.uniform(-half, half, (m, self.n_robots - 1, 2))
        return x

    def errors(self, x_hat):
        return np.linalg.norm(x_hat - x_hat[:, :1], axis=-1)

    def fixture_frame(self, x):
        """Items' tips in the fixture frame: along-axis ``[E, n-1]`` and lateral ``[E, n-1, 2]``."""
        r = x[:, 1:] - x[:, :1]
        return r[..., self.axis], r[..., list(self.lateral)]

    contact_tolerance = TOL

    def in_channel(self, lat):
        """Each item's lateral position inside its own slot's channel, ``[E, n-1]`` bool."""
        return (np.abs(lat - self.slot_centres) <= self.hole - self.config["item_width"] / 2 + TOL).all(axis=-1)

    def achieved(self, x, x_hat):
        along, lat = self.fixture_frame(x)
        return (self.in_channel(lat) & (along < -self.config["success_depth"])).all(axis=1)

    def _contacts(self, x):
        """Forbidden item-fixture contacts ``[E, n-1]`` and item-item contacts ``[E, P]`` of the pairs ``(i, j)``."""
        c = self.config
        L, w, d = c["item_length"], c["item_width"], c["depth"] + c["plate"]
        along, lat = self.fixture_frame(x)
        touches = (along < TOL) & (along + L > -d - TOL) & (np.abs(lat) < self.half_extent + w / 2 + TOL).all(axis=-1)
        allowed = self.in_channel(lat)
        if self.face_contact:
            allowed = allowed | (along > -TOL)
        i, j = np.triu_indices(self.n_robots - 1, k=1)
        pair = (np.abs(along[:, i] - along[:, j]) < L + TOL) & (np.abs(lat[:, i] - lat[:, j]) < w + TOL).all(axis=-1)
        return touches & ~allowed, (i, j), pair

    def count_collisions(self, x):
        hits, _, pair = self._contacts(x)
        return hits.sum(axis=1) + pair.sum(axis=1)

    def colliding_items(self, x):
        """Which items are in a collision now ``[E, n-1]`` (per-item success: ``benchmarks/shaped_quadratic.py``)."""
        hits, (i, j), pair = self._contacts(x)
        touching = np.zeros((x.shape[0], self.n_robots - 1, self.n_robots - 1), dtype=bool)
        touching[:, i, j] = touching[:, j, i] = pair
        return hits | touching.any(axis=-1)

    # ------------------------------------------------------ reference controller
    def scripted_actions(self, k_p: float = 100.0, k_d: float = 20.0) -> np.ndarray:
        """The hand-written reference (:func:`pz_envs.controllers.slotted_fixture_sequence`), ``[E, n, 3]``."""
        return controllers.slotted_fixture_sequence(self, k_p, k_d)
