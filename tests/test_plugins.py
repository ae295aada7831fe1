"""Plug-ins and interop as a user meets them: an own task module through every CLI, a third-party PettingZoo
env (mpe2), marl-eval on our export, the exported controller in a numpy integrator, the console commands."""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from algos_helpers import tiny_config

from algos.config import ConfigError
from algos.trainer import Trainer

ROOT = Path(__file__).resolve().parents[1]


def run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    out = subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
    return out


@pytest.mark.slow
def test_own_task_module_through_every_cli(tmp_path):
    """examples/custom_task.py as the user's my_tasks.py: train, evaluate, execute and sweep by task.module
    (evaluation and execution name the module again: a checkpoint never imports it)."""
    shutil.copy(ROOT / "examples" / "custom_task.py", tmp_path / "my_tasks.py")
    task = [
        "task=custom",
        "task.module=my_tasks",
        "task.name=rendezvous",
        "n_robots=4",
        "num_envs=4",
        "task.episode_length=25",
        "total_frames=200",
        "algo.minibatch_size=50",
        "wandb.mode=disabled",
        "progress=false",
    ]
    run(["-m", "algos.train", *task, "run_dir=run"], tmp_path)
    ckpt = tmp_path / "run" / "checkpoints" / "last.pt"
    scalars = tmp_path / "run" / "csv" / "scalars"
    assert (scalars / "reward" / "spread_cost.csv").read_text().startswith("step,value\n")  # the task's own term
    evaluate = ["-m", "algos.evaluate", f"checkpoint={ckpt}", "trials=4", "displacements=[0,1]", "video=false"]
    refused = subprocess.run([sys.executable, *evaluate], cwd=tmp_path, capture_output=True, text=True)
    assert refused.returncode == 2 and "pass task_module='my_tasks'" in refused.stderr  # never taken from the file
    out = run([*evaluate, "task_module=my_tasks"], tmp_path)
    assert "displacement 1 m: success" in out.stdout and (tmp_path / "run" / "eval" / "eval.csv").is_file()
    run(
        [
            "-m",
            "algos.execute",
            f"checkpoint={ckpt}",
            "episodes=2",
            "video=false",
            "export=true",
            "task_module=my_tasks",
        ],
        tmp_path,
    )
    assert (tmp_path / "run" / "execute" / "delay0_drop0" / "metrics.csv").is_file()
    out = run(
        [
            "-m",
            "algos.bench.sweep",
            "+experiment=smoke",
            "hydra/launcher=basic",
            *task,
            "evaluate=false",
            "policy=icnn",
            "topology=complete",
            "seed=0",
            "hydra.sweep.dir=sweep",
        ],
        tmp_path,
    )
    assert "[sweep] 1/1 jobs ended" in out.stdout and len(list((tmp_path / "sweep").glob("*/done.json"))) == 1


def test_task_kwargs_cannot_set_what_the_config_sets(tmp_path):
    with pytest.raises(ConfigError, match=r"task\.kwargs\.n_robots is set by the config: use n_robots="):
        Trainer(tiny_config(tmp_path, "+task.kwargs.n_robots=4"))


