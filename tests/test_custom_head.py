"""A head of one's own: its class states its capabilities and every consumer reads them (never a head's name);
``register_head`` refuses what it cannot take in one line; ``examples/custom_head.py`` trains, evaluates and
sweeps through the command line."""

import csv
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from algos_helpers import tiny_config

import marl_consensus
import pz_envs
from algos.channel import ChannelModel
from algos.config import ConfigError, validate
from algos.decentralised import DecentralisedTeam
from algos.policy import Policy
from marl_consensus import Head, export, head_class, make_policy, register_head

ROOT = Path(__file__).resolve().parents[1]
BUDGET = ["n_robots=3", "num_envs=4", "task.episode_length=25", "total_frames=200", "algo.minibatch_size=50"]


class TeamMean(Head):
    """A toy centralised head on absolute positions: every robot moves to the team's mean."""

    decentralisable = False
    team_input = True
    absolute_positions = True

    def __init__(self, layout, n_agents: int):
        super().__init__()
        self.layout, self.n_agents = layout, n_agents

    def forward(self, obs):
        pos = self.layout.split(obs)["pos"]
        return pos.mean(-2, keepdim=True) - pos


@pytest.fixture
def team_mean(monkeypatch):
    monkeypatch.setitem(marl_consensus.HEADS, "team_mean", TeamMean)  # registered for this test only
    register_head("team_mean", TeamMean)  # the same class again: a module imported twice
    return TeamMean


@pytest.mark.parametrize(
    "name, cls, message",
    [
        ("my head", TeamMean, r"a head's name is a plain identifier .*got 'my head'"),
        ("mine", torch.nn.Linear, r"head 'mine' must be a subclass of marl_consensus.Head, got <class"),
        ("icnn", TeamMean, r"head 'icnn' is already registered \(ICNNConsensusHead\); pick another name"),
    ],
)
def test_register_head_refuses_in_one_line(name, cls, message):
    with pytest.raises(ValueError, match=message) as err:
        register_head(name, cls)
    assert "\n" not in str(err.value) and "icnn" in marl_consensus.HEADS and "mine" not in marl_consensus.HEADS


def test_unknown_head_names_the_valid_ones():
    with pytest.raises(ValueError, match=r"unknown policy 'nope'; valid: icnn, normflow, fcnn, linear, central_fcnn"):
        head_class("nope")


def test_consumers_read_a_registered_heads_capabilities(team_mean, tmp_path):
    core = pz_envs.make_batched("formation", num_envs=2, n_robots=3, absolute_positions=True)
    head = make_policy("team_mean", core.layout, n_agents=3)
    with pytest.raises(ValueError, match="TeamMean is centralised"):  # decentralisable = False
        DecentralisedTeam(core, Policy.of_law(head), ChannelModel())
    with pytest.raises(ValueError, match=r"only consensus heads \(icnn, linear\) export"):  # exportable = False
        export.export_controller(head, tmp_path)
    with pytest.raises(ConfigError, match="policy=team_mean needs policy.absolute_positions=true"):
        validate(tiny_config(tmp_path, "policy=custom", "policy.name=team_mean"))  # absolute_positions = True
    validate(tiny_config(tmp_path, "policy=custom", "policy.name=team_mean", "policy.absolute_positions=true"))


def run(argv, cwd) -> subprocess.CompletedProcess:
    out = subprocess.run([sys.executable, *argv], cwd=cwd, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
    return out


@pytest.mark.slow
def test_the_example_head_trains_evaluates_and_sweeps_through_the_command_line(tmp_path):
    shutil.copy(ROOT / "examples" / "custom_head.py", tmp_path / "custom_head.py")
    head = ["task.module=custom_head", "policy=custom", "policy.name=saturated"]
    run(["-m", "algos.train", *head, *BUDGET, "progress=false", "wandb.mode=disabled", "run_dir=run"], tmp_path)
    checkpoint = tmp_path / "run" / "checkpoints" / "last.pt"
    state = torch.load(checkpoint, weights_only=True)
    assert {"mean_head.potential.gain_raw", "mean_head.damping_raw"} <= set(state["policy"])  # the example's head
    evaluate = ["-m", "algos.evaluate", f"checkpoint={checkpoint}", "video=false", "trials=4", "displacements=[0,0.5]"]
    refused = subprocess.run([sys.executable, *evaluate], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "pass task_module='custom_head'" in refused.stderr  # never imported unasked
    run([*evaluate, "task_module=custom_head"], tmp_path)
    with open(tmp_path / "run" / "eval" / "eval.csv") as fh:
        assert [float(r["displacement"]) for r in csv.DictReader(fh)] == [0.0, 0.5]

    sweep = ["-m", "algos.bench.sweep", "+experiment=smoke", *head, *BUDGET, "topology=complete", "seed=0"]
    run(
        [*sweep, "eval.trials=4", "eval.displacements=[0,0.5]", "hydra.launcher.n_jobs=1", "hydra.sweep.dir=sweep"],
        tmp_path,
    )
    run(["-m", "algos.bench", "aggregate", "sweep"], tmp_path)
    with open(tmp_path / "sweep" / "sweep.csv") as fh:
        (row,) = csv.DictReader(fh)
    assert row["policy"] == "saturated" and row["success@0.5"] != ""
    assert row["decentralised"] == ""  # aggregation never imports the module: the head's capabilities are unknown there
