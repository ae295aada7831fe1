"""Bad input gets one clear line, nothing is accepted silently, nothing is lost.

Tables of the cases a careful user tried (configs, checkpoints, files, the PettingZoo face and the core),
each with the one line it must give; then the fixes that change a result rather than raise (resume, random
graphs, duplicated sweeps, torn rows, full disks).
"""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from algos_helpers import tiny_config

import pz_envs
from algos import files
from algos.config import ConfigError, validate
from algos.trainer import Trainer

ROOT = Path(__file__).resolve().parents[1]


def one_line(err: Exception) -> str:
    text = str(err)
    assert "\n" not in text, text
    return text


# --- configs --------------------------------------------------------------------------------------------------

BAD_CONFIGS = [
    (["+algo.lrr=0.1"], r"unknown config key 'algo\.lrr'; valid keys of algo: name, critic_lr, "),
    (["+algo.lr=0.1"], r"unknown config key 'algo\.lr'; valid keys of algo: name, critic_lr, "),  # the critic's
    (["+wandb.projct=x"], r"unknown config key 'wandb\.projct'; valid keys of wandb: mode, project"),
    (["algo.critic_lr=inf"], r"algo\.critic_lr must be a finite number, got inf"),
    (["policy.lr=nan"], r"policy\.lr must be a finite number, got nan"),
    (["policy.lr=-0.001"], r"policy\.lr must be > 0, got -0\.001"),
    (["algo.critic_lr=0"], r"algo\.critic_lr must be > 0, got 0"),
    (["+task.kwargs.control_cost=nan"], r"task\.kwargs\.control_cost must be a finite number, got nan"),
    (["task.episode_length=0"], r"task\.episode_length must be >= 1 or null"),
    (["torch_threads=0"], r"torch_threads must be >= 1 or null"),
    (["seed=-1"], r"seed must be None or a non-negative integer, got -1"),
    (["nthread=-1"], r"nthread must be >= 1 or null"),
    (
        ["task=pettingzoo", "backend=pettingzoo", "policy=fcnn", "task.entry_point=no_colon"],
        r"task\.entry_point must be 'package\.module:function', got 'no_colon'",
    ),
    (
        ["topology=custom", "topology.adjacency=[[0,1],[1,0]]"],
        r"topology\.adjacency has 2 robots but n_robots=3; pass n_robots=2",
    ),
    # evaluate=true: the evaluation's settings are checked before training, not after it
    (["evaluate=true", "eval.modes=[stochastik]"], r"modes must be a list of distinct deterministic \| stochastic"),
    (["evaluate=true", "eval.trials=0"], r"trials must be >= 1, got 0"),
    (["evaluate=true", "eval.direction=[0,0,0]"], r"direction must be a non-zero finite \[dx, dy, dz\]"),
    # once raw tracebacks (issue 32)
    (["algo.critic_hidden=[64,-4]"], r"algo\.critic_hidden must be layer sizes >= 1, got \[64, -4\]"),
    (["device=cuda:99"], r"device=cuda:99, but this torch build \(.*\) (has no CUDA|sees \d+ GPU\(s\)); valid: cpu"),
    (["device=tpu"], r"device must be 'cpu' or 'cuda\[:i\]', got 'tpu'"),
    (["seed=18446744073709551617"], r"seed must be < 2\*\*63 \(torch seeds are 64-bit integers\), got 1844"),
    # once accepted and ignored (issue 32)
    (["topology=ring", "topology.adjacency=[[0,1],[1,0]]"], r"topology\.adjacency is for topology=custom only"),
    (["topology=random", "+topology.kwargs.p=0.3"], r"random graph model 'geometric' takes radius, not p"),
    (
        ["topology=random", "topology.kwargs.model=erdos_renyi", "+topology.kwargs.radius=0.3"],
        r"random graph model 'erdos_renyi' takes p, not radius",
    ),
    (["exploration=white", "exploration.sde_std=0.5"], r"exploration\.sde_std is for exploration=gsde only"),
]


