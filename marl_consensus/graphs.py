"""Communication graphs and their Laplacians (paper, section 2.1).

A :class:`Graph` is an undirected, connected graph over ``n`` robots. Its
Laplacian ``L = D - A`` is symmetric positive semi-definite with kernel
``span{1}`` when the graph is connected, which is what every consensus law in
this package relies on.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from marl_consensus.keywords import check_keywords, fits

TOPOLOGIES = ("complete", "ring", "path", "star", "random")
RANDOM_MODELS = ("geometric", "erdos_renyi")


@dataclass(frozen=True)
class Graph:
    """An undirected connected graph given by its 0/1 adjacency matrix."""

    adjacency: np.ndarray
    name: str = "custom"
    _neighbors: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        a = np.asarray(self.adjacency)
        if a.ndim != 2 or a.shape[0] != a.shape[1]:
            raise ValueError(f"adjacency must be a square matrix, got shape {a.shape}")
        n = a.shape[0]
        if n < 2:
            raise ValueError(f"a team needs n >= 2 robots, got n={n}")
        if not np.all((a == 0) | (a == 1)):
            raise ValueError("adjacency entries must be 0 or 1")
        if not np.array_equal(a, a.T):
            raise ValueError("adjacency must be symmetric (the graph is undirected)")
        if np.any(np.diag(a) != 0):
            raise ValueError("adjacency must have a zero diagonal (no self-loops)")
        a = a.astype(np.float64)
        a.setflags(write=False)
        object.__setattr__(self, "adjacency", a)
        if not _is_connected(a):
            raise ValueError(
                f"graph '{self.name}' with n={n} is disconnected: consensus needs a connected graph (Theorem 1)"
            )
        object.__setattr__(self, "_neighbors", tuple(tuple(np.flatnonzero(row).tolist()) for row in a))

    @property
    def n(self) -> int:
        """Number of robots."""
        return self.adjacency.shape[0]

    @property
    def degrees(self) -> np.ndarray:
        """Node degrees |N_i|."""
        return self.adjacency.sum(axis=1)

    @property
    def laplacian(self) -> np.ndarray:
        """Graph Laplacian L = D - A."""
        return np.diag(self.degrees) - self.adjacency

    @property
    def max_degree(self) -> int:
        """Largest |N_i|: the padded length of a robot's neighbour list."""
        return int(self.degrees.max())

    def neighbors(self, i: int) -> tuple[int, ...]:
        """Sorted indices of N_i."""
        return self._neighbors[i]

    def neighbor_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Neighbour indices padded to ``max_degree`` and their mask.

        Returns ``(index [n, K] int, mask [n, K] bool)``; padded slots point at
        the robot itself and are masked out.
        """
        k = self.max_degree
        index = np.tile(np.arange(self.n)[:, None], (1, k))
        mask = np.zeros((self.n, k), dtype=bool)
        for i, nbrs in enumerate(self._neighbors):
            index[i, : len(nbrs)] = nbrs
            mask[i, : len(nbrs)] = True
        return index, mask

    def algebraic_connectivity(self) -> float:
        """lambda_2(L), the second-smallest Laplacian eigenvalue (> 0 iff connected)."""
        return float(np.linalg.eigvalsh(self.laplacian)[1])


def _is_connected(adjacency: np.ndarray) -> bool:
    n = adjacency.shape[0]
    seen = np.zeros(n, dtype=bool)
    seen[0] = True
    frontier = seen.copy()
    while frontier.any():
        frontier = (adjacency[frontier].sum(axis=0) > 0) & ~seen
        seen |= frontier
    return bool(seen.all())


def _complete(n: int) -> np.ndarray:
    return np.ones((n, n)) - np.eye(n)


def _ring(n: int) -> np.ndarray:
    a = np.zeros((n, n))
    i = np.arange(n)
    a[i, (i + 1) % n] = 1
    a[(i + 1) % n, i] = 1
    np.fill_diagonal(a, 0)  # n = 2: the ring is a single edge
    return a


def _path(n: int) -> np.ndarray:
    a = np.zeros((n, n))
    i = np.arange(n - 1)
    a[i, i + 1] = a[i + 1, i] = 1
    return a


def _star(n: int) -> np.ndarray:
    a = np.zeros((n, n))
    a[0, 1:] = a[1:, 0] = 1
    return a


def _random(
    n: int,
    rng: np.random.Generator,
    model: str = "geometric",
    radius: float | None = None,
    p: float | None = None,
    max_tries: int = 1000,
) -> np.ndarray:
    if model not in RANDOM_MODELS:
        raise ValueError(f"unknown random graph model '{model}'; valid: {', '.join(RANDOM_MODELS)}")
    own, other = ("radius", "p") if model == "geometric" else ("p", "radius")
    if {"radius": radius, "p": p}[other] is not None:
        raise ValueError(f"random graph model '{model}' takes {own}, not {other}")
    if model == "geometric":
        # connectivity threshold of the unit-square geometric graph is ~sqrt(log n / (pi n))
        radius = radius if radius is not None else min(1.5, 2.0 * np.sqrt(np.log(n) / (np.pi * n)) + 0.1)
        if radius <= 0:
            raise ValueError(f"random geometric graph needs radius > 0, got {radius}")
    else:
        p = p if p is not None else min(1.0, 2.0 * np.log(n) / n + 0.1)
        if not 0 < p <= 1:
            raise ValueError(f"Erdos-Renyi graph needs 0 < p <= 1, got {p}")
    for _ in range(max_tries):
        if model == "geometric":
            pts = rng.random((n, 2))
            dist = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
            a = (dist <= radius).astype(float)
        else:
            upper = np.triu(rng.random((n, n)) < p, k=1)
            a = (upper | upper.T).astype(float)
        np.fill_diagonal(a, 0)
        if _is_connected(a):
            return a
    raise ValueError(f"no connected random {model} graph with n={n} found in {max_tries} tries; increase radius / p")


def make_graph(topology, n: int | None = None, seed: int | None = None, **kwargs) -> Graph:
    """Build a connected communication graph.

    ``topology`` is one of ``complete``, ``ring``, ``path``, ``star``, ``random``
    or an explicit adjacency matrix (then ``n`` may be omitted).
    ``random`` accepts ``model`` ('geometric' with ``radius`` in the unit square,
    or 'erdos_renyi' with edge probability ``p``) and ``max_tries``; it resamples
    until connected and is reproducible from ``seed``.
    """
    if not isinstance(topology, str):
        a = np.asarray(topology)
        if n is not None and a.shape[:1] != (n,):
            raise ValueError(f"adjacency has shape {a.shape} but n={n}")
        if kwargs:
            raise ValueError(f"unexpected arguments for an explicit adjacency: {sorted(kwargs)}")
        return Graph(a, name="custom")
    if topology not in TOPOLOGIES:
        raise ValueError(f"unknown topology '{topology}'; valid: {', '.join(TOPOLOGIES)} or an adjacency matrix")
    check_keywords(make_graph, {"seed": seed}, "make_graph")
    if not fits(n, int) or n < 2:
        raise ValueError(f"a team needs n >= 2 robots (integer), got n={n}")
    n = int(n)
    if topology == "random":
        allowed = {"model", "radius", "p", "max_tries"}
        bad = set(kwargs) - allowed
        if bad:
            raise ValueError(f"unknown arguments {sorted(bad)} for 'random'; valid: {sorted(allowed)}")
        check_keywords(_random, kwargs, "random graph")
        a = _random(n, np.random.default_rng(seed), **kwargs)
    else:
        if kwargs:
            raise ValueError(f"topology '{topology}' takes no extra arguments, got {sorted(kwargs)}")
        a = {"complete": _complete, "ring": _ring, "path": _path, "star": _star}[topology](n)
    return Graph(a, name=topology)
