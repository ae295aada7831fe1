"""Decentralised execution: equivalence with the centralised policy, channel behaviour, export."""

import importlib.util

import numpy as np
import pytest
import torch

import pz_envs
from algos.channel import Channel, ChannelModel
from algos.decentralised import DecentralisedTeam
from algos.policy import Policy
from marl_consensus import HEADS, make_graph, make_policy
from marl_consensus.export import export_controller

TASKS = [
    ("formation", {"n_robots": 4, "topology": "ring", "control": "velocity"}),
    ("formation", {"n_robots": 4, "topology": "ring", "control": "force"}),
    ("docking", {"n_robots": 4, "topology": "ring"}),
    ("multi_insertion", {"n_robots": 3, "topology": "path"}),
    ("multi_placing", {"n_robots": 4, "topology": "star"}),
    ("insertion", {}),
    ("placing", {}),
]


def _perturb(head, seed):
    torch.manual_seed(seed)
    with torch.no_grad():
        for p in head.parameters():
            p.add_(0.1 * torch.randn_like(p))
    return head


@pytest.mark.parametrize("task, kwargs", TASKS, ids=[f"{t}-{k.get('control', '')}" for t, k in TASKS])
def test_ideal_channel_equals_centralised_policy(task, kwargs):
    for policy in [name for name, cls in HEADS.items() if cls.decentralisable]:
        core = pz_envs.make_batched(
            task, num_envs=3, seed=1, absolute_positions=policy in ("fcnn", "normflow"), **kwargs
        )
        head = _perturb(make_policy(policy, core.layout), 0).double()  # float64: compare laws, not roundings
        team = DecentralisedTeam(core, Policy.of_law(head), ChannelModel())
        obs, _ = core.reset(seed=5)
        for _ in range(4):
            actions, team_obs = team.act()
            np.testing.assert_allclose(team_obs, obs, rtol=1e-6, atol=1e-6, err_msg=f"{task} {policy}")
            with torch.no_grad():
                central = head(torch.from_numpy(obs).double()).numpy()
            np.testing.assert_allclose(actions, central, rtol=0, atol=1e-6, err_msg=f"{task} {policy}")
            obs, *_ = core.step(central)
        core.close()


def _channel(model, n=4, envs=2, seed=0):
    index, mask = make_graph("ring", n).neighbor_table()
    return Channel(model, index, mask, envs, 2, seed)


def test_delay_really_delays():
    ch = _channel(ChannelModel(delay=2))
    msgs = [np.full((2, 4, 2), t + 1.0) for t in range(5)]
    held = [ch.transmit(m) for m in msgs]
    assert np.all(held[0] == 0) and np.all(held[1] == 0)  # nothing arrived yet: zeros held
    for t in range(2, 5):
        assert np.all(held[t] == t - 1)  # the message sent two steps earlier


def test_drops_really_drop_and_are_seeded():
    def run(seed):
        ch = _channel(ChannelModel(drop=0.5), seed=seed)
        return np.stack([ch.transmit(np.full((2, 4, 2), t + 1.0)) for t in range(200)])

    a, b, c = run(0), run(0), run(1)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    fresh = np.mean(a[..., 0] == np.arange(1, 201)[:, None, None, None])
    assert 0.4 < fresh < 0.6  # about half of the messages arrive on time
    stale = a[1:, ..., 0] < np.arange(2, 201)[:, None, None, None]
    assert stale.any() and np.all(a[1:] >= a[:-1])  # a lost message leaves the last one held


def test_switching_topology_is_symmetric_and_resampled():
    ch = _channel(ChannelModel(switch_prob=0.5, switch_every=3), n=6, envs=50)
    index, mask = ch.index, ch.mask
    patterns = []
    for _ in range(9):
        active = ch.topology().copy()
        ch.transmit(np.zeros((50, 6, 2)))
        for i in range(6):
            for k in range(mask.shape[1]):
                if mask[i, k]:
                    j = index[i, k]
                    back = list(index[j]).index(i)
                    assert np.array_equal(active[:, i, k], active[:, j, back])  # an edge switches as one
        patterns.append(active)
    assert np.array_equal(patterns[0], patterns[2]) and not np.array_equal(patterns[0], patterns[3])
    assert 0.3 < patterns[0][:, mask].mean() < 0.7


