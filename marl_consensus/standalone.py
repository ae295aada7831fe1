"""A trained consensus controller that runs on a robot with numpy alone.

This file imports nothing but numpy, so :func:`marl_consensus.export.export_controller`
copies it next to the exported weights (``controller.npz``) and a robot runs

    from standalone import ConsensusController
    ctrl = ConsensusController.load("controller.npz")
    u_i = ctrl.act(obs_i)            # obs_i: this robot's flat observation
    u_i = ctrl.act(ctrl.observe(i, x, xdot))   # or built from the team's positions (simulation)

When exported with its task (``algos.execute ... export=true``), ``controller.npz`` also holds what an
integrator needs: ``offsets`` [n, d] (formation offsets c_i), ``action_low``/``action_high`` [d],
``control_period`` (s), the graph (``adjacency`` [n, n]) and each robot's neighbour order
(``neighbor_index``/``neighbor_mask`` [n, K]: slot k of robot i's observation is robot
``neighbor_index[i, k]``). ``examples/integrator.py`` drives a team with it.

The ICNN gradient is the closed form of :class:`marl_consensus.ICNNPotential`
with the normalisation constant grad f(0) precomputed at export:

    grad P(y) = beta [grad f(y) - grad f(0)] + A y,
    u_i   = -grad P(y_i)                                          (eq. 8)
    tau_i = -D xdot_i - sum_{j in N_i} [grad P(y_i) - grad P(y_j)]  (eq. 4)
"""

from __future__ import annotations

import numpy as np


def _softplus(a):
    return np.where(a > 20.0, a, np.log1p(np.exp(np.minimum(a, 20.0))))


def _sigmoid(a):
    return 0.5 * (1.0 + np.tanh(0.5 * a))


class ConsensusController:
    """Closed-form consensus law over an exported ICNN (or quadratic) potential."""

    def __init__(self, arrays: dict):
        self.dim = int(arrays["dim"])
        self.max_degree = int(arrays["max_degree"])
        self.second_order = bool(arrays["second_order"])
        self.relu = bool(arrays["relu"])
        self.quadratic = np.asarray(arrays["quadratic"], dtype=np.float64)  # A, symmetric
        self.beta = float(arrays["beta"])
        self.damping = np.asarray(arrays["damping"], dtype=np.float64)
        self.n_layers = int(arrays["n_layers"])
        self.wx = [np.asarray(arrays[f"wx{k}"], dtype=np.float64) for k in range(self.n_layers)]
        self.bx = [np.asarray(arrays[f"bx{k}"], dtype=np.float64) for k in range(self.n_layers)]
        self.wz = [np.asarray(arrays[f"wz{k}"], dtype=np.float64) for k in range(self.n_layers - 1)]
        self.out = np.asarray(arrays["out"], dtype=np.float64) if self.n_layers else None
        self.grad_f0 = np.asarray(arrays["grad_f0"], dtype=np.float64)
        team = (
            "offsets",
            "action_low",
            "action_high",
            "control_period",
            "adjacency",
            "neighbor_index",
            "neighbor_mask",
        )
        self.team = {k: np.asarray(arrays[k]) for k in team if k in arrays}  # empty when exported without its task

    def observe(self, i: int, x: np.ndarray, xdot: np.ndarray | None = None) -> np.ndarray:
        """Robot i's flat observation from the team's positions x [n, d] (and velocities, second order)."""
        if "neighbor_index" not in self.team:
            raise ValueError("this controller was exported without its task (no neighbour table); build obs yourself")
        index, mask = self.team["neighbor_index"], self.team["neighbor_mask"].astype(np.float64)
        x_hat = np.asarray(x, dtype=np.float64) - self.team["offsets"]
        rel = (x_hat[index] - x_hat[:, None]) * mask[..., None]  # [n, K, d]: every robot's sensing
        parts = [rel[i].ravel(), mask[i]]
        if self.second_order:
            y = -rel.sum(-2)  # each robot's aggregate, communicated to its neighbours
            parts += [np.asarray(xdot, dtype=np.float64)[i], (y[index[i]] * mask[i][:, None]).ravel()]
        return np.concatenate(parts)

    def clip(self, u: np.ndarray) -> np.ndarray:
        """``u`` clipped to the exported action limits (unchanged without them)."""
        if "action_low" not in self.team:
            return u
        return np.clip(u, self.team["action_low"], self.team["action_high"])

    @classmethod
    def load(cls, path) -> ConsensusController:
        with np.load(path) as data:
            return cls({k: data[k] for k in data.files})

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """grad P(y) for y [..., dim]."""
        if self.n_layers == 0:
            return y @ self.quadratic
        pre, z = [], None
        for k in range(self.n_layers):
            a = y @ self.wx[k].T + self.bx[k]
            if z is not None:
                a = a + z @ self.wz[k - 1].T
            pre.append(a)
            z = np.maximum(a, 0.0) if self.relu else _softplus(a)
        upstream = self.out
        grad = np.zeros_like(y)
        for k in range(self.n_layers - 1, -1, -1):
            delta = upstream * ((pre[k] > 0).astype(y.dtype) if self.relu else _sigmoid(pre[k]))
            grad = grad + delta @ self.wx[k]
            if k > 0:
                upstream = delta @ self.wz[k - 1]
        return self.beta * (grad - self.grad_f0) + y @ self.quadratic

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Action from one robot's flat observation (see marl_consensus.observation)."""
        k, d = self.max_degree, self.dim
        obs = np.asarray(obs, dtype=np.float64)
        rel = obs[..., : k * d].reshape(obs.shape[:-1] + (k, d))
        mask = obs[..., k * d : k * d + k]
        y_i = -(rel * mask[..., None]).sum(-2)
        if not self.second_order:
            return -self.gradient(y_i)
        vel = obs[..., k * d + k : k * d + k + d]
        nbr = obs[..., k * d + k + d : 2 * k * d + k + d].reshape(obs.shape[:-1] + (k, d))
        grads = self.gradient(np.concatenate([y_i[..., None, :], nbr], axis=-2))  # one pass for y_i and all y_j
        grad_i, grad_j = grads[..., 0, :], grads[..., 1:, :]
        coupling = ((grad_i[..., None, :] - grad_j) * mask[..., None]).sum(-2)
        return -self.damping * vel - coupling
