"""The project's own Franka Panda, written from public kinematic facts, and scenes of n of them.

Every link frame is the frame of the modified (Craig) Denavit-Hartenberg convention,

    T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i) TransZ(d_i),

so a body's ``pos`` is ``(a, -d sin alpha, d cos alpha)`` and its ``quat`` is ``RotX(alpha)``, and
the joint turns about the body's z axis. :func:`forward_kinematics` evaluates the same product in
numpy; the test suite checks the compiled model against it. Collision geometry is capsules along
the links (analytic capsule-capsule and capsule-box contacts) and boxes for the hand; each link's
inertia is that of its collision capsule carrying the published link mass.

Scenes: :func:`scene_xml` composes ``n`` arms, each on a fixed pedestal or on a holonomic
(planar x, y, yaw) Ridgeback-like base, each holding an object rigidly in its closed hand.
Contact bits: robot ``i``'s geoms have contype ``1 << i`` and collide with every other robot and
with the floor, never with themselves (an arm's own links and its held object overlap by design).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# modified DH (a_{i-1}, d_i, alpha_{i-1}) of joints 1..7 and the flange
DH = np.array(
    [
        [0.0, 0.333, 0.0],
        [0.0, 0.0, -np.pi / 2],
        [0.0, 0.316, np.pi / 2],
        [0.0825, 0.0, np.pi / 2],
        [-0.0825, 0.384, -np.pi / 2],
        [0.0, 0.0, np.pi / 2],
        [0.088, 0.0, np.pi / 2],
    ]
)
FLANGE_D = 0.107
Q_LOW = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
Q_HIGH = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
QDOT_MAX = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
TAU_MAX = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
LINK_MASS = np.array([0.6298, 4.9707, 0.6469, 3.2286, 3.5879, 1.2259, 1.6666, 0.7355])  # links 0..7
HAND_MASS = 0.73
HAND_YAW = -np.pi / 4  # the hand is mounted on the flange turned by -45 degrees about z
TCP_OFFSET = 0.1034  # flange to the centre between the closed fingertips
FLOOR_BIT = 1 << 8  # contact bit of the floor; robot i uses bit i
Q_HOME = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
TOOL_DOWN = np.diag([1.0, -1.0, -1.0])  # tool rotation at Q_HOME in the base frame: pointing down

# collision capsules per link (body frame): (from, to, radius)
_CAPSULES = {
    0: [((0, 0, 0.06), (0, 0, 0.14), 0.07)],
    1: [((0, 0, -0.19), (0, 0, -0.06), 0.06)],
    2: [((0, 0, -0.06), (0, 0, 0.06), 0.06), ((0, 0, 0), (0, -0.16, 0), 0.06)],
    3: [((0, 0, -0.16), (0, 0, -0.06), 0.06), ((0, 0, 0), (0.0825, 0, 0), 0.055)],
    4: [((0, 0, -0.05), (0, 0, 0.05), 0.055), ((0, 0, 0), (-0.0825, 0, 0), 0.055)],
    5: [((0, 0, -0.31), (0, 0, -0.02), 0.05)],
    6: [((0, 0, -0.05), (0, 0, 0.04), 0.05), ((0, 0, 0), (0.088, 0, 0), 0.045)],
    7: [((0, 0, -0.04), (0, 0, 0.08), 0.045)],
}


def dh_transform(a, d, alpha, q) -> np.ndarray:
    """Modified-DH link transforms ``RotX(alpha) TransX(a) RotZ(q) TransZ(d)``, ``[..., 4, 4]``
    (all arguments broadcast)."""
    a, d, alpha, q = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, d, alpha, q)))
    cq, sq, ca, sa = np.cos(q), np.sin(q), np.cos(alpha), np.sin(alpha)
    t = np.zeros(q.shape + (4, 4))
    t[..., 0, 0], t[..., 0, 1], t[..., 0, 3] = cq, -sq, a
    t[..., 1, 0], t[..., 1, 1], t[..., 1, 2], t[..., 1, 3] = sq * ca, cq * ca, -sa, -sa * d
    t[..., 2, 0], t[..., 2, 1], t[..., 2, 2], t[..., 2, 3] = sq * sa, cq * sa, ca, ca * d
    t[..., 3, 3] = 1.0
    return t


_CA, _SA = np.cos(DH[:, 2]), np.sin(DH[:, 2])


def forward_kinematics(q) -> np.ndarray:
    """Link frames 1..7 and the flange in the arm's base frame: ``[..., 8, 4, 4]`` for ``q [..., 7]``
    (the product of :func:`dh_transform` over the table, with the table's constants hoisted)."""
    q = np.asarray(q, dtype=float)
    cq, sq = np.cos(q), np.sin(q)
    links = np.zeros(q.shape + (4, 4))
    links[..., 0, 0], links[..., 0, 1], links[..., 0, 3] = cq, -sq, DH[:, 0]
    links[..., 1, 0], links[..., 1, 1], links[..., 1, 2], links[..., 1, 3] = sq * _CA, cq * _CA, -_SA, -_SA * DH[:, 1]
    links[..., 2, 0], links[..., 2, 1], links[..., 2, 2], links[..., 2, 3] = sq * _SA, cq * _SA, _CA, _CA * DH[:, 1]
    links[..., 3, 3] = 1.0
    frames = np.empty(q.shape[:-1] + (8, 4, 4))
    frames[..., 0, :, :] = links[..., 0, :, :]
    for i in range(1, 7):
        np.matmul(frames[..., i - 1, :, :], links[..., i, :, :], out=frames[..., i, :, :])
    frames[..., 7, :, :] = frames[..., 6, :, :]
    frames[..., 7, :3, 3] += FLANGE_D * frames[..., 6, :3, 2]
    return frames


def tcp_pose(q) -> np.ndarray:
    """The tool centre point (between the closed fingertips) in the arm's base frame, ``[..., 4, 4]``."""
    hand = dh_transform(0.0, TCP_OFFSET, 0.0, np.full(np.shape(q)[:-1], HAND_YAW))
    return forward_kinematics(q)[..., -1, :, :] @ hand


def _quat_x(alpha: float) -> tuple[float, float, float, float]:
    return (np.cos(alpha / 2), np.sin(alpha / 2), 0.0, 0.0)


def _quat_z(yaw: float) -> tuple[float, float, float, float]:
    return (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))


