"""The numpy-only controller: equal to the trained law for every head shape and input scale, and carrying
what a robot integration needs (task, version, commits, policy, units, frame, message schema)."""

import subprocess
import sys

import numpy as np
import pytest
import torch
from algos_helpers import tiny_config

import pz_envs
from algos.execute import load_exported
from algos.execute import main as execute_main
from algos.trainer import Trainer
from marl_consensus import make_policy
from marl_consensus.export import export_controller

HEADS = [
    ("icnn", {}),
    ("icnn", {"activation": "relu"}),
    ("icnn", {"hidden_sizes": [16, 8, 4]}),  # three layers of different widths
    ("linear", {}),
]


def _trained_like(head, seed=1):
    """The head with its parameters moved off their initial values (an anisotropic A among them)."""
    torch.manual_seed(seed)
    with torch.no_grad():
        for p in head.parameters():
            p.add_(0.3 * torch.randn_like(p))
    return head


@pytest.mark.parametrize("control", ["velocity", "force"])
@pytest.mark.parametrize("name, kwargs", HEADS, ids=[f"{n}-{'-'.join(map(str, k.values()))}" for n, k in HEADS])
def test_export_equals_the_law_at_any_scale(tmp_path, name, kwargs, control):
    core = pz_envs.make_batched("formation", num_envs=3, n_robots=6, topology="random", seed=3, control=control)
    head = _trained_like(make_policy(name, core.layout, **kwargs)).double()
    npz = export_controller(head, tmp_path)
    ctrl = load_exported(tmp_path).ConsensusController.load(npz)
    obs, _ = core.reset(seed=0)
    for scale in (1.0, 1e3):  # 1e3: pre-activations far beyond where exp is capped
        o = obs.astype(np.float64) * scale
        with torch.no_grad():
            expected = head(torch.from_numpy(o)).numpy()
        np.testing.assert_allclose(ctrl.act(o), expected, rtol=1e-9, atol=1e-10 * scale)  # a batch [E, n, size]
        np.testing.assert_allclose(ctrl.act(o[1, 2]), expected[1, 2], rtol=1e-9, atol=1e-10 * scale)  # one robot
        assert np.isfinite(ctrl.act(o)).all()
    y = np.random.default_rng(0).normal(size=(4, core.dim))
    with torch.no_grad():
        np.testing.assert_allclose(ctrl.gradient(y), head.potential.gradient(torch.from_numpy(y)).numpy(), rtol=1e-9)
    fast = load_exported(tmp_path).ConsensusController.load(npz, dtype=np.float32)  # the training precision
    u = fast.act(obs.astype(np.float64) * 1e3)
    assert u.dtype == np.float32 and np.isfinite(u).all()
    np.testing.assert_allclose(fast.act(obs), ctrl.act(obs.astype(np.float64)), rtol=1e-4, atol=1e-5)


def test_export_refuses_a_precision_it_does_not_compute_in(tmp_path):
    core = pz_envs.make_batched("formation", num_envs=1, n_robots=3, seed=0)
    npz = export_controller(make_policy("icnn", core.layout), tmp_path)
    with pytest.raises(ValueError, match="dtype must be float32 or float64, got float16"):
        load_exported(tmp_path).ConsensusController.load(npz, dtype=np.float16)


def test_law_metadata_says_frame_units_and_messages(tmp_path):
    core = pz_envs.make_batched("multi_insertion", num_envs=1, n_robots=4, topology="ring")
    head = _trained_like(make_policy("icnn", core.layout))
    npz = export_controller(head, tmp_path)
    meta = load_exported(tmp_path).ConsensusController.load(npz).metadata
    assert meta["units"]["action"].startswith("N") and "messages" in meta
    assert "same heading" in meta["frame"] and "anisotropic" in meta["frame"]
    eig = np.linalg.eigvalsh(head.potential.quadratic().detach().double().numpy())
    np.testing.assert_allclose(meta["quadratic_eigenvalues"], eig)
    assert meta["messages"]["values"] == "3 float64, m, in the shared frame (x, y, z)"
    assert meta["observation"] == {"rel": [2, 3], "mask": [2], "vel": [3], "nbr_aggregate": [2, 3]}
    linear = make_policy("linear", pz_envs.make_batched("formation", num_envs=1).layout)
    npz = export_controller(linear, tmp_path)
    meta = load_exported(tmp_path).ConsensusController.load(npz).metadata
    assert meta["messages"].startswith("none") and "own heading" in meta["frame"]  # u = -k y_i is equivariant


def test_executed_export_records_the_run_and_standalone_prints_it(tmp_path):
    Trainer(tiny_config(tmp_path, "policy=icnn", "task.control=force", "total_frames=100")).train()
    out = tmp_path / "exec"
    execute_main(
        [f"checkpoint={tmp_path}/checkpoints/last.pt", "episodes=2", "export=true", "video=false"] + [f"out_dir={out}"]
    )
    folder = out / "controller"
    meta = load_exported(folder).ConsensusController.load(folder / "controller.npz").metadata
    assert (meta["task"], meta["task_version"], meta["policy"]) == (
        "formation",
        pz_envs.task_version("formation"),
        "icnn",
    )
    assert (meta["control"], meta["n_robots"], meta["topology"]) == ("force", 3, "complete")
    assert meta["trained_by"]["commit"] == meta["exported_by"]["commit"] != "unknown"  # this checkout did both
    printed = subprocess.run(
        [sys.executable, "standalone.py", "controller.npz"], cwd=folder, capture_output=True, text=True, timeout=60
    )
    assert printed.returncode == 0, printed.stderr
    out = "\n" + printed.stdout
    assert all(f"\n{key}:" in out for key in meta)  # every item, one a line
    assert "\ntask: formation\n" in out and "\nlaw: force, eq. (4), ICNN potential" in out
    assert "\n  action: N (a force per axis)\n" in out and "\n  sent: by every robot" in out
    assert "same heading for every robot" in out and "control_period 0.05" in out
