"""Low-level control of a Franka team, batched over ``[E, n]`` arms in numpy.

Kinematics come from the DH model itself (:func:`pz_envs.franka.forward_kinematics`), evaluated
at the current ``qpos``: the tool centre point ``x_i`` (the consensus coordinate), its rotation
``R_i`` and its geometric Jacobian ``J_i = [J_p; J_r]`` over the robot's joints - for a mobile
base the planar slides and yaw come first, then the seven arm joints.

Two controllers turn the policy's task-space command into joint commands, holding the initial
tool orientation ``R*`` through the rotation error ``e_o = 1/2 sum_k R[:, k] x R*[:, k]``:

* :func:`dls_velocity` (first-order law, eq. 8): damped least squares
  ``qdot = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1 [u; k_o e_o]`` plus a posture term in the null
  space of ``J``, scaled into the joint velocity limits.
* :func:`impedance_torque` (second-order law, eq. 4): operational-space impedance
  ``tau = J_p^T F + J_r^T (k_r e_o - d_r omega) + N^T (k_n (q_0 - q) - d_n qdot)`` with the
  gravity term ``g(q)`` of eq. (4) compensated in the engine (body ``gravcomp``), clipped to the
  joint torque limits.
"""

from __future__ import annotations

import numpy as np

from pz_envs.franka import HAND_YAW, Q_HIGH, Q_LOW, TAU_MAX, TCP_OFFSET, dh_transform, forward_kinematics


def rotation_z(yaw) -> np.ndarray:
    """``Rz(yaw)`` as ``[..., 4, 4]`` homogeneous transforms."""
    yaw = np.asarray(yaw, dtype=float)
    c, s = np.cos(yaw), np.sin(yaw)
    t = np.zeros(yaw.shape + (4, 4))
    t[..., 0, 0], t[..., 0, 1], t[..., 1, 0], t[..., 1, 1] = c, -s, s, c
    t[..., 2, 2] = t[..., 3, 3] = 1.0
    return t


