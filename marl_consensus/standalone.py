"""A trained consensus controller that runs on a robot with numpy alone.

This file imports nothing but numpy and the standard library, so
:func:`marl_consensus.export.export_controller` copies it next to the exported weights (``controller.npz``)
and a robot runs

    from standalone import ConsensusController
    ctrl = ConsensusController.load("controller.npz")
    u_i = ctrl.act(obs_i)            # obs_i: this robot's flat observation
    u_i = ctrl.act(ctrl.observe(i, x, xdot))   # or built from the team's positions (simulation)
    fast = ConsensusController.load("controller.npz", dtype=np.float32)   # the training precision, faster

    python standalone.py controller.npz     # what it is: task, version, commit, units, frame, messages

``ctrl.metadata`` says what an integration must respect: the observation's fields, the units, the frame
convention (every robot in one frame of shared heading: the learned potential is not rotation invariant),
and for force control the schema of the aggregates ``y_j`` the robots send each other; when exported with its
task (``algos.execute ... export=true``) also the task and its version, the policy and the commits that
trained and exported it. ``ctrl.team`` then holds :data:`TEAM_KEYS`: ``offsets`` [n, d] (formation
offsets c_i), ``action_low``/``action_high`` [d], ``control_period`` (s), the graph (``adjacency`` [n, n])
and each robot's neighbour order (``neighbor_index``/``neighbor_mask`` [n, K]: slot k of robot i's
observation is robot ``neighbor_index[i, k]``). ``examples/integrator.py`` drives a team with it.

The ICNN gradient is the closed form of :class:`marl_consensus.ICNNPotential` with the normalisation
constant grad f(0) precomputed at export:

    grad P(y) = beta [grad f(y) - grad f(0)] + A y,
    u_i   = -grad P(y_i)                                          (eq. 8)
    tau_i = -D xdot_i - sum_{j in N_i} [grad P(y_i) - grad P(y_j)]  (eq. 4)

One action is a few dozen numpy calls on arrays of a few hundred numbers, so their count sets the latency:
every layer's y-term comes from one product, the backward pass and ``A y`` from another, and eq. (4)
evaluates grad P at y_i and all y_j in one pass (``benchmarks/controller_latency.py``).
"""

from __future__ import annotations

import json
import sys

import numpy as np

EXP_CAP = 36.0  # exp's argument is capped where the sigmoid rounds to 1 (softplus then equals its argument)
TEAM_KEYS = ("offsets", "action_low", "action_high", "control_period", "adjacency", "neighbor_index", "neighbor_mask")


