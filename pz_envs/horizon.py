"""Time that fits the graph: a cell's gain scale and episode length from its Laplacian and its starts.

Consensus converges in time ~ 1 / lambda_2 - but only the part of the start error that lies in the slow modes
needs that long: a ring whose starts only swap neighbours converges at the rate of its fast modes. So the
horizon is computed from the graph's spectrum *and* the task's start distribution, as the time the untrained
linear law needs on the starts. In the Laplacian's eigenbasis (``L = V diag(lambda) V^T``) the linear law's
start error evolves mode by mode, ``x^(t) = V diag(h(lambda, t)) V^T x^_0``, with

* first order (eq. 8, ``u = -k L x^``): ``h = exp(-k lambda t)``;
* second order (eq. 4, ``xdd = -D xd - k L^2 x^``, unit mass, starting at rest): the response of the damped
  oscillator ``s^2 + D s + k lambda^2``, ``h = (s_1 e^{s_2 t} - s_2 e^{s_1 t}) / (s_1 - s_2)``.

``T_lin`` is the first time after which the ``quantile`` (0.99) over ``HORIZON_STARTS`` sampled starts of the
largest per-robot error ``max_i ||x^_i(t) - mean_j x^_j(t)||`` stays below the tolerance. A task's episode is
``slack * T_lin + T_travel`` (``horizon_slack``, a class attribute: how much slower than the isotropic law its
in-class oracle may be, e.g. the eigenvalue ratio of a shaped quadratic; ``T_travel``, :meth:`GraphTimed.travel_time`:
the time a task's speed limit adds, 0 without one), in control periods, at least ``min_steps``.
One formula for every graph: the complete graph (every ``lambda_m = n``) gets a short episode, a path whose
starts excite its slow modes a long one.

The gain is the classic step-size rule of discrete-time consensus (Olfati-Saber et al., 2007): a step
``x <- x - eps L x`` is stable for ``eps < 1 / Delta`` (Delta the largest degree); with control period ``dt``
the first-order gain is ``k = step / (Delta dt)``, and the second-order stiffness ``k = (step / (Delta dt))^2``
(the fastest mode's natural frequency ``sqrt(k) lambda_max <= 2 step / dt``).
"""

from __future__ import annotations

import math

import numpy as np

from marl_consensus import Graph
from pz_envs.controllers import LinearLaw

HORIZON_SEED = 2**31 - 1  # the start sample of the formula: fixed, apart from every seed an episode uses
HORIZON_STARTS = 300
GRID = 120  # geometric time grid of the search, from one control period to MAX_STEPS
MAX_STEPS = 100_000


def consensus_gain(graph: Graph, control_period: float, step: float, order: int = 1) -> float:
    """The linear law's gain on ``graph``: ``step / (Delta dt)``, squared for the second-order law's stiffness."""
    k = step / (graph.max_degree * control_period)
    return k if order == 1 else k * k


def mode_response(eigenvalues: np.ndarray, t: np.ndarray, gain: float, damping: float | None = None) -> np.ndarray:
    """``h(lambda, t)`` ``[T, n]``: each mode's share of its start error left at times ``t`` (module docstring)."""
    lam, t = np.asarray(eigenvalues, dtype=np.float64)[None], np.asarray(t, dtype=np.float64)[:, None]
    if damping is None:
        return np.exp(-gain * lam * t)
    root = np.sqrt((damping**2 - 4 * gain * lam**2).astype(np.complex128))
    root = np.where(np.abs(root) < 1e-9, 1e-9, root)  # a critically damped mode: the limit of distinct roots
    s1, s2 = (-damping + root) / 2, (-damping - root) / 2
    return ((s1 * np.exp(s2 * t) - s2 * np.exp(s1 * t)) / (s1 - s2)).real


def consensus_time(
    graph: Graph,
    start_errors: np.ndarray,
    tol: float,
    gain: float,
    control_period: float,
    damping: float | None = None,
    quantile: float = 0.99,
) -> float:
    """``T_lin`` (module docstring) in seconds for starts ``x^_0`` ``[M, n, d]``; ``inf`` beyond ``MAX_STEPS``."""
    lam, vec = np.linalg.eigh(graph.laplacian)
    coeff = np.einsum("im,kid->kmd", vec, start_errors)  # [M, n, d]
    coeff[:, 0] = 0.0  # the zero mode (the team's centroid) never needs to converge
    t = control_period * np.geomspace(1, MAX_STEPS, GRID)
    h = mode_response(lam, t, gain, damping)  # [T, n]
    err = np.stack(
        [
            np.linalg.norm(np.einsum("im,km,kmd->kid", vec, h[j][None], coeff), axis=-1).max(axis=1)
            for j in range(len(t))
        ]
    )  # [T, M]
    above = np.flatnonzero(np.quantile(err, quantile, axis=1) >= tol)
    if above.size == 0:
        return float(t[0])
    return float(t[above[-1] + 1]) if above[-1] + 1 < len(t) else math.inf