def translation(p) -> np.ndarray:
    p = np.asarray(p, dtype=float)
    t = np.broadcast_to(np.eye(4), p.shape[:-1] + (4, 4)).copy()
    t[..., :3, 3] = p
    return t


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis (numpy's ``cross`` without its axis bookkeeping)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def orientation_error(rot: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rotation vector taking ``rot`` to ``target`` (small angles): ``1/2 sum_k r_k x r*_k``."""
    return 0.5 * cross(np.swapaxes(rot, -1, -2), np.swapaxes(target, -1, -2)).sum(axis=-2)


class TeamKinematics:
    """World kinematics of ``n`` arms in each of ``E`` simulations.

    ``base`` ``[E, n, 4, 4]``: world pose of each robot's base body (pedestal or platform before
    its joints); ``mount`` ``[3]``: link 0 in the platform frame; ``mobile``: whether each robot's
    first three joints are the platform's slide x, slide y and yaw.
    """

    _tcp = dh_transform(0.0, TCP_OFFSET, 0.0, HAND_YAW)

    def __init__(self, base: np.ndarray, mobile: bool, mount=(0.0, 0.0, 0.0)):
        self.base = np.asarray(base, dtype=float)
        self.mobile = bool(mobile)
        self.mount = translation(np.asarray(mount, dtype=float))
        self.nq = 10 if mobile else 7

    def link0(self, q: np.ndarray) -> np.ndarray:
        """World pose of link 0 ``[E, n, 4, 4]`` from the robots' joint positions ``q [E, n, nq]``."""
        if not self.mobile:
            return self.base
        slide = np.zeros(q.shape[:-1] + (3,))
        slide[..., :2] = q[..., :2]
        return self.base @ translation(slide) @ rotation_z(q[..., 2]) @ self.mount

    def tcp(self, q: np.ndarray):
        """TCP position ``[E, n, 3]``, rotation ``[E, n, 3, 3]`` and Jacobian ``[E, n, 6, nq]``."""
        root = self.link0(q)
        frames = root[..., None, :, :] @ forward_kinematics(q[..., -7:])
        tool = frames[..., -1, :, :] @ self._tcp
        p, rot = tool[..., :3, 3], tool[..., :3, :3]
        z, o = frames[..., :7, :3, 2], frames[..., :7, :3, 3]
        jp = cross(z, p[..., None, :] - o)
        jr = z
        if self.mobile:
            axes = self.base[..., :3, :3]
            ez = np.broadcast_to(axes[..., :, 2], p.shape)
            yaw_p = cross(ez, p - root[..., :3, 3])
            jp = np.concatenate(
                [axes[..., :, 0][..., None, :], axes[..., :, 1][..., None, :], yaw_p[..., None, :], jp], axis=-2
            )
            jr = np.concatenate([np.zeros(p.shape[:-1] + (2, 3)), ez[..., None, :], jr], axis=-2)
        jac = np.concatenate([np.swapaxes(jp, -1, -2), np.swapaxes(jr, -1, -2)], axis=-2)
        return p, rot, jac


def damped_pinv_apply(jac: np.ndarray, v: np.ndarray, damping: float, weight: np.ndarray | None = None) -> np.ndarray:
    """``W^-1 J^T (J W^-1 J^T + damping^2 I)^-1 v`` for batched ``J [..., m, k]``, ``v [..., m]``."""
    jw = jac if weight is None else jac / weight
    gram = jw @ np.ascontiguousarray(np.swapaxes(jac, -1, -2)) + damping**2 * np.eye(jac.shape[-2])
    return np.einsum("...mk,...m->...k", jw, np.linalg.solve(gram, v[..., None])[..., 0])


def dls_velocity(
    jac: np.ndarray,
    u: np.ndarray,
    e_o: np.ndarray,
    q: np.ndarray,
    q_posture: np.ndarray,
    *,
    k_o: float,
    k_posture: float,
    damping: float,
    weight: np.ndarray,
    qdot_max: np.ndarray,
) -> np.ndarray:
    """Joint velocities realising TCP velocity ``u`` while holding orientation (eq. 8's actuator).

    The posture term ``k_posture (q_posture - q)`` is projected onto the null space of ``J``, and
    the result is scaled (direction kept) so that every ``|qdot_k| <= qdot_max_k``.
    """
    v = np.concatenate([u, k_o * e_o], axis=-1)
    qdot = damped_pinv_apply(jac, v, damping, weight)
    posture = k_posture * (q_posture - q)
    qdot += posture - damped_pinv_apply(jac, np.einsum("...mk,...k->...m", jac, posture), damping, weight)
    scale = np.max(np.abs(qdot) / qdot_max, axis=-1, keepdims=True)
    return qdot / np.maximum(scale, 1.0)


def impedance_torque(
    jac: np.ndarray,
    qdot: np.ndarray,
    force: np.ndarray,
    e_o: np.ndarray,
    q: np.ndarray,
    q_posture: np.ndarray,
    *,
    k_r: float,
    d_r: float,
    k_n: float,
    d_n: float,
    damping: float,
) -> np.ndarray:
    """Joint torques applying TCP force ``force`` with orientation stiffness (eq. 4's actuator).

    Gravity ``g(q)`` is compensated by the engine; the posture torque acts in the null space
    ``N^T = I - J^T J#^T`` of the task, with ``J#`` the damped pseudo-inverse.
    """
    jp, jr = jac[..., :3, :], jac[..., 3:, :]
    omega = np.einsum("...mk,...k->...m", jr, qdot)
    wrench_r = k_r * e_o - d_r * omega
    tau = np.einsum("...mk,...m->...k", jp, force) + np.einsum("...mk,...m->...k", jr, wrench_r)
    posture = k_n * (q_posture - q) - d_n * qdot
    # N^T posture = posture - J^T (J#^T posture), J#^T = (J J^T + d^2 I)^-1 J
    gram = jac @ np.ascontiguousarray(np.swapaxes(jac, -1, -2)) + damping**2 * np.eye(6)
    task = np.linalg.solve(gram, np.einsum("...mk,...k->...m", jac, posture)[..., None])[..., 0]
    tau += posture - np.einsum("...mk,...m->...k", jac, task)
    return np.clip(tau, -TAU_MAX, TAU_MAX)


def inverse_kinematics(
    kin: TeamKinematics,
    q: np.ndarray,
    target_p: np.ndarray,
    target_rot: np.ndarray,
    iterations: int = 30,
    damping: float = 1e-3,
) -> np.ndarray:
    """Arm joints reaching TCP pose (``target_p``, ``target_rot``) by damped Newton steps from ``q``.

    Platform joints (mobile robots) stay where they are; arm joints stay within their limits.
    """
    q = np.array(q, dtype=float)
    for _ in range(iterations):
        p, rot, jac = kin.tcp(q)
        err = np.concatenate([target_p - p, orientation_error(rot, target_rot)], axis=-1)
        q[..., -7:] += damped_pinv_apply(jac[..., -7:], err, damping)
        q[..., -7:] = np.clip(q[..., -7:], Q_LOW, Q_HIGH)
    return q
