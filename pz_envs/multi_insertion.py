"""``multi_insertion``: n-1 pegs into n-1 sockets of a fixture held by robot 0.

The scalable form of the paper's FrankaInsertionEnv (section 4.1): force
control and the second-order law (4). Robot 0 carries a block whose sockets
open along +x; robot ``i >= 1`` carries a square peg (8 cm x 2 cm x 2 cm) whose
tip must go deeper than 2 cm into socket ``i`` (goal depth 3 cm, socket depth
4 cm). Diametral clearance 1 mm by default (``clearance``), 0.5 mm a side.
Pegs may press on the socket face (compliant search); touching the fixture's
sides, back or another socket, or another peg, is a collision. Starts
(version 2): each peg in its own lane, 5 to 40 cm in front of the face and up
to 4.5 cm off its socket's axis (``starts="lanes"``, socket pitch 12 cm), so
that no two pegs' paths cross and a straight approach lands on the face
(version 1: a shared jittered grid and pitch 8 cm, where the paths of 8 pegs
cross and no consensus law of the shaped family inserts them; the untrained
linear law inserted 36% at n=9 in lanes of pitch 8 cm: benchmarks/README.md,
"Which cells are learning benchmarks"); reward length scale 3 cm (round 4's setting,
version 1: 1 m). Geometry, collisions, starts and the scripted controller:
:mod:`pz_envs.fixtures`.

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
    version = 2  # 2: lanes starts, pitch 12 cm, reward length scale 3 cm (v1: grid starts, pitch 8 cm, 1 m)
    axis = 0
    face_contact = True
    controls = ("force",)
    episode_length = 250
    timestep = 0.002
    substeps = 10
    control_costs = {"force": 0.002}
    collision_cost = 0.1
    length_scale = 0.03  # eq. (9)'s errors in units of 3 cm: round 4's choice (benchmarks/TRAINING.md)
    linear_law = LinearLaw(gain=10.0, damping=20.0)
    task_defaults = {**SlottedFixtureEnv.fixture_defaults, "starts": "lanes", "pitch": 0.12}


if __name__ == "__main__":
    from pz_envs.demo import main

    main("multi_insertion")
