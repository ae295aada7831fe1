"""A trained run's numpy-only controller: :func:`marl_consensus.export.export_controller` with its task.

Beside the law, ``controller.npz`` then holds the team (offsets, action limits, control period, graph, neighbour
order) and the run's identity: task and task version, the task module of a user's task, policy, control, robots,
graph, and the code that trained (the checkpoint's record) and exported it.
"""

from __future__ import annotations

from pathlib import Path

import pz_envs
from algos import files
from algos.provenance import provenance
from marl_consensus.export import export_controller


def export_run(cfg, core, head, checkpoint: str | Path, folder: str | Path) -> Path:
    """Export ``head`` (trained as ``checkpoint`` records, acting on ``core``) into ``folder``; the npz path."""
    index, mask = core.graph.neighbor_table()
    team = {
        "offsets": core.offsets,
        "action_low": core.action_low,
        "action_high": core.action_high,
        "control_period": core.control_period,
        "adjacency": core.graph.adjacency,
        "neighbor_index": index,
        "neighbor_mask": mask,
    }
    unrecorded = {"version": "unknown", "commit": "unknown (the checkpoint predates the record)"}
    about = {
        "task": cfg.task.name,
        "task_version": pz_envs.task_version(cfg.task.name),
        **({"task_module": cfg.task.module} if cfg.task.get("module") else {}),  # a user's task
        "policy": cfg.policy.name,
        "control": core.control,
        "n_robots": core.n_robots,
        "topology": cfg.topology.name,
        "trained_by": files.load_checkpoint(checkpoint).get("provenance", unrecorded),
        "exported_by": provenance(),
    }
    return export_controller(head, folder, team, about)
