"""``multi_insertion``: n-1 pegs into n-1 sockets of a fixture held by robot 0.

The scalable form of the paper's FrankaInsertionEnv (section 4.1): force
control and the second-order law (4). Robot 0 carries a block whose sockets
open along +x; robot ``i >= 1`` carries a square peg (8 cm x 2 cm x 2 cm) whose
tip must go deeper than 2 cm into socket ``i`` (goal depth 3 cm, socket depth
4 cm). Diametral clearance 1 mm by default (``clearance``), 0.5 mm a side.
Pegs may press on the socket face (compliant search); touching the fixture's
sides, back or another socket, or another peg, is a collision. Geometry,
collisions, starts and the scripted controller: :mod:`pz_envs.fixtures`.

Physics: timestep 2 ms with contact time constant 4 ms (MuJoCo's stability
rule: at least two steps) so that a 10 N push penetrates a wall by ~0.1 mm,
well under the 0.5 mm side clearance; a peg at 0.5 m/s moves 1 mm per step.
10 substeps make a 20 ms control period; 250 steps = 5 s episodes.
"""

from __future__ import annotations

from pz_envs.controllers import LinearLaw
from pz_envs.fixtures import SlottedFixtureEnv


class MultiInsertion(SlottedFixtureEnv):
    name = "multi_insertion"
    axis = 0
    face_contact = True
    controls = ("force",)
    episode_length = 250
    timestep = 0.002
    substeps = 10
    control_costs = {"force": 0.002}
    collision_cost = 0.1
    linear_law = LinearLaw(gain=10.0, damping=20.0)
    task_defaults = dict(SlottedFixtureEnv.fixture_defaults)


if __name__ == "__main__":
    from pz_envs.demo import main

    main("multi_insertion")