class ConsensusController:
    """Closed-form consensus law over an exported ICNN (or quadratic) potential."""

    def __init__(self, arrays: dict, dtype=np.float64):
        self.dtype = np.dtype(dtype)
        if self.dtype not in (np.float32, np.float64):
            raise ValueError(f"dtype must be float32 or float64, got {self.dtype}")
        self.dim = int(arrays["dim"])
        self.max_degree = int(arrays["max_degree"])
        self.second_order = bool(arrays["second_order"])
        self.relu = bool(arrays["relu"])
        self.quadratic = np.asarray(arrays["quadratic"], dtype=self.dtype)  # A, symmetric
        self.beta = float(arrays["beta"])
        self.damping = np.asarray(arrays["damping"], dtype=self.dtype)
        self.n_layers = int(arrays["n_layers"])
        self.wx = [np.asarray(arrays[f"wx{k}"], dtype=self.dtype) for k in range(self.n_layers)]
        self.bx = [np.asarray(arrays[f"bx{k}"], dtype=self.dtype) for k in range(self.n_layers)]
        self.wz = [np.asarray(arrays[f"wz{k}"], dtype=self.dtype) for k in range(self.n_layers - 1)]
        self.out = np.asarray(arrays["out"], dtype=self.dtype) if self.n_layers else None
        self.grad_f0 = np.asarray(arrays["grad_f0"], dtype=self.dtype)
        self.team = {k: np.asarray(arrays[k]) for k in TEAM_KEYS if k in arrays}  # empty when exported without task
        self.metadata = json.loads(str(arrays["metadata"])) if "metadata" in arrays else {}
        # the same law arranged for few numpy calls on contiguous blocks: one column per point y,
        # [delta_0; ..; delta_{K-1}; y; 1], so that W^x_k y + b_k of every layer is one product with its lower part
        # and -grad P = -(beta sum_k W^x_k^T delta_k + A y - beta grad f(0)) one product with all of it
        ends = np.cumsum([0] + [w.shape[0] for w in self.wx])
        self._layers = [slice(int(a), int(b)) for a, b in zip(ends[:-1], ends[1:])]  # layer k's units
        self._width = int(ends[-1])
        self._spaces = {}  # work space per batch shape (_workspace)
        self._back = -np.concatenate(
            [self.quadratic, np.zeros((self.dim, 1), self.dtype)], axis=1
        )  # -A (the linear law)
        if self.n_layers:
            self._front = np.concatenate([np.concatenate(self.wx), np.concatenate(self.bx)[:, None]], axis=1)
            self._wz_t = [w.T.copy() for w in self.wz]
            self._out = self.out[:, None]
            icnn = np.concatenate([self.beta * w for w in self.wx]).T
            self._back = -np.concatenate([icnn, self.quadratic, -self.beta * self.grad_f0[:, None]], axis=1)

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
    def load(cls, path, dtype=np.float64) -> ConsensusController:
        """The controller exported to ``path``, computing in ``dtype``: float64 (the closed form to rounding) or
        float32 (the precision the policy trained in, and faster: ``benchmarks/controller_latency.py``)."""
        with np.load(path) as data:
            return cls({k: data[k] for k in data.files}, dtype)

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """grad P(y) for y [..., dim]."""
        y = np.asarray(y, dtype=self.dtype)
        space = self._workspace(y.shape[:-1], 1)
        space[0][..., self._width : -1, 0] = y
        return -self._descent(*space[:4])[..., 0]

    def _workspace(self, lead: tuple, m: int) -> tuple:
        """Buffers for m points y per sample of batch shape ``lead``: the columns (see ``__init__``), three for
        the layers, the coupling weights. Made once per shape and reused: a controller is not to be shared by
        threads (each robot runs its own)."""
        if (lead, m) not in self._spaces:
            columns = np.empty(lead + (self._width + self.dim + 1, m), self.dtype)
            columns[..., -1, :] = 1.0
            layers = [np.empty(lead + (self._width, m), self.dtype) for _ in range(3)]
            self._spaces[lead, m] = (columns, *layers, np.empty(lead + (m, 1), self.dtype))
        return self._spaces[lead, m]

    def _descent(self, columns: np.ndarray, pre: np.ndarray, z: np.ndarray, e: np.ndarray) -> np.ndarray:
        """-grad P [..., d, m] at the m points y held in ``columns``, whose deltas it fills in."""
        if self.n_layers == 0:
            return self._back @ columns
        np.matmul(self._front, columns[..., self._width :, :], out=pre)  # W^x_k y + b_k of every layer
        last = self.n_layers - 1
        for k, units in enumerate(self._layers):
            a, z_k, e_k = pre[..., units, :], z[..., units, :], e[..., units, :]
            if k:
                a += np.matmul(self.wz[k - 1], z[..., self._layers[k - 1], :], out=e_k)  # e_k: scratch until exp
            if self.relu:
                np.maximum(a, 0.0, out=z_k)
                continue
            np.exp(np.minimum(a, EXP_CAP, out=e_k), out=e_k)
            if k < last:  # softplus; the last layer's z does not enter the gradient
                np.maximum(np.log1p(e_k, out=z_k), a, out=z_k)  # = a where exp was capped
        if self.relu:
            slope = pre > 0  # g'(pre): the step
        else:
            slope = np.divide(e, np.add(e, 1.0, out=pre), out=e)  # the sigmoid (pre is spent)
        np.multiply(self._out, slope[..., self._layers[last], :], out=columns[..., self._layers[last], :])
        for k in range(last, 0, -1):  # delta_{k-1} = (W^z_{k-1}^T delta_k) o g'(pre_{k-1}), in its own rows
            below = columns[..., self._layers[k - 1], :]
            np.matmul(self._wz_t[k - 1], columns[..., self._layers[k], :], out=below)
            below *= slope[..., self._layers[k - 1], :]
        return self._back @ columns

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Action from one robot's flat observation (see marl_consensus.observation), or from a batch [..., size]."""
        k, d = self.max_degree, self.dim
        obs = np.asarray(obs, dtype=self.dtype)
        lead = obs.shape[:-1]
        columns, pre, z, e, weights = self._workspace(lead, k + 1 if self.second_order else 1)  # y_i (and y_j)
        y = columns[..., self._width : -1, :]
        rel_t = obs[..., : k * d].reshape(lead + (k, d)).swapaxes(-1, -2)  # [..., d, K]
        mask = obs[..., k * d : k * d + k, None]  # [..., K, 1]
        if not self.second_order:
            np.matmul(rel_t, mask, out=y)
            np.negative(y, out=y)  # y_i = -sum_j mask_j rel_j
            return self._descent(columns, pre, z, e)[..., 0]
        np.negative(mask, out=weights[..., 1:, :])  # weights [sum_j mask_j; -mask]
        np.add.reduce(mask, axis=-2, out=weights[..., 0, :])
        np.matmul(rel_t, weights[..., 1:, :], out=y[..., :1])
        y[..., 1:] = obs[..., k * d + k + d : 2 * k * d + k + d].reshape(lead + (k, d)).swapaxes(-1, -2)
        # -sum_j mask_j (g_i - g_j) = (-g_i) sum_j mask_j - sum_j mask_j (-g_j), with -g the descent
        coupling = self._descent(columns, pre, z, e) @ weights
        return coupling[..., 0] - self.damping * obs[..., k * d + k : k * d + k + d]

    def describe(self) -> str:
        """What this controller is and what an integration must respect: one item a line (a dict's items
        indented below it)."""
        law = "force, eq. (4)" if self.second_order else "velocity, eq. (8)"
        potential = (
            f"ICNN potential, {self.n_layers} {'ReLU' if self.relu else 'softplus'} layers of "
            f"{', '.join(str(w.shape[0]) for w in self.wx)}"
            if self.n_layers
            else "quadratic potential"
        )
        lines = [f"law: {law}, {potential}; d = {self.dim}, up to K = {self.max_degree} neighbours"]
        for key, value in self.metadata.items():
            if isinstance(value, dict):
                lines += [f"{key}:"] + [f"  {k}: {v}" for k, v in value.items()]
            else:
                lines.append(f"{key}: {', '.join(map(str, value)) if isinstance(value, list) else value}")
        team = [f"{k} {v.tolist() if v.ndim == 0 else list(v.shape)}" for k, v in self.team.items()]
        return "\n".join(lines + [f"team: {', '.join(team) if team else 'none (exported without its task)'}"])


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python standalone.py controller.npz")
    print(ConsensusController.load(sys.argv[1]).describe())