@pytest.mark.parametrize("overrides, message", BAD_CONFIGS)
def test_bad_config_is_one_line(tmp_path, overrides, message):
    with pytest.raises(ConfigError, match=message) as err:
        validate(tiny_config(tmp_path, *overrides))
    one_line(err.value)


BAD_OVERRIDES = [  # a command line's overrides (algos.config.check_overrides, before Hydra starts)
    (["evaluate=2"], r"^evaluate must be true or false, got 2$"),
    (["resume=yes"], r"^resume must be true or false, got 'yes'$"),
    (["eval.video=1"], r"^eval\.video must be true or false, got 1$"),
    (["policy.absolute_positions=on"], r"^policy\.absolute_positions must be true or false, got 'on'$"),
    (["evaluate=true,0"], r"^evaluate must be true or false, got 0$"),  # a swept value too
    (["seed=[1"], r"^cannot parse the override 'seed=\[1': no viable alternative at input '\[1'$"),
]


@pytest.mark.parametrize("argv, message", BAD_OVERRIDES)
def test_bad_override_is_one_line(argv, message):
    from algos.config import check_overrides

    with pytest.raises(ConfigError, match=message) as err:
        check_overrides(argv)
    one_line(err.value)


BAD_TRAINERS = [  # refused by the Trainer, before the first iteration
    (["policy=fcnn", "+policy.kwargs.hidden_sizes=[-3,4]"], r"the FCNN baseline has two hidden layers of >= 1 units"),
    (["policy=normflow", "policy.absolute_positions=true", "policy.kwargs.hidden=0"], r"n_flows and hidden must be"),
    (["+task.kwargs.tolerance=-0.1"], r"task 'formation': tolerance must be >= 0, got -0\.1"),
    (["+task.kwargs.mass=heavy"], r"task 'formation': mass must be a finite number, got 'heavy'"),
    (["+task.kwargs.robot_radius=true"], r"task 'formation': robot_radius must be a finite number, got True"),
]


@pytest.mark.parametrize("overrides, message", BAD_TRAINERS)
def test_bad_trainer_input_is_one_line(tmp_path, overrides, message):
    with pytest.raises(ConfigError, match=message) as err:
        Trainer(tiny_config(tmp_path, *overrides))
    one_line(err.value)
    assert not (tmp_path / "checkpoints").exists()


def test_online_wandb_without_a_key_is_refused_before_training(tmp_path, monkeypatch):
    for key in ("WANDB_API_KEY", "WANDB_MODE", "WANDB_BASE_URL", "NETRC"):
        monkeypatch.delenv(key, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))  # no ~/.netrc, no wandb settings
    monkeypatch.setenv("WANDB_CONFIG_DIR", str(tmp_path / "home" / ".config" / "wandb"))
    with pytest.raises(
        ConfigError, match=r"^wandb\.mode=online: .*; log in \(wandb login, or set WANDB_API_KEY\)"
    ) as err:
        Trainer(tiny_config(tmp_path / "run", "wandb.mode=online"))
    one_line(err.value)


def test_a_team_too_large_for_memory_is_refused_before_allocating(tmp_path, monkeypatch):
    from pz_envs import memory

    with pytest.raises(ValueError, match=r"^the graph of 1000000 robots needs at least [\d.e+]+ GiB, more than") as err:
        pz_envs.make_batched("formation", n_robots=10**6)
    one_line(err.value)
    with pytest.raises(ValueError, match=r"^observing 100000 simulations of 300 robots \(299 neighbours each\)"):
        pz_envs.make_batched("formation", num_envs=100_000, n_robots=300)
    monkeypatch.setattr(memory, "available_bytes", lambda: 8192)  # the core fits, one PPO iteration does not
    with pytest.raises(
        ConfigError, match=r"^one PPO iteration \(100 frames of 3 robots\) needs at least .* lower num_envs"
    ):
        Trainer(tiny_config(tmp_path))