def _vec(v) -> str:
    return " ".join(f"{float(x):.10g}" for x in v)


def _capsule_volume(fromto, radius) -> float:
    length = np.linalg.norm(np.subtract(fromto[1], fromto[0]))
    return np.pi * radius**2 * length + 4.0 / 3.0 * np.pi * radius**3


@dataclass(frozen=True)
class Robot:
    """One arm of a scene: where its base stands and what its closed hand holds.

    ``held`` is MJCF geom elements in the held object's frame, which sits at the TCP turned by
    ``held_quat`` relative to the hand, e.g. ``'<geom type="box" size=".02 .02 .02"/>'``; they
    join the hand's body, which makes the grasp rigid; their mass and inertia follow from their
    shapes at ``held_density`` (kg/m^3). ``mobile`` puts the arm on a holonomic base.
    """

    base_pos: tuple[float, float]
    base_yaw: float = 0.0
    mobile: bool = False
    held: tuple[str, ...] = ()
    held_density: float = 1000.0
    held_quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class BaseSpec:
    """The Ridgeback-like platform: box half-sizes, mass, arm mount height."""

    half_size: tuple[float, float, float] = (0.48, 0.40, 0.14)
    mass: float = 135.0
    mount: tuple[float, float, float] = (0.0, 0.0, 0.28)


def arm_xml(i: int, contype: int, conaffinity: int, robot: Robot) -> str:
    """Links 0..7 and the hand of robot ``i`` as nested MJCF bodies (names ``r{i}_link{k}``)."""
    p = f"r{i}_"

    def geoms(k: int) -> str:
        caps = _CAPSULES[k]
        volume = sum(_capsule_volume((a, b), r) for a, b, r in caps)
        # link 0 rests on its mount: it never touches the floor
        aff = conaffinity if k > 0 else conaffinity & ~FLOOR_BIT
        return "".join(
            f'<geom class="link" fromto="{_vec(a)} {_vec(b)}" size="{r}" '
            f'mass="{LINK_MASS[k] * _capsule_volume((a, b), r) / volume:.6g}" '
            f'contype="{contype}" conaffinity="{aff}"/>'
            for a, b, r in caps
        )

    hand = (
        f'<body name="{p}hand" pos="0 0 {FLANGE_D}" quat="{_vec(_quat_z(HAND_YAW))}" gravcomp="1">'
        f'<geom class="link" type="box" size="0.03 0.095 0.03" pos="0 0 0.035" mass="{HAND_MASS}" '
        f'contype="{contype}" conaffinity="{conaffinity}"/>'
        + "".join(
            f'<geom class="link" type="box" size="0.01 0.011 0.022" pos="0 {s * 0.023:.4f} {TCP_OFFSET - 0.02:.4f}" '
            f'mass="0.015" contype="{contype}" conaffinity="{conaffinity}"/>'
            for s in (-1, 1)
        )
        + f'<site name="{p}tcp" pos="0 0 {TCP_OFFSET}" size="0.005"/>'
        + (
            f'<body name="{p}held" pos="0 0 {TCP_OFFSET}" quat="{_vec(robot.held_quat)}" gravcomp="1">'
            + "".join(
                g.replace(
                    "<geom ",
                    f'<geom class="held" density="{robot.held_density}" contype="{contype}" conaffinity="{conaffinity}" ',
                    1,
                )
                for g in robot.held
            )
            + "</body>"
            if robot.held
            else ""
        )
        + "</body>"
    )
    body = hand
    for k in range(7, 0, -1):
        a, d, alpha = DH[k - 1]
        pos = (a, -d * np.sin(alpha), d * np.cos(alpha))
        body = (
            f'<body name="{p}link{k}" pos="{_vec(pos)}" quat="{_vec(_quat_x(alpha))}" gravcomp="1">'
            f'<joint name="{p}joint{k}" class="arm" range="{Q_LOW[k - 1]} {Q_HIGH[k - 1]}"/>'
            f"{geoms(k)}{body}</body>"
        )
    return f'<body name="{p}link0">{geoms(0)}{body}</body>'


