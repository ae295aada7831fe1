"""A team too large for this machine's memory is refused before it is allocated.

A task's graph is dense (``n x n`` matrices) and every step observes ``n x K x d`` relative positions per
simulation (``K`` the largest degree, ``n - 1`` on the complete graph); past a few thousand robots these
outgrow the memory, and an allocation the kernel grants lazily is then killed, not refused.
:func:`check_fits` compares a lower bound of what must be held at once with the memory available now.
"""

from __future__ import annotations

import os

GRAPH_MATRICES = 3  # dense n x n float64 at once while a graph is built: adjacency, its checked copy, the Laplacian
OBSERVATION_COPIES = 3  # E x n x K x d float64 at once while a step is observed: gathered, differenced, masked


def available_bytes() -> int:
    """The memory available to a new allocation: Linux's ``MemAvailable``, else the physical memory."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def graph_bytes(n: int) -> int:
    return GRAPH_MATRICES * 8 * n * n


def observation_bytes(num_envs: int, n: int, max_degree: int, dim: int) -> int:
    return OBSERVATION_COPIES * 8 * num_envs * n * max_degree * dim


def check_fits(need: int, what: str, advice: str) -> None:
    """``ValueError`` (one line) when ``need`` bytes exceed the memory available."""
    have = available_bytes()
    if need > have:
        raise ValueError(
            f"{what} needs at least {need / 2**30:.3g} GiB, more than the {have / 2**30:.3g} GiB available; {advice}"
        )