def test_evaluation_settings_that_do_not_fit_the_task_are_refused_before_training(tmp_path, monkeypatch):
    from algos.train import run

    cases = [
        (["eval.displacements=[0,2e6]"], r"displacement must be 2 finite numbers of at most 1e\+06 m"),
        (
            ["eval.direction=[0,0,1]"],
            r"direction \[0\.0, 0\.0, 1\.0\] has a vertical part, but task 'formation' is planar",
        ),
        (["eval.video=true"], r"video=true, but no video can be made here \(RuntimeError: no EGL here\)"),
    ]

    def no_gl(self, *args, **kwargs):
        raise RuntimeError("no EGL here")

    monkeypatch.setattr(pz_envs.BatchedMultiRobotEnv, "render", no_gl)
    for overrides, message in cases:
        with pytest.raises(ConfigError, match=message) as err:
            run(tiny_config(tmp_path, "evaluate=true", "eval.video=false", "eval.trials=2", *overrides))
        one_line(err.value)
        assert not (tmp_path / "checkpoints").exists(), "refused after training"


def test_custom_adjacency_sets_the_team_size(tmp_path):
    validate(tiny_config(tmp_path, "topology=custom", "topology.adjacency=[[0,1],[1,0]]", "n_robots=2"))
    with pytest.raises(ValueError, match="adjacency matrix has 2 robots but n_robots=3"):
        pz_envs.make_batched("formation", n_robots=3, topology=[[0, 1], [1, 0]])
    assert pz_envs.make_batched("formation", topology=[[0, 1], [1, 0]]).n_robots == 2


def test_entry_point_that_does_not_import_is_one_line(tmp_path):
    cfg = tiny_config(
        tmp_path,
        "task=pettingzoo",
        "backend=pettingzoo",
        "policy=fcnn",
        "task.episode_length=5",
        "task.entry_point=no_such_module_xyz:make",
    )
    with pytest.raises(ConfigError, match=r"cannot import module 'no_such_module_xyz'") as err:
        Trainer(cfg)
    one_line(err.value)
    cfg = tiny_config(
        tmp_path,
        "task=pettingzoo",
        "backend=pettingzoo",
        "policy=fcnn",
        "task.episode_length=5",
        "task.entry_point=json:no_such_function",
    )
    with pytest.raises(ConfigError, match=r"module 'json' has no 'no_such_function'"):
        Trainer(cfg)
    cfg.task.entry_point = "os:getcwd"  # imports and runs, but is no env
    with pytest.raises(ConfigError, match=r"'os:getcwd' returned a str, not a PettingZoo ParallelEnv \(it lacks possi"):
        Trainer(cfg)


def test_resume_refuses_a_changed_config_naming_the_keys(tmp_path):
    Trainer(tiny_config(tmp_path, "total_frames=200")).train()
    with pytest.raises(
        ConfigError,
        match=r"resume refused: the config differs from the checkpoint's in "
        r"policy\.lr \(0\.003 -> 1e-05\)",
    ) as err:
        Trainer(tiny_config(tmp_path, "resume=true", "policy.lr=1e-5"))
    one_line(err.value)
    with pytest.raises(ConfigError, match=r"seed \(0 -> 1\)"):
        Trainer(tiny_config(tmp_path, "resume=true", "seed=1"))
    trainer = Trainer(tiny_config(tmp_path, "resume=true", "total_frames=300", "progress=true"))  # safe keys
    assert trainer.frames == 200


def test_training_stops_at_the_first_non_finite_loss(tmp_path):
    trainer = Trainer(tiny_config(tmp_path))
    with torch.no_grad():
        next(trainer.critic.parameters()).fill_(float("nan"))
    with pytest.raises(
        ConfigError,
        match=r"training stopped: non-finite .*loss_critic at iteration 1, epoch 1, "
        r"minibatch 1; lower policy\.lr or algo\.critic_lr",
    ) as err:
        trainer.train()
    one_line(err.value)


# --- checkpoints ----------------------------------------------------------------------------------------------