def robot_bits(i: int, n: int) -> tuple[int, int]:
    """(contype, conaffinity) of robot ``i``: collide with the other robots and the floor."""
    others = sum(1 << j for j in range(n) if j != i)
    return 1 << i, others | FLOOR_BIT


def robot_xml(i: int, n: int, robot: Robot, base: BaseSpec) -> str:
    """Robot ``i`` on its pedestal or holonomic base, at ``robot.base_pos`` turned by ``base_yaw``."""
    contype, conaffinity = robot_bits(i, n)
    arm = arm_xml(i, contype, conaffinity, robot)
    x, y = robot.base_pos
    if not robot.mobile:
        return f'<body name="r{i}_base" pos="{x} {y} 0" quat="{_vec(_quat_z(robot.base_yaw))}">{arm}</body>'
    hx, hy, hz = base.half_size
    return (
        f'<body name="r{i}_base" pos="{x} {y} 0" quat="{_vec(_quat_z(robot.base_yaw))}">'
        f'<joint name="r{i}_base_x" type="slide" axis="1 0 0" class="base"/>'
        f'<joint name="r{i}_base_y" type="slide" axis="0 1 0" class="base"/>'
        f'<joint name="r{i}_base_yaw" type="hinge" axis="0 0 1" class="base"/>'
        f'<geom type="box" size="{hx} {hy} {hz}" pos="0 0 {hz}" mass="{base.mass}" rgba=".25 .25 .28 1" '
        f'contype="{contype}" conaffinity="{conaffinity & ~FLOOR_BIT}"/>'
        f'<body name="r{i}_mount" pos="{_vec(base.mount)}">{arm}</body></body>'
    )


@dataclass(frozen=True)
class Scene:
    """Physics options of a scene: timestep, solver and contact softness (see FRANKA.md)."""

    timestep: float
    iterations: int = 50
    ls_iterations: int = 20
    impratio: float = 1.0
    solref: tuple[float, float] = (0.02, 1.0)
    solimp: tuple[float, float, float] = (0.9, 0.95, 0.001)
    margin: float = 0.0
    noslip: int = 0
    actuators: tuple[str, ...] = field(default_factory=tuple)
    sensors: tuple[str, ...] = field(default_factory=tuple)
    camera: tuple[tuple[float, float, float], tuple[float, float, float]] = ((2.9, -2.2, 2.2), (0.0, 0.0, 0.4))


def look_at(eye, target) -> str:
    """MJCF ``xyaxes`` of a camera at ``eye`` looking at ``target`` with the world z up."""
    forward = np.subtract(target, eye) / np.linalg.norm(np.subtract(target, eye))
    right = np.cross(forward, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    return _vec(np.concatenate([right, np.cross(right, forward)]))


def scene_xml(robots: list[Robot], scene: Scene, base: BaseSpec = BaseSpec()) -> str:
    """MJCF of ``len(robots)`` arms with their held objects, a floor, light and camera."""
    n = len(robots)
    bodies = "".join(robot_xml(i, n, r, base) for i, r in enumerate(robots))
    return f"""<mujoco model="franka_team">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{scene.timestep}" iterations="{scene.iterations}" ls_iterations="{scene.ls_iterations}"
          impratio="{scene.impratio}" noslip_iterations="{scene.noslip}" cone="elliptic" integrator="implicitfast">
    <flag warmstart="enable"/>
  </option>
  <size memory="8M"/>
  <visual><global offwidth="960" offheight="720"/><quality shadowsize="2048"/></visual>
  <default>
    <geom solref="{_vec(scene.solref)}" solimp="{_vec(scene.solimp)}" margin="{scene.margin}" condim="3" friction="0.6 0.005 0.0001"/>
    <default class="link"><geom type="capsule" rgba=".92 .92 .95 1"/></default>
    <default class="held"><geom rgba=".85 .45 .15 1"/></default>
    <default class="arm"><joint type="hinge" axis="0 0 1" damping="2" armature="0.1"/></default>
    <default class="base"><joint damping="50" armature="1"/></default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".82 .84 .86" rgb2=".72 .74 .77" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0.5 0 3" dir="0 0 -1" diffuse=".8 .8 .8" castshadow="true"/>
    <geom name="floor" type="plane" size="5 5 0.05" material="grid" contype="{FLOOR_BIT}" conaffinity="0"/>
    <camera name="overview" pos="{_vec(scene.camera[0])}" xyaxes="{look_at(*scene.camera)}"/>
    {bodies}
  </worldbody>
  <actuator>{"".join(scene.actuators)}</actuator>
  <sensor>{"".join(scene.sensors)}</sensor>
</mujoco>"""
