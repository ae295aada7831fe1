"""marl_consensus: graphs, convex potentials and consensus laws of
Yin, Verginis & Kragic, "Learning Multi-Robot Coordination with Invariant
Consensus Stabilization" (L4DC 2026)."""

from marl_consensus.graphs import TOPOLOGIES, Graph, make_graph
from marl_consensus.heads import (
    HEADS,
    CentralFCNNHead,
    FCNNHead,
    Head,
    HuberConsensusHead,
    ICNNConsensusHead,
    LinearConsensusHead,
    NormflowConsensusHead,
    TeamForm,
    head_class,
    make_policy,
    register_head,
)
from marl_consensus.laws import (
    aggregates,
    consensus_force,
    consensus_velocity,
    local_aggregate,
    local_consensus_force,
    local_consensus_velocity,
    storage_function,
    team_consensus_force,
)
from marl_consensus.normflow import RealNVP
from marl_consensus.observation import ObservationLayout, local_observation, own_aggregate, team_observation
from marl_consensus.potentials import HuberPotential, ICNNPotential, QuadraticPotential

__version__ = "0.1.0"

__all__ = [
    "TOPOLOGIES",
    "Graph",
    "make_graph",
    "ObservationLayout",
    "local_observation",
    "team_observation",
    "own_aggregate",
    "ICNNPotential",
    "QuadraticPotential",
    "HuberPotential",
    "RealNVP",
    "aggregates",
    "consensus_velocity",
    "consensus_force",
    "local_aggregate",
    "local_consensus_velocity",
    "local_consensus_force",
    "team_consensus_force",
    "storage_function",
    "ICNNConsensusHead",
    "NormflowConsensusHead",
    "FCNNHead",
    "LinearConsensusHead",
    "HuberConsensusHead",
    "TeamForm",
    "CentralFCNNHead",
    "HEADS",
    "Head",
    "head_class",
    "register_head",
    "make_policy",
    "__version__",
]