def _corrupt(path: Path, kind: str) -> None:
    data = path.read_bytes()
    if kind == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif kind == "zero-byte":
        path.write_bytes(b"")
    elif kind == "flipped-byte":
        middle = len(data) // 2  # inside a tensor: torch.load alone would return changed weights
        path.write_bytes(data[:middle] + bytes([data[middle] ^ 0xFF]) + data[middle + 1 :])
    elif kind == "random":
        path.write_bytes(np.random.default_rng(0).bytes(len(data)))
    elif kind == "text":
        path.write_text("not a checkpoint\n")
    elif kind == "nan-weight":
        state = torch.load(path, weights_only=True)
        key = next(k for k, v in state["policy"].items() if v.is_floating_point())
        state["policy"][key] = torch.full_like(state["policy"][key], float("nan"))
        files.save_checkpoint(path, state)
    elif kind == "no-config":
        state = torch.load(path, weights_only=True)
        del state["config"]
        torch.save(state, path)
    elif kind == "edited-config":
        state = torch.load(path, weights_only=True)
        state["config"]["n_robots"] = 6
        torch.save(state, path)
    else:
        raise AssertionError(kind)


CHECKPOINT_FAULTS = {
    "truncated": "unreadable",
    "zero-byte": "unreadable",
    "flipped-byte": "unreadable",
    "random": "unreadable",
    "text": "unreadable",
    "nan-weight": "non-finite values in policy weight",
    "no-config": "lacks config",
    "edited-config": "its config was changed after training",
}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    run = tmp_path_factory.mktemp("trained")
    Trainer(tiny_config(run, "total_frames=200")).train()
    return run


@pytest.mark.parametrize("kind", CHECKPOINT_FAULTS)
def test_corrupt_checkpoint_is_one_line_everywhere(trained, tmp_path, kind):
    from algos.bench.aggregate import aggregate
    from algos.bench.identity import mark_done
    from algos.evaluate import evaluate_checkpoint
    from algos.execute import execute, execute_args

    run = tmp_path / "run"
    shutil.copytree(trained, run)
    path = run / "checkpoints" / "last.pt"
    _corrupt(path, kind)
    message = CHECKPOINT_FAULTS[kind]
    for action in (
        lambda: evaluate_checkpoint(path, [0.0], 2, tmp_path / "eval", video=False),
        lambda: execute(execute_args(checkpoint=str(path), episodes=1, video=False)),
        lambda: Trainer(tiny_config(run, "total_frames=200", "resume=true")),
    ):
        with pytest.raises(ConfigError, match=message) as err:
            action()
        one_line(err.value)
    shutil.rmtree(run / ".hydra", ignore_errors=True)  # aggregate then reads the config from the checkpoint
    mark_done(run, "x", 200, 1.0)
    with pytest.raises(ConfigError, match=message):
        aggregate(tmp_path, tmp_path / "out")


# --- files ----------------------------------------------------------------------------------------------------


