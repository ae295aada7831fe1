"""Drive a robot team with an exported controller and numpy alone (no torch, no MuJoCo, no this package).

    python -m algos.execute checkpoint=runs/<run>/checkpoints/last.pt export=true   # prints the folder
    python examples/integrator.py runs/<run>/execute/delay0_drop0/controller

Each robot runs its own copy of the law on what it senses (neighbours' relative positions, offsets
applied) and is told (their aggregates y_j); the robots are ideal integrators: x += u dt (velocity
control), or unit masses, xdot += tau dt (force control), at the exported control period.
"""

import importlib.util
import sys
from pathlib import Path

import numpy as np


def main(folder: str, steps: int = 200, seed: int = 0) -> float:
    spec = importlib.util.spec_from_file_location("standalone", Path(folder) / "standalone.py")  # exported beside
    standalone = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(standalone)
    ctrl = standalone.ConsensusController.load(Path(folder) / "controller.npz")
    team = ctrl.team
    n, dt = team["offsets"].shape[0], float(team["control_period"])
    rng = np.random.default_rng(seed)
    x = team["offsets"] + rng.uniform(-1.0, 1.0, (n, ctrl.dim))
    xdot = np.zeros_like(x)
    for _ in range(steps):
        u = np.stack([ctrl.clip(ctrl.act(ctrl.observe(i, x, xdot))) for i in range(n)])
        if ctrl.second_order:
            xdot = xdot + u * dt
            x = x + xdot * dt
        else:
            x = x + u * dt
    x_hat = x - team["offsets"]
    error = float(np.linalg.norm(x_hat - x_hat.mean(axis=0), axis=1).max())
    print(f"{n} robots, {steps} steps of {dt:g} s: largest distance from the formation {error:.4f} m")
    return error


if __name__ == "__main__":
    main(sys.argv[1])
