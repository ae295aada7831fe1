"""Contact penetration in ``insertion`` under different timesteps and contact softness.

    python benchmarks/franka_contacts.py --episodes 8 --seed 2

For each setting runs ``--episodes`` episodes (a) under the scripted align-then-insert controller
and (b) "jammed": robots 1, 2 push at the full force limit into the block, held 4 mm off their
socket axes. Prints the deepest penetration of any contact (sampled every 5 env steps) and the
scripted success rate: the evidence behind the physics settings in ``pz_envs/FRANKA.md``
(the socket's radial clearance is 0.5 mm).
"""

from __future__ import annotations

import argparse
import dataclasses

import mujoco
import numpy as np

from pz_envs.insertion import Insertion
from pz_envs.rollout import rollout

SETTINGS = {  # name: (timestep, substeps, solref, solimp)
    "chosen: 1 ms, solref (2 ms, 1), solimp (0.95, 0.99, 0.5 mm)": (0.001, 10, (0.002, 1.0), (0.95, 0.99, 0.0005)),
    "1 ms, MuJoCo default softness": (0.001, 10, (0.02, 1.0), (0.9, 0.95, 0.001)),
    "2 ms, solref (4 ms, 1), solimp (0.95, 0.99, 0.5 mm)": (0.002, 5, (0.004, 1.0), (0.95, 0.99, 0.0005)),
}


def variant(timestep: float, substeps: int, solref, solimp) -> type[Insertion]:
    class Variant(Insertion):
        def physics(self):
            return dataclasses.replace(super().physics(), timestep=timestep, solref=solref, solimp=solimp)

    Variant.timestep, Variant.substeps = timestep, substeps
    return Variant


def jammed(core: Insertion, offset: float = 0.004, k_p: float = 300.0, k_d: float = 40.0) -> np.ndarray:
    e = core.positions() - core.offsets
    e = e - e[:, :1]
    target = np.zeros_like(e)
    target[..., 0] = offset * np.sign(core.offsets[:, 0])
    force = k_p * (target - e) - k_d * core.velocities()
    force[:, 0] = -k_d * core.velocities()[:, 0]
    force[:, 1:, 1] = -np.sign(core.offsets[1:, 1]) * core.action_high[1]
    return np.clip(force, core.action_low, core.action_high)


def run(cls: type[Insertion], mode: str, episodes: int, seed: int) -> tuple[float, float]:
    core = cls(num_envs=episodes, seed=seed)
    data = mujoco.MjData(core.model)
    deepest = [0.0]

    def act(_):
        return core.scripted_actions() if mode == "scripted" else jammed(core)

    def probe(step) -> None:  # every 5th step: the deepest contact of each simulation's state
        if (step.t - 1) % 5 == 0:
            for k in range(episodes):
                data.qpos[:] = core.batch.bind("qpos")[k]
                mujoco.mj_forward(core.model, data)
                if data.ncon:
                    deepest[0] = min(deepest[0], float(data.contact.dist[: data.ncon].min()))

    episode = rollout(core, act, seed, each_step=probe)
    return -deepest[0], float(episode.success.mean())


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--seed", type=int, default=2)
    args = parser.parse_args(argv)
    print("| setting | scripted: deepest penetration | scripted success | jammed at full force: deepest penetration |")
    print("|---|---|---|---|")
    for name, setting in SETTINGS.items():
        cls = variant(*setting)
        depth, success = run(cls, "scripted", args.episodes, args.seed)
        jam, _ = run(cls, "jammed", args.episodes, args.seed)
        print(f"| {name} | {depth * 1e3:.3f} mm | {success:.2f} | {jam * 1e3:.3f} mm |")


if __name__ == "__main__":
    main()