def test_failed_writes_are_one_line_and_leave_no_temporary_file(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(files.WriteError, match=r"cannot write .*a_file/sub/x\.csv") as err:
        files.write_atomic(blocker / "sub" / "x.csv", "a,b\n")
    one_line(err.value)
    with pytest.raises(files.WriteError, match="cannot write in"):
        files.writable_dir(blocker / "run")

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    (tmp_path / "out").mkdir()
    with pytest.raises(files.WriteError, match="No space left on device"):
        files.write_atomic(tmp_path / "out" / "x.json", "{}")
    assert list((tmp_path / "out").iterdir()) == []


def test_disk_full_stops_training_in_one_line_with_the_checkpoint_intact(tmp_path, monkeypatch):
    trainer = Trainer(tiny_config(tmp_path, "total_frames=300"))
    real, calls = files.write_atomic, []

    def fill_disk_on_second_checkpoint(path, data):
        calls.append(path)
        if len(calls) == 2:
            raise files.WriteError(f"cannot write {path}: No space left on device")
        return real(path, data)

    monkeypatch.setattr(files, "write_atomic", fill_disk_on_second_checkpoint)
    with pytest.raises(ConfigError, match="No space left on device"):
        trainer.train()
    monkeypatch.setattr(files, "write_atomic", real)
    assert files.load_checkpoint(tmp_path / "checkpoints" / "last.pt")["frames"] == 100
    assert Trainer(tiny_config(tmp_path, "total_frames=300", "resume=true")).frames == 100


def test_a_sweep_folder_that_cannot_be_written_is_one_line_before_any_job(tmp_path, monkeypatch):
    from algos.bench.sweep import check_sweep

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for folder, message in (
        (blocker / "sweep", r"cannot write in .*a_file: "),
        ("/sys/sweep", r"cannot write in /sys: "),
    ):
        with pytest.raises(files.WriteError, match=message) as err:  # /sys: read-only, for root as well
            check_sweep(["+experiment=smoke", f"hydra.sweep.dir={folder}"])
        one_line(err.value)

    def full(self, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(Path, "write_bytes", full)
    with pytest.raises(files.WriteError, match=r"cannot write in .*: No space left on device"):
        check_sweep(["+experiment=smoke", f"hydra.sweep.dir={tmp_path / 'sweep'}"])
    assert not (tmp_path / "sweep").exists()


def test_resume_drops_a_torn_csv_row(tmp_path):
    from algos.loggers import read_scalars, scalars_dir

    Trainer(tiny_config(tmp_path, "total_frames=200")).train()
    ret = scalars_dir(tmp_path) / "train" / "return.csv"
    ret.write_text(ret.read_text() + "300,1.2")  # a crash in the middle of a row: no newline
    assert read_scalars(tmp_path)["train/return"][-1][0] == 200  # readers skip it
    Trainer(tiny_config(tmp_path, "total_frames=300", "resume=true")).train()
    steps = [s for s, _ in read_scalars(tmp_path)["train/return"]]
    assert steps == [100, 200, 300] and all(line.count(",") == 1 for line in ret.read_text().splitlines())


def test_compare_refuses_non_finite_and_binary_files(tmp_path):
    from algos.bench.compare import compare

    header = "task,topology,n_robots,policy,algo,frames,seed,return\n"
    mine = tmp_path / "mine.csv"
    mine.write_text(header + "formation,complete,3,x,mappo,200,0,inf\n")
    with pytest.raises(ConfigError, match=r"mine\.csv, row 2, column return: expected a finite number, got 'inf'"):
        compare(mine, [mine])
    binary = tmp_path / "binary.csv"
    binary.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ConfigError, match=r"binary\.csv: not a CSV text file"):
        compare(binary, [mine])


def test_aggregate_skips_unreadable_and_duplicated_runs(tmp_path, capsys):
    from test_bench import make_run

    from algos.bench.aggregate import aggregate

    for seed in range(3):
        make_run(tmp_path / "sweep", "icnn", seed, returns=[1.0, float(seed)])
    bad = make_run(tmp_path / "sweep", "fcnn", 0)
    (bad / "csv" / "scalars" / "train" / "return.csv").write_text("100,1.0\n200,nan\n")
    torn = make_run(tmp_path / "sweep", "fcnn", 1)
    (torn / "done.json").write_text('{"config_h')
    shutil.copytree(tmp_path / "sweep", tmp_path / "copy_of_sweep")
    runs_csv, board_csv = aggregate(tmp_path, tmp_path / "out")
    err = capsys.readouterr().err
    assert "return.csv, row 2, column value: expected a finite number" in err and "done.json: not JSON" in err
    assert err.count("the same run") == 3
    board = runs_csv.read_text().splitlines()
    assert len(board) == 1 + 3  # header + the three icnn seeds, once each


# --- the PettingZoo face and the batched core -----------------------------------------------------------------


def _pz():
    env = pz_envs.make("formation", episode_length=3)
    env.reset(seed=0)
    return env


ZERO = np.zeros(2, dtype=np.float32)
BAD_STEPS = [
    ({"robot_0": ZERO, "robot_1": ZERO, "robot_2": ZERO, "robot_99": ZERO}, r"action for unknown agent 'robot_99'"),
    (
        {"robot_0": ZERO.astype(complex), "robot_1": ZERO, "robot_2": ZERO},
        r"action of agent robot_0 must be real numbers",
    ),
    ({"robot_0": "up", "robot_1": ZERO, "robot_2": ZERO}, r"action of agent robot_0 must be real numbers"),
    ({"robot_0": ZERO, "robot_1": ZERO}, r"no action for agent robot_2"),
    ([ZERO, ZERO, ZERO], r"actions must be a dict"),
]


@pytest.mark.parametrize("actions, message", BAD_STEPS)
def test_bad_parallel_step_is_one_line(actions, message):
    with pytest.raises(ValueError, match=message) as err:
        _pz().step(actions)
    one_line(err.value)


@pytest.mark.parametrize("seed", [-1, 1.5, "7", True], ids=repr)
def test_bad_seed_is_one_line(seed):
    message = r"^seed must be None or a non-negative integer, got "
    with pytest.raises(ValueError, match=message):
        pz_envs.make_batched("formation", num_envs=2, seed=seed)
    with pytest.raises(ValueError, match=message):
        pz_envs.make_batched("formation", num_envs=2).reset(seed=seed)
    with pytest.raises(ValueError, match=message):
        _pz().reset(seed=seed)


BAD_DISPLACEMENTS = [
    list(range(10)),
    [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]],
    [1.0],
    [np.nan, 0.0],
    [1.0, 0.0, 2.0],
    [1 + 2j, 0.0],
    "far",
    [],
]


