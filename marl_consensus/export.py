"""Export a consensus policy head (ICNN or linear) to the numpy-only controller.

``export_controller(head, folder)`` writes ``folder/controller.npz`` (weights in
their constrained form, grad f(0) precomputed) and a copy of
:mod:`marl_consensus.standalone`, the ~100-line numpy runtime that needs
neither torch nor this package.
"""

from __future__ import annotations

import copy
import os
import shutil
from pathlib import Path

import numpy as np
import torch

from marl_consensus import standalone
from marl_consensus.heads import ICNNConsensusHead, LinearConsensusHead
from marl_consensus.potentials import ICNNPotential


def controller_arrays(head) -> dict:
    """The arrays that define ``head``'s consensus law, in numpy."""
    if not isinstance(head, (ICNNConsensusHead, LinearConsensusHead)):
        raise ValueError(
            f"only consensus heads (icnn, linear) export to the numpy controller, got {type(head).__name__}"
        )
    head = copy.deepcopy(head).double()  # constrained weights and grad f(0) in float64
    layout, pot = head.layout, head.potential
    with torch.no_grad():
        arrays = {
            "dim": layout.dim,
            "max_degree": layout.max_degree,
            "second_order": layout.second_order,
            "damping": head.damping.double().numpy(),
            "quadratic": pot.quadratic().numpy(),
        }
        if isinstance(pot, ICNNPotential):
            n = len(pot.wx)
            arrays.update(
                relu=pot.activation == "relu",
                beta=float(pot.beta),
                n_layers=n,
                out=pot._out().double().numpy(),
                grad_f0=pot._f_and_grad(torch.zeros(1, pot.dim, dtype=torch.float64))[1][0].numpy(),
            )
            for k in range(n):
                arrays[f"wx{k}"] = pot.wx[k].weight.double().numpy()
                arrays[f"bx{k}"] = pot.wx[k].bias.double().numpy()
            for k in range(n - 1):
                arrays[f"wz{k}"] = pot._wz(k).double().numpy()
        else:
            arrays.update(relu=False, beta=0.0, n_layers=0, grad_f0=np.zeros(layout.dim))
    return arrays


TEAM_KEYS = ("offsets", "action_low", "action_high", "control_period", "adjacency", "neighbor_index", "neighbor_mask")


def export_controller(head, folder, team: dict | None = None) -> Path:
    """Write ``controller.npz`` and ``standalone.py`` into ``folder`` (atomically); return the npz path.

    ``team`` (optional) adds what a robot integrator needs, each key of :data:`TEAM_KEYS`: formation offsets,
    action limits, control period, the graph and each robot's neighbour order.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    arrays = controller_arrays(head)
    if team is not None:
        missing = [k for k in TEAM_KEYS if k not in team]
        if missing:
            raise ValueError(f"team description lacks {', '.join(missing)}")
        arrays.update({k: np.asarray(team[k]) for k in TEAM_KEYS})
    target = folder / "controller.npz"
    tmp = folder / f".controller.{os.getpid()}.npz"
    np.savez(tmp, **arrays)
    os.replace(tmp, target)
    code_tmp = folder / f".standalone.{os.getpid()}.py"
    shutil.copyfile(standalone.__file__, code_tmp)
    os.replace(code_tmp, folder / "standalone.py")
    return target
