"""The per-robot observation: what robot i can sense or be told by its neighbours.

One flat vector per robot, laid out as (``K`` = graph max degree, ``d`` = dim):

====================  ========  ==================================================
field                 shape     meaning
====================  ========  ==================================================
``rel``               [K, d]    x^_j - x^_i for each neighbour j (x^ = x - c, the
                                formation offset applied); zero in padded slots
``mask``              [K]       1 for a real neighbour, 0 for padding
``vel``               [d]       own velocity xdot_i (second-order tasks only)
``nbr_aggregate``     [K, d]    y_j = sum_{l in N_j} (x^_j - x^_l), communicated by
                                neighbour j (second-order tasks only)
``pos``               [d]       own absolute position x^_i (only when the absolute
                                option is on: the FCNN / Normflow baselines)
====================  ========  ==================================================

The aggregate ``y_i = sum_{j in N_i} (x^_i - x^_j)`` has two forms here, equal up to rounding:

* the team's, ``y = L x^`` (:func:`team_aggregates`): one product with the Laplacian over the whole team's state,
  what :func:`team_observation` - the one builder of every environment's observations - uses. The batched cores
  have always computed it so: their float32 observations stay, bit for bit, those the stored runs trained on
  (the robot's form rounds differently in float64, which float32 can carry through);
* the robot's own, ``y_i = -sum_j rel_j`` (:func:`own_aggregate`): all robot i can compute, from its own
  measurements - decentralised execution (:mod:`algos.decentralised`) and the laws that read an observation.

The exported numpy controller (:mod:`marl_consensus.standalone`) carries its own copy of the robot's form: it
runs without this package. Policies read observations with :meth:`ObservationLayout.split`, builders write them
with :meth:`ObservationLayout.pack`; both work on any leading dims.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class ObservationLayout:
    dim: int
    max_degree: int
    second_order: bool = False
    absolute: bool = False

    def __post_init__(self):
        if self.dim < 1 or self.max_degree < 1:
            raise ValueError(f"dim and max_degree must be >= 1, got {self.dim}, {self.max_degree}")

    @cached_property  # a frozen dataclass: computed once per layout (split runs every policy step)
    def fields(self) -> tuple[tuple[str, tuple[int, ...]], ...]:
        k, d = self.max_degree, self.dim
        out = [("rel", (k, d)), ("mask", (k,))]
        if self.second_order:
            out += [("vel", (d,)), ("nbr_aggregate", (k, d))]
        if self.absolute:
            out += [("pos", (d,))]
        return tuple(out)

    @cached_property
    def size(self) -> int:
        return sum(int(np.prod(shape)) for _, shape in self.fields)

    @cached_property
    def _slices(self) -> tuple[tuple[str, slice, tuple[int, ...]], ...]:
        out, start = [], 0
        for name, shape in self.fields:
            stop = start + int(np.prod(shape))
            out.append((name, slice(start, stop), shape))
            start = stop
        return tuple(out)

    def split(self, obs):
        """Flat observation ``[..., size]`` (numpy or torch) -> dict of fields."""
        if obs.shape[-1] != self.size:
            raise ValueError(f"observation has {obs.shape[-1]} entries, layout {self} expects {self.size}")
        lead = tuple(obs.shape[:-1])
        return {name: obs[..., part].reshape(lead + shape) for name, part, shape in self._slices}

    def pack(self, rel, mask, vel=None, nbr_aggregate=None, pos=None, dtype=np.float64) -> np.ndarray:
        """Fields (numpy, any leading dims) -> flat observation ``[..., size]`` of ``dtype``."""
        given = {"rel": rel, "mask": mask, "vel": vel, "nbr_aggregate": nbr_aggregate, "pos": pos}
        names = [name for name, _ in self.fields]
        extra = [k for k, v in given.items() if v is not None and k not in names]
        if extra:
            raise ValueError(f"fields {extra} are not part of layout {self}")
        lead = np.shape(rel)[:-2]
        out = np.empty(lead + (self.size,), dtype=dtype)
        for name, part, shape in self._slices:
            value = given[name]
            if value is None:
                raise ValueError(f"layout {self} needs field '{name}'")
            if np.shape(value) != lead + shape:
                raise ValueError(f"field '{name}' has shape {np.shape(value)}, expected {lead + shape}")
            out[..., part] = np.reshape(value, lead + (-1,))  # written in place: no float64 copy, no concatenate
        return out


def team_aggregates(laplacian: np.ndarray, x_hat: np.ndarray) -> np.ndarray:
    """Every robot's aggregate from the team's state: ``y = L x^`` ``[..., n, d]``.

    Bit for bit numpy's ``einsum("ij,...jd->...id")`` (which the stored runs trained on): each ``y_i`` summed over
    ``j`` in increasing order, here over the nonzero ``L_ij`` only (the zero terms add exactly nothing), gathered
    from the flat positions: one pass per entry of the densest row instead of n passes with an inner loop d long."""
    lap = np.asarray(laplacian, dtype=np.float64)
    n, d = lap.shape[0], x_hat.shape[-1]
    width = int((lap != 0).sum(axis=1).max(initial=0))
    order = np.argsort(lap == 0, axis=1, kind="stable")[:, :width]  # per row: its nonzero columns, in order
    coef = np.take_along_axis(lap, order, axis=1)  # [n, width], 0 where a row has fewer entries
    flat = np.reshape(x_hat, x_hat.shape[:-2] + (n * d,))
    cols = (order[:, :, None] * d + np.arange(d)).transpose(1, 0, 2).reshape(width, n * d)
    scale = np.repeat(coef.T, d, axis=1)  # [width, n d]
    y = np.zeros(flat.shape, dtype=np.result_type(flat, lap))
    for s in range(width):
        y += scale[s] * np.take(flat, cols[s], axis=-1)
    return np.reshape(y, x_hat.shape)


def own_aggregate(rel: np.ndarray) -> np.ndarray:
    """Robot i's aggregate from its own measurements ``rel`` ``[..., K, d]`` (zero in unseen slots):
    ``y_i = -sum_j rel_j``."""
    return -rel.sum(-2)


def team_observation(
    layout: ObservationLayout, x_hat, xdot, index: np.ndarray, mask: np.ndarray, laplacian: np.ndarray, dtype=np.float64
) -> np.ndarray:
    """Every robot's observation ``[..., n, layout.size]`` of ``dtype`` from the team's state: positions ``x^``
    (the formation offsets applied) and velocities ``xdot`` ``[..., n, d]``, with the graph's neighbour table
    (``index``, boolean ``mask`` ``[n, K]``) and Laplacian ``L``. The one builder of every environment's
    observations (the batched cores call it every step with their graph's arrays)."""
    if mask.shape[1] != layout.max_degree:
        raise ValueError(f"graph max degree {mask.shape[1]} != layout max_degree {layout.max_degree}")
    if layout.second_order and xdot is None:
        raise ValueError("a second-order layout needs the velocities xdot")
    lead, n = x_hat.shape[:-2], mask.shape[0]
    out = np.empty(lead + (n, layout.size), dtype=dtype)
    # each field is computed in float64 and written once, cast, into its columns of ``out`` (no temporary of the
    # observation's size is copied again: at n = 17 on a complete graph the observation costs what the simulator does)
    parts = {name: part for name, part, _ in layout._slices}
    field = {name: np.reshape(out[..., part], lead + (n,) + shape, copy=False) for name, part, shape in layout._slices}
    unseen = ~mask
    # x^_j - x^_i, both gathered from the flat [..., n d] positions into rows of K d: one subtraction with a long
    # inner loop (broadcasting x^_i over the K slots makes numpy's inner loop d long, 5x slower on K_9)
    d, k = layout.dim, index.shape[1]
    flat = np.reshape(x_hat, lead + (n * d,))
    coord = np.arange(d)
    j = (index[:, :, None] * d + coord).reshape(n, k * d)
    i = np.broadcast_to((np.arange(n)[:, None] * d + coord)[:, None, :], (n, k, d)).reshape(n, k * d)
    np.subtract(np.take(flat, j, axis=-1), np.take(flat, i, axis=-1), out=out[..., parts["rel"]])
    field["rel"][..., unseen, :] = 0.0
    field["mask"][...] = mask
    if layout.second_order:
        field["vel"][...] = xdot
        aggregate = np.reshape(team_aggregates(laplacian, x_hat), lead + (n * d,))
        out[..., parts["nbr_aggregate"]] = np.take(aggregate, j, axis=-1)  # y_j in each slot, cast once
        field["nbr_aggregate"][..., unseen, :] = 0.0
    if layout.absolute:
        field["pos"][...] = x_hat
    return out


def local_observation(layout: ObservationLayout, graph, x, xdot=None, offsets=None) -> np.ndarray:
    """Every robot's observation from the team state (numpy): :func:`team_observation` of a
    :class:`~marl_consensus.Graph`.

    ``x``, ``xdot``: [..., n, d] positions and velocities; ``offsets``: [n, d]
    formation offsets c_i. Returns [..., n, layout.size] (float64).
    """
    x = np.asarray(x, dtype=np.float64)
    if offsets is not None:
        x = x - np.asarray(offsets, dtype=np.float64)
    xdot = None if xdot is None else np.asarray(xdot, dtype=np.float64)
    index, mask = graph.neighbor_table()
    return team_observation(layout, x, xdot, index, mask, graph.laplacian)
