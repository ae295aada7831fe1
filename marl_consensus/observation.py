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

The robot's own aggregate is ``y_i = sum_j (x^_i - x^_j) = -sum_j rel_j``.
Environments build observations with :meth:`ObservationLayout.pack`; policies
read them with :meth:`ObservationLayout.split`. Both work on any leading dims.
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


def local_observation(layout: ObservationLayout, graph, x, xdot=None, offsets=None) -> np.ndarray:
    """Every robot's observation from the team state (numpy).

    ``x``, ``xdot``: [..., n, d] positions and velocities; ``offsets``: [n, d]
    formation offsets c_i. Returns [..., n, layout.size]. This is the reference
    construction; an environment may compute the same fields its own way.
    """
    x = np.asarray(x, dtype=np.float64)
    if offsets is not None:
        x = x - np.asarray(offsets, dtype=np.float64)
    index, mask = graph.neighbor_table()
    if mask.shape[1] != layout.max_degree:
        raise ValueError(f"graph max degree {mask.shape[1]} != layout max_degree {layout.max_degree}")
    m = mask.astype(np.float64)
    rel = (x[..., index, :] - x[..., :, None, :]) * m[..., None]  # [..., n, K, d]
    fields = {"rel": rel, "mask": np.broadcast_to(m, rel.shape[:-1])}
    if layout.second_order:
        if xdot is None:
            raise ValueError("a second-order layout needs the velocities xdot")
        y = -rel.sum(-2)  # y_i = sum_j (x^_i - x^_j)
        fields["vel"] = np.asarray(xdot, dtype=np.float64)
        fields["nbr_aggregate"] = y[..., index, :] * m[..., None]
    if layout.absolute:
        fields["pos"] = x
    return layout.pack(**fields)
