"""Every task pickles and deep-copies: the copy is rebuilt from the constructor's arguments and the state
(simulations, per-simulation model fields, generator, step counters), then steps exactly as the original."""

import copy
import importlib.util
import pickle
import sys
from functools import partial
from pathlib import Path

import cloudpickle
import numpy as np
import pytest
from mujoco.batch import MODEL_FIELDS

import pz_envs

ROOT = Path(__file__).resolve().parents[1]
CASES = [
    ("formation", {"control": "velocity", "topology": "ring", "n_robots": 4}),
    ("formation", {"control": "force", "topology": "random", "n_robots": 5}),
    ("multi_insertion", {}),
    ("multi_placing", {"n_robots": 4}),
    ("placing", {}),  # mobile bases: their positions are per-simulation model fields
    ("insertion", {}),
    ("rendezvous", {}),  # a user's task (examples/custom_task.py) inherits it
]


@pytest.fixture(scope="module", autouse=True)
def user_task():
    spec = importlib.util.spec_from_file_location("custom_task", ROOT / "examples" / "custom_task.py")
    module = sys.modules["custom_task"] = importlib.util.module_from_spec(spec)  # pickle finds its class by name
    spec.loader.exec_module(module)


def rollout(core, actions) -> list[np.ndarray]:
    """Observations, rewards and collision counts over ``actions``, resetting truncated simulations."""
    out = []
    for a in actions:
        obs, state, reward, _, truncated, info = core.step(a)
        out += [obs, state, reward, info["collisions"], info["collided"]]
        if truncated.any():
            out += list(core.reset(np.flatnonzero(truncated)))
    return out + list(core.reset())  # the generator too: the next starts agree


@pytest.mark.parametrize("name, kwargs", CASES, ids=[f"{n}-{k.get('control', '')}" for n, k in CASES])
def test_task_pickles_and_deep_copies(name, kwargs):
    make = sys.modules["custom_task"].Rendezvous if name == "rendezvous" else partial(pz_envs.make_batched, name)
    core = make(num_envs=3, seed=1, episode_length=12, **kwargs)  # the user's class itself: pickle finds it by name
    rng = np.random.default_rng(0)
    actions = rng.uniform(core.action_low, core.action_high, (24, core.num_envs, core.n_robots, core.act_dim))
    core.reset(options={"displacement": [0.3, -0.2, 0.0]})
    for a in actions[:5]:  # mid-episode, moved, with velocities
        core.step(a)
    copies = [pickle.loads(pickle.dumps(core)), copy.deepcopy(core), cloudpickle.loads(cloudpickle.dumps(core))]
    for twin in copies:
        assert twin.batch is not core.batch and np.array_equal(twin.batch.state, core.batch.state)
        for field in MODEL_FIELDS:  # e.g. the moved bases of placing
            a, b = core.batch.expanded(field), twin.batch.expanded(field)
            assert (a is None and b is None) or np.array_equal(a, b), field
    expected = rollout(core, actions[5:])
    for twin in copies:
        got = rollout(twin, actions[5:])
        assert len(got) == len(expected) and all(np.array_equal(g, e) for g, e in zip(got, expected))


def test_pettingzoo_face_copies_with_its_episode():
    env = pz_envs.make("multi_insertion", n_robots=3, seed=0)
    env.reset(seed=4)
    act = {a: env.action_space(a).sample() * 0.5 for a in env.agents}
    env.step(act)
    twin = cloudpickle.loads(cloudpickle.dumps(env))  # what SuperSuit's vector constructors do
    assert twin.agents == env.agents
    for _ in range(3):
        obs, rew, *_ = env.step(act)
        obs2, rew2, *_ = twin.step(act)
        assert rew == rew2 and all(np.array_equal(obs[a], obs2[a]) for a in obs)