@pytest.mark.slow
def test_mpe2_simple_spread_trains_and_evaluates_without_warnings(tmp_path):
    pytest.importorskip("mpe2", reason="mpe2 (third-party PettingZoo envs) is in the test extra")
    from algos.evaluate import evaluate_checkpoint

    cfg = tiny_config(
        tmp_path,
        "task=pettingzoo",
        "task.entry_point=algos_helpers:simple_spread",
        "backend=pettingzoo",
        "policy=fcnn",
        "task.episode_length=null",
        "num_envs=8",
        "total_frames=2000",
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        Trainer(cfg).train()
    outside = [w for w in caught if "outside" in str(w.message)]
    assert not outside, outside[0].message
    rows = evaluate_checkpoint(
        tmp_path / "checkpoints" / "last.pt", [0.0], 3, tmp_path / "eval", video=False, entry_point=cfg.task.entry_point
    )
    assert rows[0]["trials"] == 3 and rows[0]["return"] < 0  # simple_spread's rewards are distances, negative
    assert Path(cfg.run_dir).name == tmp_path.name
    with pytest.raises(ConfigError, match=r"task\.episode_length=50 but the env ends its episodes after 25 steps"):
        Trainer(tiny_config(tmp_path / "b", *cfg_overrides(cfg), "task.episode_length=50"))
    with pytest.raises(ConfigError, match=r"has a Discrete\(5\) action space; only Box"):
        Trainer(tiny_config(tmp_path / "c", *cfg_overrides(cfg), "+task.kwargs.continuous_actions=false"))


def cfg_overrides(cfg) -> list[str]:
    return ["task=pettingzoo", f"task.entry_point={cfg.task.entry_point}", "backend=pettingzoo", "policy=fcnn"]


def test_run_folders_are_unique_per_env():
    from algos.config import compose_config

    a = compose_config(
        ["task=pettingzoo", "task.entry_point=mpe2.simple_spread_v4:parallel_env"], return_hydra_config=True
    )
    b = compose_config(
        ["task=pettingzoo", "task.entry_point=mpe2.simple_tag_v4:parallel_env"], return_hydra_config=True
    )
    assert a.hydra.run.dir != b.hydra.run.dir and "simple_spread_v4-parallel_env" in a.hydra.run.dir


def test_marl_eval_export_names_the_unbalanced_settings(tmp_path):
    from test_bench import make_run

    from algos.bench.marl_eval import export
    from algos.files import SchemaError

    for policy, seeds in (("icnn", 2), ("fcnn", 1)):
        for seed in range(seeds):
            make_run(tmp_path, policy, seed, returns=[1.0, 2.0], success=[0.0, 1.0])
    with pytest.raises(
        SchemaError,
        match=r"no setting .* \(runs per policy: formation complete_n3_f200 \{'fcnn_mappo': 1, 'icnn_mappo': 2\}\)",
    ):
        export(tmp_path)


def test_marl_eval_reads_our_export(tmp_path):
    pytest.importorskip("marl_eval", reason="install id-marl-eval --no-deps and colorama (README, Install)")
    from marl_eval.utils.data_processing_utils import create_matrices_for_rliable, data_process_pipeline
    from marl_eval.utils.diagnose_data_errors import DiagnoseData
    from test_bench import make_run

    from algos.bench.aggregate import LEADERBOARD
    from algos.bench.marl_eval import export

    for policy in ("icnn", "fcnn"):
        for seed in range(3):
            make_run(
                tmp_path / "sweep",
                policy,
                seed,
                returns=[1.0, 2.0, 3.0],
                success=[0.0, 0.5, 1.0],
                evaluation=[(0, 1.0), (0.5, 0.5)],
            )
    make_run(tmp_path / "sweep", "icnn", 0, returns=[1.0, 2.0], success=[0.0, 1.0], topology="ring")  # fcnn not yet
    ours = export(tmp_path / "sweep")
    assert set(json.loads(ours.read_text())["formation"]) == {"complete_n3_f300"}  # the unbalanced setting left out
    for path in (ours, LEADERBOARD / "hard_marl_eval.json"):
        raw = json.loads(path.read_text())
        for env, checks in DiagnoseData(raw).check_data().items():  # an env per task
            assert all(checks.values()), (path, env, checks)
        for env in raw:  # one environment at a time: create_matrices_for_rliable rewrites the processed "extra"
            processed = data_process_pipeline(raw_data={env: raw[env]}, metrics_to_normalize=["return"])
            matrices, _ = create_matrices_for_rliable(
                data_dictionary=processed, environment_name=env, metrics_to_normalize=["return"]
            )
            assert {"mean_norm_return", "mean_success_rate"} <= set(matrices), (path, env)


def test_exported_controller_drives_a_numpy_team(tmp_path):
    from algos.execute import execute, execute_args

    Trainer(tiny_config(tmp_path, "total_frames=200")).train()
    execute(
        execute_args(
            checkpoint=str(tmp_path / "checkpoints" / "last.pt"),
            episodes=1,
            video=False,
            export=True,
            out_dir=str(tmp_path / "exec"),
        )
    )
    spec = importlib.util.spec_from_file_location("integrator", ROOT / "examples" / "integrator.py")
    integrator = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(integrator)
    assert integrator.main(str(tmp_path / "exec" / "controller"), steps=300) < 0.01  # the team reaches the formation
    arrays = dict(__import__("numpy").load(tmp_path / "exec" / "controller" / "controller.npz"))
    assert {"offsets", "action_low", "action_high", "control_period", "adjacency", "neighbor_index"} <= set(arrays)


@pytest.mark.slow
def test_every_cli_has_help_with_real_options(tmp_path):
    for module in ("algos.train", "algos.evaluate", "algos.execute", "algos.bench"):
        out = run(["-m", module, "--help"], tmp_path)
        assert "usage" in out.stdout.lower() or "powered by Hydra" in out.stdout, module
        assert "_schema" not in out.stdout, module
    assert "aggregate" in run(["-m", "algos.bench", "--help"], tmp_path).stdout


def test_aggregate_writes_beside_the_sweep_unless_published(tmp_path):
    from test_bench import make_run

    from algos.bench.aggregate import aggregate

    make_run(tmp_path / "sweep", "icnn", 0)
    runs_csv, board_csv = aggregate(tmp_path / "sweep")
    assert runs_csv.parent == tmp_path / "sweep" and board_csv.name == "sweep.csv"


@pytest.mark.slow
def test_console_commands_and_the_shipped_leaderboard_from_anywhere(tmp_path):
    """ic-* commands are installed; compare finds the shipped leaderboard (package data) outside the repository."""
    bench = shutil.which("ic-bench")
    if bench is None:
        pytest.skip("console commands not installed (pip install -e .)")
    for command in ("ic-train", "ic-evaluate", "ic-execute", "ic-sweep"):
        assert shutil.which(command), command
    mine = tmp_path / "mine.csv"
    mine.write_text(
        "task,topology,n_robots,policy,algo,frames,seed,return\n"
        + "".join(f"placing,complete,3,mine,mappo,1003200,{s},{130 + s}\n" for s in range(3))
    )
    out = subprocess.run(
        [bench, "compare", str(mine), "--metric", "return"], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "mine/mappo" in out.stdout and "icnn_relu/mappo" in out.stdout  # against the shipped paper rows
