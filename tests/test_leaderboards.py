"""The shipped leaderboards are what their commands make: each is the aggregate of its results store, every stored
run's config is the one the current code composes for it (its digest), and the rows record commits of this
repository; compare refuses rows of other task versions and warns about rows of other experiments."""

import csv
import json
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from algos.bench import reproduce
from algos.bench.aggregate import LEADERBOARD, aggregate
from algos.bench.compare import compare
from algos.bench.identity import config_hash
from algos.files import SchemaError

ROOT = Path(__file__).resolve().parents[1]
STORES = ROOT / "benchmarks" / "results" / "sweeps"
SHIPPED = ("smoke", "hard", "paper")  # algos/bench/leaderboard/<name>.csv and <name>_runs.csv


def rows(path: Path) -> list[dict]:
    with open(path) as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_leaderboard_is_its_stores_aggregate(name, tmp_path):
    runs, board = aggregate(STORES / name, tmp_path, name)
    assert runs.read_bytes() == (LEADERBOARD / f"{name}_runs.csv").read_bytes()
    assert board.read_bytes() == (LEADERBOARD / f"{name}.csv").read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_every_stored_run_is_what_the_current_code_would_run(name):
    checked, drifted = reproduce.drifted(STORES / name)
    assert checked == len(rows(LEADERBOARD / f"{name}_runs.csv"))
    assert drifted == {}, (
        f"{len(drifted)} stored runs of {name} no longer reproduce, e.g. {next(iter(drifted.items()))}"
    )


@pytest.mark.slow
@pytest.mark.parametrize("name", ["standard", "standard_search", "paper_ablation"])
def test_every_stored_run_of_a_store_in_progress_reproduces(name):
    """Stores whose sweeps are still running (no leaderboard yet): a search's runs are named by the knobs it sweeps
    too (reproduce.swept), and the ablation's experiment is the paper's."""
    checked, drifted = reproduce.drifted(STORES / name, "paper" if name == "paper_ablation" else None)
    assert checked >= 1 and drifted == {}, f"{len(drifted)} of {checked} stored runs of {name} no longer reproduce"


def test_shipped_rows_record_commits_of_this_repository():
    for name in SHIPPED:
        for commit in {r["commit"] for r in rows(LEADERBOARD / f"{name}_runs.csv")}:
            assert not commit.endswith("+dirty"), (name, commit)  # a commit that can be checked out
            found = subprocess.run(["git", "cat-file", "-e", f"{commit}^{{commit}}"], cwd=ROOT, capture_output=True)
            assert found.returncode == 0, (name, commit)


def test_a_run_of_other_code_is_named_with_the_keys_that_differ(tmp_path):
    run = tmp_path / "smoke" / "formation_icnn_mappo_n3_complete_s0"
    shutil.copytree(STORES / "smoke" / run.name, run)
    config = yaml.safe_load((run / "config.yaml").read_text())
    config["algo"]["gamma"] = 0.98  # as if trained before a change of the default
    (run / "config.yaml").write_text(yaml.safe_dump(config))
    done = json.loads((run / "done.json").read_text())
    (run / "done.json").write_text(json.dumps({**done, "config_hash": config_hash(config)}))
    assert reproduce.drifted(tmp_path / "smoke") == (1, {run.name: ["algo.gamma"]})


def write_rows(path: Path, task_version: int, experiment: str, policy: str) -> Path:
    head = "task,topology,n_robots,policy,algo,frames,seed,return,experiment,task_version\n"
    body = "".join(f"formation,complete,3,{policy},mappo,2000,{s},{s},{experiment},{task_version}\n" for s in range(3))
    path.write_text(head + body)
    return path


def test_compare_refuses_other_task_versions_and_warns_about_other_experiments(tmp_path, capsys):
    board = write_rows(tmp_path / "board.csv", 2, "smoke", "icnn")
    with pytest.raises(SchemaError, match=r"task_version on formation complete 3 2000: yours 1, theirs 2\)"):
        compare(write_rows(tmp_path / "old.csv", 1, "smoke", "mine"), [board])
    assert len(compare(write_rows(tmp_path / "same.csv", 2, "smoke", "mine"), [board])) == 1
    assert capsys.readouterr().out == ""  # the same protocol: nothing to say
    compare(write_rows(tmp_path / "other.csv", 2, "my_sweep", "mine"), [board])
    (line,) = capsys.readouterr().out.splitlines()
    assert (
        line.startswith("warning:") and "experiment on formation complete 3 2000: yours my_sweep, theirs smoke" in line
    )


def test_a_run_whose_command_gives_its_policys_settings_reproduces(tmp_path):
    """The standard sweep gives each policy its search's choice on the command line (init_std, lr, the ICNN's
    floor relative to the gain, which sets strong_convexity to null): check names them from the stored config, so
    such runs reproduce, and a changed one is named."""
    from algos.bench.identity import write_config
    from algos.bench.settings import compose_sweep

    store = tmp_path / "standard"
    commands = {
        "icnn": [
            "policy=icnn",
            "policy.init_std=3.0",
            "policy.lr=0.03",
            "policy.kwargs.strong_convexity=null",
            "policy.kwargs.strong_convexity_ratio=0.05",
        ],
        "linear": ["policy=linear", "total_frames=1", "policy.lr=0.003"],
    }
    for name, command in commands.items():
        cfg = compose_sweep(
            [
                "+experiment=standard",
                *command,
                "task=docking",
                "n_robots=9",
                "topology=complete",
                "seed=0",
                f"run_dir={store / name}",
            ]
        )
        (store / name).mkdir(parents=True)
        write_config(store / name, cfg)
        (store / name / "done.json").write_text(json.dumps({"config_hash": config_hash(cfg)}))
    assert reproduce.drifted(store) == (2, {})
    stored = yaml.safe_load((store / "icnn" / "config.yaml").read_text())
    stored["policy"]["kwargs"]["strong_convexity_ratio"] = 0.1  # a run of another floor than its done.json says
    (store / "icnn" / "config.yaml").write_text(yaml.safe_dump(stored))
    checked, drifted = reproduce.drifted(store)
    assert checked == 2 and list(drifted) == ["icnn"]
