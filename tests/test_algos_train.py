"""End-to-end training on a real task: every policy, metrics, checkpoints, resume after kill -9, gradients."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from algos_helpers import TINY, tiny_config

from algos.loggers import read_scalars
from algos.trainer import Trainer

TIMING = ("time/", "perf/")
ROOT = Path(__file__).resolve().parents[1]


def deterministic(scalars):
    return {k: v for k, v in scalars.items() if not k.startswith(TIMING)}


@pytest.mark.parametrize(
    "policy,algo", [("icnn", "mappo"), ("normflow", "mappo"), ("fcnn", "mappo"), ("linear", "mappo"), ("icnn", "ippo")]
)
def test_train_each_policy(tmp_path, policy, algo):
    metrics = Trainer(tiny_config(tmp_path, f"policy={policy}", f"algo={algo}")).train()
    scalars = read_scalars(tmp_path)
    for name in (
        "train/return",
        "train/success",
        "train/collisions",
        "loss/objective",
        "loss/critic",
        "policy/entropy",
        "policy/std",
        "perf/fps",
        "time/collect_s",
        "time/update_s",
    ):
        assert [s for s, _ in scalars[name]] == [100, 200, 300], name
    assert 0.0 <= metrics["train/success"] <= 1.0
    state = torch.load(tmp_path / "checkpoints" / "last.pt", weights_only=True)
    assert state["frames"] == 300 and state["iteration"] == 3
    assert state["config"]["policy"]["name"] == policy


@pytest.mark.parametrize("task", ["multi_insertion", "multi_placing", "insertion", "placing"])
def test_consensus_policy_trains_on_every_task(tmp_path, task):
    """The task's linear gains seed the consensus heads (a first-order task has no damping)."""
    Trainer(
        tiny_config(
            tmp_path,
            f"task={task}",
            "task.episode_length=5",
            "num_envs=2",
            "total_frames=10",
            "algo.minibatch_size=10",
            "policy=icnn",
        )
    ).train()
    assert torch.load(tmp_path / "checkpoints" / "last.pt", weights_only=True)["frames"] == 10


@pytest.mark.slow
def test_resume_after_kill_equals_uninterrupted(tmp_path):
    overrides = ["total_frames=2000", "checkpoint_every_frames=100"]
    killed = tmp_path / "killed"
    cmd = [sys.executable, "-m", "algos.train", *TINY, *overrides, f"run_dir={killed}"]
    proc = subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env={**os.environ, "PYTHONPATH": str(ROOT)}
    )
    last = killed / "checkpoints" / "last.pt"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if last.is_file() and torch.load(last, weights_only=True)["iteration"] >= 2:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    frames_at_kill = torch.load(last, weights_only=True)["frames"]
    assert frames_at_kill < 2000, "the run finished before it could be killed"

    Trainer(tiny_config(killed, *overrides, "resume=true")).train()
    Trainer(tiny_config(tmp_path / "straight", *overrides)).train()
    resumed, straight = deterministic(read_scalars(killed)), deterministic(read_scalars(tmp_path / "straight"))
    assert resumed == straight
    assert [s for s, _ in straight["train/return"]] == list(range(100, 2001, 100))


def test_icnn_gradient_through_collector_and_ppo(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, "policy=icnn"))
    batch = next(iter(trainer.collector))
    with torch.no_grad():
        trainer.loss.value_estimator(
            batch, params=trainer.loss.critic_network_params, target_params=trainer.loss.target_critic_network_params
        )
    out = trainer.loss(batch.reshape(-1))
    out["loss_objective"].backward()
    potential = trainer.policy.mean_head.potential
    for name, param in potential.named_parameters():
        assert param.grad is not None and param.grad.abs().sum() > 0, name
    trainer.collector.shutdown()


def test_pettingzoo_wrapper_path_trains_our_task(tmp_path):
    metrics = Trainer(
        tiny_config(tmp_path, "backend=pettingzoo", "policy=icnn", "num_envs=2", "total_frames=100")
    ).train()
    assert metrics["iteration"] == 2 and "train/return" in metrics


def test_third_party_parallel_env_trains_fcnn_and_refuses_consensus(tmp_path):
    from algos.config import ConfigError

    toy = [
        "task=pettingzoo",
        "task.entry_point=algos_helpers:ToyParallelEnv",
        "task.episode_length=10",
        "backend=pettingzoo",
        "total_frames=80",
    ]
    metrics = Trainer(tiny_config(tmp_path, *toy, "policy=fcnn")).train()
    assert metrics["iteration"] == 2
    with pytest.raises(ConfigError, match="policy 'icnn' needs neighbour observations"):
        Trainer(tiny_config(tmp_path, *toy, "policy=icnn"))


def test_insertion_gsde_experiment_composes_and_trains(tmp_path):
    """``+experiment=insertion_gsde`` (the round-4 learning settings) on multi_insertion, any policy."""
    from hydra import compose, initialize_config_dir

    from algos.config import CONF_DIR

    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose(
            "config",
            overrides=[
                "+experiment=insertion_gsde",
                "policy=fcnn",
                "task.episode_length=5",
                "num_envs=2",
                "total_frames=20",
                "algo.minibatch_size=10",
                "wandb.mode=disabled",
                "progress=false",
                f"run_dir={tmp_path}",
            ],
        )
    assert (cfg.task.name, cfg.exploration.name, cfg.algo.entropy_coeff) == ("multi_insertion", "gsde", 0.01)
    trainer = Trainer(cfg)
    assert trainer.env_info.core.length_scale == 0.03
    assert trainer.train()["iteration"] == 2