@pytest.mark.parametrize("displacement", BAD_DISPLACEMENTS, ids=str)
def test_bad_displacement_is_one_line(displacement):
    core = pz_envs.make_batched("formation", num_envs=2)
    with pytest.raises(ValueError, match=r"displacement must be 2 finite numbers of at most") as err:
        core.reset(options={"displacement": displacement})
    one_line(err.value)
    with pytest.raises(ValueError, match=r"displacement must be 2 finite numbers of at most"):
        _pz().reset(options={"displacement": displacement})
    core3 = pz_envs.make_batched("multi_insertion", num_envs=1)
    with pytest.raises(ValueError, match=r"displacement must be 3 finite numbers of at most"):
        core3.reset(options={"displacement": np.ones((5, 5))})


def test_reset_options_typo():
    core = pz_envs.make_batched("formation", num_envs=1)
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['displacment'\]; valid: displacement"):
        core.reset(options={"displacment": [1.0, 0.0]})
    with pytest.warns(UserWarning, match=r"reset option\(s\) \['displacment'\] ignored; valid: displacement"):
        pz_envs.make("formation").reset(options={"displacment": [1.0, 0.0]})


def test_no_step_after_the_episode_end():
    env = _pz()
    for _ in range(3):
        env.step({a: ZERO for a in env.agents})
    assert env.agents == []
    for actions in ({}, {a: ZERO for a in env.possible_agents}):
        with pytest.raises(ValueError, match=r"the episode is over \(no agents left\): call reset\(\)"):
            env.step(actions)
    core = pz_envs.make_batched("formation", num_envs=2, episode_length=2)
    core.reset(seed=0)
    for _ in range(2):
        core.step(np.zeros((2, 3, 2)))
    with pytest.raises(ValueError, match=r"simulation\(s\) \[0, 1\] reached the episode end \(t = 2\)"):
        core.step(np.zeros((2, 3, 2)))


def test_random_graph_is_reproducible_without_a_seed():
    a, b = (pz_envs.make("formation", n_robots=8, topology="random") for _ in range(2))
    np.testing.assert_array_equal(a.core.graph.adjacency, b.core.graph.adjacency)
    obs_a, _ = a.reset(seed=5)
    obs_b, _ = b.reset(seed=5)
    for agent in a.agents:
        np.testing.assert_array_equal(obs_a[agent], obs_b[agent])
    c = pz_envs.make("formation", n_robots=8, topology="random", seed=3)
    assert not np.array_equal(a.core.graph.adjacency, c.core.graph.adjacency)


