"""Export a consensus policy head (ICNN or linear) to the numpy-only controller.

``export_controller(head, folder)`` writes ``folder/controller.npz`` (weights in
their constrained form, grad f(0) precomputed, and :func:`law_metadata`: what an
integration must respect) and a copy of :mod:`marl_consensus.standalone`, the
numpy runtime that needs neither torch nor this package.
"""

from __future__ import annotations

import copy
import json
import os
import shutil
from pathlib import Path

import numpy as np
import torch

from marl_consensus import standalone
from marl_consensus.heads import HEADS
from marl_consensus.potentials import ICNNPotential


def controller_arrays(head) -> dict:
    """The arrays that define ``head``'s consensus law, in numpy."""
    if not getattr(head, "exportable", False):  # the head's class says so (marl_consensus.Head.exportable)
        exportable = ", ".join(name for name, cls in HEADS.items() if cls.exportable)
        raise ValueError(
            f"only consensus heads ({exportable}) export to the numpy controller, got {type(head).__name__}"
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


TEAM_KEYS = standalone.TEAM_KEYS


def law_metadata(head) -> dict:
    """What the law asks of an integration: its observation's fields, the units, the frame convention and,
    for the force law (4), the schema of the aggregates y_j the robots send each other."""
    layout = head.layout
    d = layout.dim
    axes = ", ".join("xyz"[:d]) if d <= 3 else f"{d} axes"
    eigenvalues = np.linalg.eigvalsh(head.potential.quadratic().detach().double().numpy())
    isotropic = not isinstance(head.potential, ICNNPotential) and np.ptp(eigenvalues) <= 1e-9 * eigenvalues.max()
    if isotropic and not layout.second_order:
        frame = (
            f"axes {axes}, any origin (the law is translation invariant); each robot may use its own heading: "
            f"with an isotropic quadratic term and no ICNN part the law is rotation equivariant"
        )
    else:
        why = (
            "the y_j a robot receives are in the sender's axes"
            if isotropic
            else f"the law is not rotation invariant: its learned quadratic term A is anisotropic (eigenvalues "
            f"{', '.join(f'{v:.4g}' for v in eigenvalues)}) and its ICNN part has no symmetry"
        )
        frame = (
            f"one frame shared by the whole team, axes {axes}, the same heading for every robot (any common origin: "
            f"the law is translation invariant); {why}, so each robot expresses what it senses and sends in those "
            f"axes and applies its action in them"
        )
    meta = {
        "observation": {name: list(shape) for name, shape in layout.fields},
        "units": {
            "positions (rel, y_j)": "m",
            "velocities (vel)": "m/s",
            "action": "N (a force per axis)" if layout.second_order else "m/s (a velocity per axis)",
            "control_period": "s",
        },
        "frame": frame,
        "quadratic_eigenvalues": [float(v) for v in eigenvalues],
        "messages": "none: each robot only senses its neighbours' relative positions",
    }
    if layout.second_order:
        meta["messages"] = {
            "y_j": "sum over l in N_j of (x^_j - x^_l), x^ = x - offsets: robot j's aggregate of what it senses",
            "values": f"{d} float64, m, in the shared frame ({axes})",
            "sent": "by every robot to each of its graph neighbours, once per control period",
            "received": (
                "robot i writes the y_j of robot neighbor_index[i, k] into slot k of nbr_aggregate "
                "(zeros, and mask 0, in a padded slot)"
            ),
        }
    return meta


def export_controller(head, folder, team: dict | None = None, about: dict | None = None) -> Path:
    """Write ``controller.npz`` and ``standalone.py`` into ``folder`` (atomically); return the npz path.

    ``team`` (optional) adds what a robot integrator needs, each key of :data:`TEAM_KEYS`: formation offsets,
    action limits, control period, the graph and each robot's neighbour order. ``about`` (optional, JSON
    values) goes into the metadata before :func:`law_metadata`: the task, its version, the policy, the commits.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    arrays = controller_arrays(head)
    if team is not None:
        missing = [k for k in TEAM_KEYS if k not in team]
        if missing:
            raise ValueError(f"team description lacks {', '.join(missing)}")
        arrays.update({k: np.asarray(team[k]) for k in TEAM_KEYS})
    arrays["metadata"] = json.dumps({**(about or {}), **law_metadata(head)})
    target = folder / "controller.npz"
    tmp = folder / f".controller.{os.getpid()}.npz"
    np.savez(tmp, **arrays)
    os.replace(tmp, target)
    code_tmp = folder / f".standalone.{os.getpid()}.py"
    shutil.copyfile(standalone.__file__, code_tmp)
    os.replace(code_tmp, folder / "standalone.py")
    return target