@pytest.mark.parametrize(
    "bad, match", [({"delay": -1}, "delay"), ({"drop": 1.0}, "drop"), ({"switch_every": 0}, "switch_every")]
)
def test_channel_rejects_bad_parameters(bad, match):
    with pytest.raises(ValueError, match=match):
        ChannelModel(**bad)


def test_delay_changes_force_law_actions():
    core = pz_envs.make_batched("formation", num_envs=2, n_robots=4, topology="ring", control="force", seed=0)
    head = _perturb(make_policy("icnn", core.layout), 0)
    core.reset(seed=3)
    ideal = DecentralisedTeam(core, Policy.of_law(head), ChannelModel()).act()[0]
    delayed = DecentralisedTeam(core, Policy.of_law(head), ChannelModel(delay=1)).act()[0]
    assert np.abs(ideal - delayed).max() > 1e-3  # the neighbours' aggregates have not arrived yet


@pytest.mark.parametrize("second_order", [False, True])
@pytest.mark.parametrize("policy", ["icnn", "linear"])
def test_export_round_trip(tmp_path, policy, second_order):
    core = pz_envs.make_batched(
        "formation", num_envs=4, n_robots=5, topology="random", seed=2, control="force" if second_order else "velocity"
    )
    head = _perturb(make_policy(policy, core.layout), 1)
    path = export_controller(head, tmp_path)
    spec = importlib.util.spec_from_file_location("standalone_copy", tmp_path / "standalone.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert "torch" not in (tmp_path / "standalone.py").read_text()
    ctrl = module.ConsensusController.load(path)
    obs, _ = core.reset(seed=0)
    for _ in range(3):
        with torch.no_grad():
            expected = head.double()(torch.from_numpy(obs).double()).numpy()
        np.testing.assert_allclose(ctrl.act(obs), expected, rtol=1e-9, atol=1e-10)
        obs, *_ = core.step(expected)
    # the exported controller also runs a decentralised team
    team = DecentralisedTeam(core, ctrl, ChannelModel())
    np.testing.assert_allclose(
        team.act()[0], head(torch.from_numpy(core.observe()[0]).double()).detach().numpy(), rtol=1e-5, atol=1e-6
    )
    core.close()


def test_export_refuses_non_consensus_heads(tmp_path):
    core = pz_envs.make_batched("formation", num_envs=1, n_robots=3, absolute_positions=True)
    with pytest.raises(ValueError, match="only consensus heads"):
        export_controller(make_policy("fcnn", core.layout), tmp_path)


def test_execute_cli_writes_metrics_with_exported_controller(tmp_path):
    import csv
    import json

    from algos_helpers import tiny_config

    from algos.execute import main as execute_main
    from algos.trainer import Trainer

    Trainer(tiny_config(tmp_path, "policy=icnn", "task.control=force", "total_frames=100")).train()
    out = tmp_path / "exec"
    summary = execute_main(
        [
            f"checkpoint={tmp_path}/checkpoints/last.pt",
            "delay=2",
            "drop=0.1",
            "episodes=3",
            "export=true",
            "video=false",
            f"out_dir={out}",
        ]
    )
    assert summary["delay"] == 2 and summary["drop"] == 0.1 and summary["exported_controller"]
    assert json.loads((out / "summary.json").read_text()) == summary
    with open(out / "metrics.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 3
    assert (out / "controller" / "controller.npz").is_file() and (out / "controller" / "standalone.py").is_file()


@pytest.mark.slow
def test_execute_cli_bad_channel_is_one_line(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    from algos_helpers import tiny_config

    from algos.trainer import Trainer

    Trainer(tiny_config(tmp_path, "policy=linear", "total_frames=100")).train()
    proc = subprocess.run(
        [sys.executable, "-m", "algos.execute", f"checkpoint={tmp_path}/checkpoints/last.pt", "drop=1.5"],
        cwd=Path(__file__).resolve().parents[1],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and lines == ["error: drop must be a probability in [0, 1), got 1.5"]


def test_a_centralised_policy_is_refused_by_decentralised_execution():
    from marl_consensus import CentralFCNNHead

    core = pz_envs.make_batched("formation", num_envs=2, absolute_positions=True)
    with pytest.raises(ValueError, match="CentralFCNNHead is centralised"):
        DecentralisedTeam(core, Policy.of_law(CentralFCNNHead(core.layout, n_agents=3)), ChannelModel())
