"""MJCF builders and start-geometry helpers shared by the tasks (the batched env is :mod:`pz_envs.core`).

Light robots (:func:`robot_body`, :func:`robot_actuators`; :func:`planar_discs` for a team of discs) are bodies on ``dim`` slide joints named
``robot{i}_x``, ``robot{i}_y`` (, ``robot{i}_z``) at the world origin, so that their slide coordinates are
their world positions; :func:`mjcf` wraps a world body and actuators into a document with gravity off
(eq. 1 with ``g_i`` compensated). :func:`box` and :func:`box_between` write box geoms; :func:`sample_cells`
draws non-overlapping jittered starts.
"""

from __future__ import annotations

import numpy as np

AXES = "xyz"
PALETTE = ("0.85 0.3 0.25", "0.25 0.5 0.85", "0.3 0.7 0.35", "0.9 0.7 0.2", "0.6 0.35 0.75")  # robot i's colour


def robot_body(i: int, dim: int, geoms: str, mass: float, inertia: float) -> str:
    """MJCF of robot ``i``: a body at the origin on ``dim`` slides carrying ``geoms``."""
    joints = "".join(
        f'<joint name="robot{i}_{AXES[k]}" type="slide" axis="{" ".join("1" if a == k else "0" for a in range(3))}"/>'
        for k in range(dim)
    )
    return (
        f'<body name="robot{i}" pos="0 0 0">{joints}'
        f'<inertial pos="0 0 0" mass="{mass}" diaginertia="{inertia} {inertia} {inertia}"/>'
        f"{geoms}</body>"
    )


def planar_discs(n: int, radius: float, mass: float) -> str:
    """MJCF of ``n`` planar robots, each a sphere of ``radius`` that touches nothing (contacts off) on 2 slides,
    of a solid sphere's inertia, coloured from :data:`PALETTE` in turn."""
    return "".join(
        robot_body(
            i,
            2,
            f'<geom type="sphere" size="{radius}" contype="0" conaffinity="0" rgba="{PALETTE[i % len(PALETTE)]} 1"/>',
            mass,
            0.4 * mass * radius * radius,
        )
        for i in range(n)
    )


def robot_actuators(n: int, dim: int, control: str, v_max: float, f_max: float, kv: float) -> str:
    """MJCF actuators, robot-major then axis: velocity servos or force motors."""
    out = []
    for i in range(n):
        for k in range(dim):
            joint = f"robot{i}_{AXES[k]}"
            if control == "velocity":
                out.append(
                    f'<velocity joint="{joint}" kv="{kv}" ctrlrange="{-v_max} {v_max}" forcerange="{-f_max} {f_max}"/>'
                )
            else:
                out.append(f'<motor joint="{joint}" ctrlrange="{-f_max} {f_max}"/>')
    return "<actuator>" + "".join(out) + "</actuator>"


def mjcf(name: str, timestep: float, worldbody: str, actuators: str, camera: str) -> str:
    """A complete MJCF document: gravity off, implicit-in-velocity integration."""
    return f"""<mujoco model="{name}">
  <option timestep="{timestep}" gravity="0 0 0" integrator="implicitfast"/>
  <visual><global offwidth="640" offheight="480"/><quality shadowsize="0"/></visual>
  <asset><texture type="skybox" builtin="gradient" rgb1=".75 .8 .85" rgb2=".35 .38 .42" width="32" height="32"/></asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    {camera}
    {worldbody}
  </worldbody>
  {actuators}
</mujoco>"""


def box(pos, size, rgba: str | None = None, extra: str = "", fmt: str = ".5g") -> str:
    """A box geom at ``pos`` with half-sizes ``size`` (numbers written with ``fmt``)."""
    colour = f' rgba="{rgba}"' if rgba else ""
    return (
        f'<geom type="box" pos="{" ".join(f"{v:{fmt}}" for v in pos)}" '
        f'size="{" ".join(f"{v:{fmt}}" for v in size)}"{colour}{" " + extra if extra else ""}/>'
    )


def box_between(lo, hi, rgba: str | None = None, extra: str = "", fmt: str = ".6f") -> str:
    """The box geom spanning corners ``lo`` and ``hi``."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    return box((lo + hi) / 2, (hi - lo) / 2, rgba, extra, fmt)


def sample_cells(rng: np.random.Generator, m: int, n: int, centres: np.ndarray, jitter: float) -> np.ndarray:
    """``[m, n, d]`` starts: each robot in a distinct random cell of ``centres`` ``[C, d]``,
    uniformly jittered by up to ``jitter`` per axis (cells far enough apart never overlap)."""
    if centres.shape[0] < n:
        raise ValueError(f"{centres.shape[0]} start cells cannot hold {n} robots")
    cells = np.argsort(rng.random((m, centres.shape[0])), axis=1)[:, :n]
    return centres[cells] + rng.uniform(-jitter, jitter, (m, n, centres.shape[1]))