def fastest_damping(
    graph: Graph, start_errors: np.ndarray, tol: float, gain: float, control_period: float, points: int = 8
) -> float:
    """The single damping D that makes the second-order linear law converge fastest on these starts (the
    smallest ``T_lin`` over ``points`` values between critical damping of the slowest and of the fastest mode,
    ``2 sqrt(k) lambda_2`` to ``2 sqrt(k) lambda_max``): one D cannot suit every mode of a sparse graph, and this
    is the best compromise the untrained law can make."""
    lam = np.linalg.eigvalsh(graph.laplacian)
    candidates = (
        2 * np.sqrt(gain) * np.geomspace(lam[1], lam[-1], points)
        if lam[-1] > lam[1] * 1.001
        else [2 * np.sqrt(gain) * lam[1]]
    )
    times = [consensus_time(graph, start_errors, tol, gain, control_period, damping=d) for d in candidates]
    return float(candidates[int(np.argmin(times))])


def episode_steps(seconds: float, control_period: float, slack: float, min_steps: int, travel: float = 0.0) -> int:
    """``slack * seconds + travel`` in control periods, rounded up, at least ``min_steps``."""
    if not math.isfinite(seconds):
        raise ValueError(f"the linear law does not converge within {MAX_STEPS} control periods on these starts")
    return max(int(min_steps), int(math.ceil((slack * seconds + travel) / control_period)))


class GraphTimed:
    """A task whose untrained law and episode length follow from its graph and its starts (module docstring).

    Mixed into a :class:`~pz_envs.core.BatchedMultiRobotEnv` subclass that sets ``gain_step``, ``horizon_slack``,
    ``min_steps`` and has a ``config["tolerance"]``; its ``__init__`` calls :meth:`fit_time_to_graph` after the
    core's. Both values are computed once per (task class, control, graph, config) and cached.
    """

    gain_step: float = 0.2
    horizon_slack: float = 4.0
    min_steps: int = 40
    _cache: dict[tuple, float] = {}

    def travel_time(self) -> float:
        """Seconds added to the episode for a task with a speed limit (the distance its starts must cover at that
        speed, ``pz_envs.docking``); 0 for a task without one."""
        return 0.0

    def fit_time_to_graph(self, episode_length: int | None) -> None:
        """Set ``linear_law`` from the graph and, unless the caller gave one, ``episode_length``."""
        self.linear_law = self.graph_law()
        if episode_length is None:
            self.episode_length = self.graph_horizon()

    @property
    def order(self) -> int:
        """1 for the first-order law (8), 2 for the force law (4)."""
        return 2 if self.control == "force" else 1

    def _cached(self, what: str, compute):
        key = (
            what,
            type(self).__qualname__,
            self.control,
            self.graph.adjacency.tobytes(),
            tuple(sorted(self.config.items())),
        )
        if key not in GraphTimed._cache:
            GraphTimed._cache[key] = compute()
        return GraphTimed._cache[key]

    def horizon_starts(self) -> np.ndarray:
        """The formula's start errors ``x^_0`` ``[HORIZON_STARTS, n, d]`` (a fixed sample, apart from every seed)."""
        return self.sample_positions(np.random.default_rng(HORIZON_SEED), HORIZON_STARTS) - self.offsets

    def graph_law(self) -> LinearLaw:
        """The untrained law: gain :func:`consensus_gain`; force control: the :func:`fastest_damping`."""
        k = consensus_gain(self.graph, self.control_period, self.gain_step, self.order)
        if self.order == 1:
            return LinearLaw(gain=k, damping=0.0)
        tol = self.config["tolerance"]
        damping = self._cached(
            "damping", lambda: fastest_damping(self.graph, self.horizon_starts(), tol, k, self.control_period)
        )
        return LinearLaw(gain=k, damping=damping)

    def graph_horizon(self) -> int:
        """Episode steps: ``horizon_slack`` x ``T_lin`` of the untrained law + :meth:`travel_time`, at least
        ``min_steps``."""

        def steps():
            law, damping = self.linear_law, self.linear_law.damping if self.order == 2 else None
            seconds = consensus_time(
                self.graph, self.horizon_starts(), self.config["tolerance"], law.gain, self.control_period, damping
            )
            return episode_steps(seconds, self.control_period, self.horizon_slack, self.min_steps, self.travel_time())

        return self._cached("steps", steps)