def test_consensus_laws_refuse_misshapen_teams():
    from marl_consensus import ICNNPotential, consensus_force, consensus_velocity, make_graph

    lap, pot = make_graph("ring", 4).laplacian, ICNNPotential(3)
    for x, message in (
        (torch.zeros(4, 2), "x has dimension 2 but the potential has dim 3"),
        (torch.zeros(5, 3), r"laplacian has shape \(4, 4\), x has 5 robots"),
        (torch.zeros(4, 3, dtype=torch.int64), "x must be a floating-point tensor"),
    ):
        with pytest.raises(ValueError, match=message):
            consensus_velocity(pot, lap, x)
    with pytest.raises(ValueError, match="xdot must be a tensor shaped like x"):
        consensus_force(pot, lap, torch.zeros(4, 3), torch.zeros(4, 2), 1.0)


def test_evaluate_and_execute_refuse_bad_displacements(trained, tmp_path):
    from algos.evaluate import evaluate_checkpoint
    from algos.execute import execute, execute_args

    ckpt = trained / "checkpoints" / "last.pt"
    for bad in ([], [float("nan")]):
        with pytest.raises(ConfigError, match="displacements must be a non-empty list of finite distances"):
            evaluate_checkpoint(ckpt, bad, 2, tmp_path / "eval", video=False)
    with pytest.raises(ConfigError, match="displacement must be 2 finite numbers"):
        execute(execute_args(checkpoint=str(ckpt), displacement=[1.0], episodes=1, video=False, out_dir=str(tmp_path)))


def test_evaluate_and_execute_refuse_a_negative_seed(trained, tmp_path):
    from algos.evaluate import main as evaluate_main
    from algos.execute import execute, execute_args

    ckpt = trained / "checkpoints" / "last.pt"
    with pytest.raises(ConfigError, match="^seed must be None or a non-negative integer, got -5$"):
        evaluate_main([f"checkpoint={ckpt}", "seed=-5", f"out_dir={tmp_path}"])
    with pytest.raises(ConfigError, match="^seed must be None or a non-negative integer, got -5$"):
        execute(execute_args(checkpoint=str(ckpt), seed=-5, episodes=1, video=False, out_dir=str(tmp_path)))


def test_evaluate_and_execute_refuse_what_does_not_fit(trained, tmp_path):
    from algos.evaluate import evaluate_checkpoint
    from algos.evaluate import main as evaluate_main
    from algos.execute import execute, execute_args

    ckpt = trained / "checkpoints" / "last.pt"
    with pytest.raises(ConfigError, match=r"direction \[0\.0, 0\.0, 1\.0\] has a vertical part, but task 'formation'"):
        evaluate_checkpoint(ckpt, [0.0, 0.1], 2, tmp_path / "eval", video=False, direction=[0, 0, 1])
    with pytest.raises(ConfigError, match=r"^video must be true or false, got 2$"):
        evaluate_main([f"checkpoint={ckpt}", "video=2"])
    with pytest.raises(ConfigError, match=r"^video must be true or false, got 'no'$"):  # the Python API too
        evaluate_checkpoint(ckpt, [0.0], 2, tmp_path / "eval", video="no")
    for tol in (-1.0, float("nan"), float("inf"), 0.0):
        with pytest.raises(ConfigError, match=r"^tol must be a finite distance > 0 \(m\), got "):
            execute(execute_args(checkpoint=str(ckpt), tol=tol, episodes=1, video=False, out_dir=str(tmp_path)))
    with pytest.raises(ConfigError, match=r"^export must be true or false, got 'no'$"):  # the Python API too
        execute(execute_args(checkpoint=str(ckpt), export="no", episodes=1, video=False, out_dir=str(tmp_path)))


