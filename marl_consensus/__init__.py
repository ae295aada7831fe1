"""marl_consensus: graphs, convex potentials and consensus laws of
Yin, Verginis & Kragic, "Learning Multi-Robot Coordination with Invariant
Consensus Stabilization" (L4DC 2026)."""

from marl_consensus.graphs import TOPOLOGIES, Graph, make_graph
from marl_consensus.observation import ObservationLayout

__version__ = "0.1.0"

__all__ = ["TOPOLOGIES", "Graph", "make_graph", "ObservationLayout", "__version__"]
