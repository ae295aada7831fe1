"""``multi_placing``: n-1 objects into n-1 compartments of a container held by robot 0.

The scalable form of the paper's RidgebackFrankaPlacingEnv (section 4.1):
velocity control and the first-order law (8). Robot 0 carries a container
whose compartments (7 cm square, 6 cm deep, 5 mm walls) open from above (+z);
robot ``i >= 1`` carries a 4 cm cube whose bottom face must sink below 5 cm
into compartment ``i`` (goal: 5.5 cm, just above the floor). Touching any
wall, rim or another object is a collision (the objects must be placed
without hitting the walls). Starts (version 2): tips 3 to 22 cm above the
rim and up to 25 cm beside the container, so a straight descent lands on a rim
(version 1 started them up to 37 cm above and 12 cm beside: the untrained linear
law placed both objects in 56% of episodes at n=3). Geometry, collisions, starts
and the scripted controller: :mod:`pz_envs.fixtures`. Reward length scale
0.1 m (version 1: 1 m), as ``placing`` version 2.

Physics: timestep 2 ms, contact time constant 4 ms; velocity servos
``kv = 50 N s/m`` on 1 kg (time constant 20 ms, force limit 10 N),
``|u| <= 0.5 m/s`` (1 mm per step against 5 mm walls). 10 substeps make a
20 ms control period; 200 steps = 4 s episodes.
"""

from __future__ import annotations

from pz_envs.controllers import LinearLaw
from pz_envs.fixtures import SlottedFixtureEnv


class MultiPlacing(SlottedFixtureEnv):
    name = "multi_placing"
    version = 2  # 2: starts low and wide (a straight descent hits a rim); reward length scale 0.1 m (as placing v2)
    axis = 2
    face_contact = False
    controls = ("velocity",)
    episode_length = 200
    timestep = 0.002
    substeps = 10
    control_costs = {"velocity": 0.01}
    collision_cost = 0.1
    length_scale = 0.1  # eq. (9)'s errors in units of 10 cm: placing's diagnosis (benchmarks/TRAINING.md, "Placing")
    linear_law = LinearLaw(gain=5.0, damping=0.0)
    task_defaults = {
        **SlottedFixtureEnv.fixture_defaults,
        "clearance": 0.03,
        "item_length": 0.04,
        "item_width": 0.04,
        "pitch": 0.075,
        "depth": 0.06,
        "plate": 0.005,
        "goal_depth": 0.055,
        "success_depth": 0.05,
        "start_far": 0.2,
        "start_margin": 0.25,
    }


if __name__ == "__main__":
    from pz_envs.demo import main

    main("multi_placing")