BAD_API_CALLS = [  # the Python API's keyword arguments: a refusal (ValueError) in one line
    (lambda: pz_envs.make_batched("formation", absolute_positions="no"), r"absolute_positions must be true or false"),
    (lambda: pz_envs.make_batched("formation", num_envs=True), r"num_envs must be an integer, got True"),
    (lambda: pz_envs.make_batched("formation", num_envs=2.5), r"num_envs must be an integer, got 2\.5"),
    (lambda: pz_envs.make_batched("formation", nthread="2"), r"nthread must be an integer or None, got '2'"),
    (lambda: pz_envs.make_batched("formation", nthread=0), r"nthread must be a positive integer, got 0"),
    (lambda: pz_envs.make_batched("formation", control_cost=True), r"control_cost must be a finite number or None"),
    (lambda: pz_envs.make_batched("formation", tolerance=float("nan")), r"tolerance must be a finite number, got nan"),
    (lambda: pz_envs.make_batched("formation", tolerance=-1), r"tolerance must be >= 0, got -1"),
    (lambda: pz_envs.make("formation", episode_length=2.0), r"episode_length must be an integer or None, got 2\.0"),
    (lambda: pz_envs.make_batched("formation", num_envs=3).reset(ids=[1.5]), r"reset ids must be integers in \[0, 3\)"),
    (
        lambda: pz_envs.make_batched("formation", num_envs=3).reset(ids=[True]),
        r"reset ids must be integers in \[0, 3\)",
    ),
    (
        lambda: pz_envs.make_batched("formation", num_envs=3).render(0.5),
        r"env_id must be an integer in \[0, 3\), got 0\.5",
    ),
    (lambda: pz_envs.make_batched("formation", num_envs=3).render(3), r"env_id must be an integer in \[0, 3\), got 3"),
]


@pytest.mark.parametrize("call, message", BAD_API_CALLS)
def test_bad_api_keyword_is_one_line(call, message):
    with pytest.raises(ValueError, match=message) as err:
        call()
    one_line(err.value)


def test_aggregate_names_a_run_without_its_evaluation(tmp_path, capsys):
    from test_bench import make_run

    from algos.bench.aggregate import aggregate

    for seed in range(3):
        make_run(tmp_path / "sweep", "icnn", seed, evaluation=[(0, 1.0), (0.5, 0.5)])
    bare = make_run(tmp_path / "sweep", "icnn", 3)  # no eval/eval.csv
    odd = make_run(tmp_path / "sweep", "icnn", 4, evaluation=[(0, 1.0)])
    (odd / "eval" / "eval.csv").write_text("displacement,rate\n0,1.0\n")  # lacks success_rate
    runs_csv, _ = aggregate(tmp_path / "sweep", tmp_path / "out")
    err = capsys.readouterr().err
    assert f"warning: {bare}: no eval/eval.csv: success@0, success@0.5 are empty for this run" in err
    assert f"missing column(s) success_rate; header is displacement, rate; {odd.name} is aggregated without" in err
    assert f"warning: {odd}: its eval/eval.csv lacks them: success@0, success@0.5" in err
    assert len(runs_csv.read_text().splitlines()) == 1 + 5  # every run aggregated


@pytest.mark.slow
def test_cli_errors_are_one_line_without_traceback(trained, tmp_path):
    ckpt = tmp_path / "broken.pt"
    ckpt.write_bytes(b"\x00" * 64)
    cases = [
        (["-m", "algos.evaluate", f"checkpoint={ckpt}", "video=false"], "is unreadable"),
        (["-m", "algos.train", "policy.lr=-1", f"run_dir={tmp_path / 'r'}"], "policy.lr must be > 0"),
    ]
    for argv, message in cases:
        out = subprocess.run([sys.executable, *argv], cwd=ROOT, capture_output=True, text=True)
        assert out.returncode == 2, out.stderr[-2000:]
        lines = [line for line in out.stderr.splitlines() if line.startswith("error:")]
        assert len(lines) == 1 and message in lines[0], out.stderr[-2000:]
        assert "Traceback" not in out.stderr
