"""Security and data safety, as an attacker and a careless user would try it: a checkpoint never runs code it
names, no name escapes its folder, a sweep touches only its own runs, and no command overwrites a tracked file.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from algos_helpers import TINY, sweep_config, tiny_config
from test_bench import make_run

from algos import files
from algos.config import ConfigError, check_overrides, safe_name
from algos.trainer import Trainer

ROOT = Path(__file__).resolve().parents[1]
EVIL = "evil_task_xyz"  # a module that, imported, leaves a marker: proof that a checkpoint ran code


def one_line(err: Exception) -> str:
    assert "\n" not in str(err), str(err)
    return str(err)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    run = tmp_path_factory.mktemp("trained")
    Trainer(tiny_config(run, "total_frames=200")).train()
    return run


@pytest.fixture
def evil(tmp_path, monkeypatch):
    """``evil_task_xyz`` on sys.path; the marker file it writes when imported."""
    folder = tmp_path / "site"
    folder.mkdir()
    marker = tmp_path / "IMPORTED"
    (folder / f"{EVIL}.py").write_text(f"open({str(marker)!r}, 'w').write('ran')\ndef make(**kw):\n    return None\n")
    monkeypatch.syspath_prepend(str(folder))
    yield marker
    sys.modules.pop(EVIL, None)


def crafted(trained: Path, tmp_path: Path, **task) -> Path:
    """A copy of the trained run whose checkpoint's config names other task code, its digest recomputed (the
    digest is an unkeyed SHA-256: anyone can forge it)."""
    run = tmp_path / "downloaded_run"
    shutil.copytree(trained, run)
    path = run / "checkpoints" / "last.pt"
    state = torch.load(path, weights_only=True)
    state["config"]["task"].update(task)
    files.save_checkpoint(path, state)
    assert files.load_checkpoint(path)["config"]["task"]["module" if "module" in task else "entry_point"]
    return path


CODE_IN_CHECKPOINT = {
    "module": {"module": EVIL},
    "entry_point": {"name": "pettingzoo", "entry_point": f"{EVIL}:make"},
}


@pytest.mark.parametrize("kind", CODE_IN_CHECKPOINT)
def test_a_checkpoint_never_imports_the_code_it_names(trained, tmp_path, evil, kind):
    from algos.bench.aggregate import aggregate
    from algos.bench.identity import mark_done
    from algos.bench.transfer import transfer
    from algos.evaluate import evaluate_checkpoint
    from algos.execute import execute, execute_args

    path = crafted(trained, tmp_path, **CODE_IN_CHECKPOINT[kind])
    loaders = {
        "evaluation": lambda: evaluate_checkpoint(path, [0.0], 2, tmp_path / "eval", video=False),
        "execution": lambda: execute(execute_args(checkpoint=str(path), episodes=1, video=False)),
        "transfer": lambda: transfer([path], [3], ["ring"], 2, tmp_path / "transfer"),
        "resume": lambda: Trainer(tiny_config(path.parent.parent, "total_frames=200", "resume=true")),
    }
    for what, load in loaders.items():
        with pytest.raises(ConfigError) as err:
            load()
        assert EVIL in one_line(err.value), (what, err.value)
    argument = {"module": "task_module", "entry_point": "entry_point"}[kind]
    with pytest.raises(ConfigError, match=rf"never imports the code it names; pass {argument}='{EVIL}"):
        evaluate_checkpoint(path, [0.0], 2, tmp_path / "eval", video=False)
    assert not (path.parent.parent / ".hydra").exists()  # aggregation reads the config from the checkpoint itself
    mark_done(path.parent.parent, "x", 200, 1.0)
    runs_csv, _ = aggregate(path.parent.parent, tmp_path / "board")
    assert runs_csv.is_file()
    assert not evil.exists() and EVIL not in sys.modules


def test_code_named_again_by_the_caller_is_the_only_code_that_runs(trained, tmp_path, evil):
    from algos.evaluate import evaluate_checkpoint
    from algos.evaluate import main as evaluate_main

    path = crafted(trained, tmp_path, module=EVIL)
    with pytest.raises(ConfigError, match=rf"task_module=my_tasks does not match its task\.module='{EVIL}'"):
        evaluate_main([f"checkpoint={path}", "task_module=my_tasks", "video=false", "trials=2"])
    with pytest.raises(ConfigError, match=r"task_module=x given, but its task 'formation' has no task\.module"):
        evaluate_checkpoint(trained / "checkpoints" / "last.pt", [0.0], 2, tmp_path / "e", False, task_module="x")
    assert not evil.exists()
    rows = evaluate_checkpoint(path, [0.0], 2, tmp_path / "e", video=False, task_module=EVIL)  # the caller's choice
    assert evil.exists() and rows[0]["trials"] == 2


@pytest.mark.parametrize(
    "edit, message",
    [
        ({"policy": {"label": "${oc.env:HOME}"}}, r"holds an interpolation"),
        ({"task": {"name": "not_a_task"}}, r"its task 'not_a_task' is not registered here; registered: .*formation"),
    ],
)
def test_a_checkpoint_config_is_data(trained, tmp_path, edit, message):
    from algos.evaluate import load_policy

    path = tmp_path / "last.pt"
    state = torch.load(trained / "checkpoints" / "last.pt", weights_only=True)
    for group, values in edit.items():
        state["config"][group].update(values)
    files.save_checkpoint(path, state)
    with pytest.raises(ConfigError, match=message) as err:
        load_policy(path)
    one_line(err.value)


# --- names and folders ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["x/../../..", "..", ".", "", "a/b", "a\\b", "a\0b", "/abs"])
def test_a_name_is_never_a_path(name):
    with pytest.raises(ConfigError, match=r"must be a plain name, not a path") as err:
        safe_name(name, "--name")
    one_line(err.value)


@pytest.mark.parametrize("name", ["icnn_v2", "..x", "a.b", "x..", "s0"])
def test_plain_names_pass(name):
    assert safe_name(name, "--name") == name


ESCAPES = [
    (["policy.label=x/../../.."], r"policy\.label 'x/\.\./\.\./\.\.' must be a plain name"),
    (["policy=icnn,fcnn", "policy.label=ok,x/../.."], r"policy\.label 'x/\.\./\.\.' must be a plain name"),
    (["task.name=.."], r"task\.name '\.\.' must be a plain name"),
    (["algo.name=x/../.."], r"the run folder's name \(hydra\.sweep\.subdir\) 'formation_icnn_x/\.\./\.\._n3"),
    (["topology.name=../up"], r"the run folder's name"),
    (["task=pettingzoo", "task.entry_point=../..:x"], None),  # its ':' and '/' become '-': a plain name
]


@pytest.mark.parametrize("argv, message", ESCAPES)
def test_run_folder_names_stay_inside_their_parent(argv, message):
    if message is None:
        assert check_overrides(argv).hydra.run.dir == "runs/..-..-x_icnn_mappo_n3_complete_s0"
        return
    with pytest.raises(ConfigError, match=message) as err:
        check_overrides(argv)
    one_line(err.value)


def test_the_python_api_refuses_an_escaping_label(tmp_path):
    from algos.config import validate

    with pytest.raises(ConfigError, match=r"policy\.label 'a/\.\.' must be a plain name"):
        validate(tiny_config(tmp_path, "policy.label=a/.."))


@pytest.mark.slow
def test_a_sweep_with_an_escaping_label_creates_no_folder(tmp_path):
    sweep = tmp_path / "a" / "b" / "sweep"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "algos.bench.sweep",
            "+experiment=smoke",
            *TINY,
            "policy=icnn",
            "topology=complete",
            "seed=0",
            "policy.label=fine,../../../escaped",
            f"hydra.sweep.dir={sweep}",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 2, out.stderr[-2000:]
    errors = [line for line in out.stderr.splitlines() if line.startswith("error:")]
    assert errors == [
        "error: policy.label '../../../escaped' must be a plain name, not a path: '.', '..' and names holding '/' "
        "or '\\' are refused; e.g. icnn_v2"
    ]
    assert "Traceback" not in out.stderr
    assert not list(tmp_path.rglob("*escaped*")) and not sweep.exists()


@pytest.mark.slow
def test_a_sweep_job_in_another_runs_folder_fails_in_one_line(tmp_path):
    """The other jobs run; the sweep then ends with Hydra's line naming the failed job's overrides and one
    ``error:`` line (exit 2), no traceback; the other run's files are as they were."""
    other = make_run(tmp_path / "sweep", "icnn", 0)
    before = snapshot(other)
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "algos.bench.sweep",
            "+experiment=smoke",
            "hydra/launcher=basic",
            *TINY,
            "total_frames=100",
            "evaluate=false",
            "policy=icnn,fcnn",
            "topology=complete",
            "seed=0",
            f"hydra.sweep.dir={tmp_path / 'sweep'}",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 2, out.stderr[-2000:]
    errors = [line for line in out.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and f"{other} holds a run of another config" in errors[0], out.stderr[-2000:]
    assert "Traceback" not in out.stderr and "formation_fcnn_mappo_n3_complete_s0: trained" in out.stdout
    assert snapshot(other) == before


def test_bench_names_stay_inside_their_folder(tmp_path):
    from algos.bench.__main__ import main
    from algos.bench.transfer import COLUMNS

    make_run(tmp_path / "sweep", "icnn", 0, evaluation=[(0, 1.0)])
    for argv in (["aggregate", "--name", "../../x"], ["figures", "--name", "../x"], ["figures", "--name", ".."]):
        with pytest.raises(ConfigError, match=r"--name '[./x]+' must be a plain name") as err:
            main([argv[0], str(tmp_path / "sweep"), *argv[1:]])
        one_line(err.value)
    run = tmp_path / "store" / "run"  # a stored transfer.csv naming a policy that would climb out
    (run / "eval").mkdir(parents=True)
    row = ["formation", "../../../x", "3", "complete", "0", "3", "ring", "ok", "1", "1", "1", "1", "1", "0", "1", "2"]
    (run / "eval" / "transfer.csv").write_text(",".join(COLUMNS) + "\n" + ",".join(row + ["", ""]) + "\n")
    with pytest.raises(ConfigError, match=r"a heatmap's name \(task, policy, graph\) 'transfer_formation_\.\./"):
        main(["transfer", "--stored", str(tmp_path / "store")])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["store", "sweep"]


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_sweep_touches_only_its_own_runs(tmp_path):
    """A folder of another run (another config hash), or with files of no run it recognises, and a store
    holding another config's run: each job refused in one line, not one of their files deleted, renamed or
    overwritten."""
    from algos.bench.identity import OWNER, config_hash
    from algos.bench.sweep import run_or_skip

    cfg = sweep_config(tmp_path / "sweep" / "formation_icnn_mappo_n3_complete_s0", "total_frames=100")
    other = make_run(tmp_path / "sweep", "icnn", 0, evaluation=[(0, 1.0)])  # the same folder name, config 'x'
    assert other == Path(cfg.run_dir)
    before = snapshot(other)
    with pytest.raises(ConfigError, match=r"holds a run of another config \(formation_icnn_mappo_n3_complete_s0; "):
        run_or_skip(cfg)
    (other / "done.json").unlink()  # no hash left: files of no run the sweep recognises
    del before["done.json"]
    with pytest.raises(ConfigError, match=r"holds files of no run this sweep recognises \(checkpoints, csv, eval\)"):
        run_or_skip(cfg)
    assert snapshot(other) == before and not (other / OWNER).exists()

    stored = make_run(tmp_path / "store", "icnn", 0)
    mine = sweep_config(tmp_path / "fresh" / stored.name, "total_frames=100", f"store={tmp_path / 'store'}")
    with pytest.raises(ConfigError, match=r"the store .* holds formation_icnn_mappo_n3_complete_s0 of another config"):
        run_or_skip(mine)
    assert not (tmp_path / "fresh").exists()

    own = sweep_config(tmp_path / "own", "total_frames=100")
    assert run_or_skip(own)["action"] == "trained"
    assert json.loads((tmp_path / "own" / OWNER).read_text()) == {"config_hash": config_hash(own)}
    assert run_or_skip(sweep_config(tmp_path / "own", "total_frames=100"))["action"] == "skipped"


# --- tracked files --------------------------------------------------------------------------------------------

OUTPUTS = (".png", ".csv", ".json", ".md", ".mp4")  # what the bench commands write


def tracked_state() -> tuple[set[str], dict[str, str]]:
    """git status of output-like paths, and the content hash of every tracked output-like file: the results
    store (benchmarks/results/sweeps, where a running sweep may commit rows) left out."""

    def git(*args) -> str:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout

    def output(path: str) -> bool:
        return path.endswith(OUTPUTS) and not path.startswith("benchmarks/results/sweeps/")

    status = {line for line in git("status", "--porcelain", "--untracked-files=all").splitlines() if output(line[3:])}
    tracked = [p for p in git("ls-files").splitlines() if output(p) and (ROOT / p).is_file()]
    return status, {p: hashlib.sha1((ROOT / p).read_bytes()).hexdigest() for p in tracked}


@pytest.mark.slow
def test_no_bench_command_overwrites_a_tracked_file(tmp_path, monkeypatch):
    """Every ``python -m algos.bench`` command, run from the repository root on a scratch folder named like each
    shipped sweep, with its default outputs (no --publish, no --out): git status is unchanged."""
    from algos.bench.__main__ import main
    from algos.bench.transfer import COLUMNS

    names = sorted(p.name for p in (ROOT / "benchmarks" / "results" / "sweeps").iterdir() if p.is_dir())
    assert {"paper", "hard"} <= set(names)
    monkeypatch.chdir(ROOT)
    before = tracked_state()
    for name in names:
        scratch = tmp_path / name
        for policy in ("icnn", "fcnn"):
            for seed in (0, 1):
                run = make_run(scratch, policy, seed, returns=[0.0, 1.0, 2.0], evaluation=[(0, 1.0), (0.5, 0.5)])
                row = ["formation", policy, "3", "complete", str(seed), "3", "ring", "ok", "0.5", "0", "1"]
                (run / "eval" / "transfer.csv").write_text(
                    ",".join(COLUMNS) + "\n" + ",".join(row + ["1", "0", "0", "1", "2", "", ""]) + "\n"
                )
        for argv in (
            ["aggregate", str(scratch)],
            ["aggregate", str(scratch), "--name", name],
            ["figures", str(scratch)],
            ["figures", str(scratch), "--name", name],
            ["export", str(scratch)],
            ["compare", str(scratch / f"{name}_runs.csv"), "--leaderboard", str(scratch / f"{name}_runs.csv")],
            ["transfer", "--stored", str(scratch)],
        ):
            main(argv)
        assert (scratch / f"{name}_curves.png").is_file() and (scratch / "transfer.csv").is_file()
    assert tracked_state() == before


# --- the benchmarks/*.py scripts: a shipped result is written on --publish (or an explicit --out) only ----------

SHIPPED = re.compile(r"benchmarks/(results|figures)\b|[\"'](results|figures)[\"']")  # a path under either
WRITERS = {"write_csv", "write_atomic", "write_json", "savefig", "write_text", "write_bytes"}
NO_DEFAULT_OUTPUT = {  # scripts that name a shipped path but never write one by default
    "law_invariance.py": "writes only to an explicit --out, which has no default",
    "sweep_plan.py": "reads results/sweep_speed.csv, writes nothing",
}


def test_output_options_write_the_shipped_file_only_when_asked(tmp_path, monkeypatch, capsys):
    """algos.bench.outputs: --publish -> the shipped path, --out PATH -> PATH, neither -> the shipped name in the
    current folder (one line says so), --out (or --figure) with --publish -> an argparse error (exit 2)."""
    from algos.bench.outputs import add_output_options, output_path

    csv = ROOT / "benchmarks" / "results" / "example.csv"
    png = ROOT / "benchmarks" / "figures" / "example.png"

    def parse(*argv):
        parser = argparse.ArgumentParser(prog="example")
        add_output_options(parser, csv, figure=png)
        return parser, parser.parse_args(argv)

    monkeypatch.chdir(tmp_path)
    parser, args = parse("--publish")
    assert (output_path(parser, args, csv), output_path(parser, args, png, "figure")) == (csv, png)
    parser, args = parse("--out", "mine/rows.csv", "--figure", "mine/rows.png")
    assert (output_path(parser, args, csv), output_path(parser, args, png, "figure")) == (
        Path("mine/rows.csv"),
        Path("mine/rows.png"),
    )
    assert capsys.readouterr().out == ""
    parser, args = parse()
    assert output_path(parser, args, csv) == tmp_path / "example.csv"
    said = capsys.readouterr().out
    assert said.count("\n") == 1 and str(tmp_path / "example.csv") in said
    assert "--publish writes" in said and "benchmarks/results/example.csv" in said
    for argv, option in ((["--out", "x.csv", "--publish"], "out"), (["--figure", "x.png", "--publish"], "figure")):
        parser, args = parse(*argv)
        with pytest.raises(SystemExit) as exited:
            output_path(parser, args, csv if option == "out" else png, option)
        assert exited.value.code == 2
        assert capsys.readouterr().err.splitlines()[-1].startswith(f"example: error: --{option} x.")
    monkeypatch.chdir(csv.parent)  # the default would be the shipped file itself: refused
    parser, args = parse()
    with pytest.raises(SystemExit):
        output_path(parser, args, csv)
    assert not tmp_path.joinpath("mine").exists() and not csv.exists() and not png.exists()


def shipped_names(tree: ast.Module) -> set[str]:
    """Module-level names bound to a path under benchmarks/results or benchmarks/figures (or to one built on such)."""
    names: set[str] = set()
    for node in tree.body:
        if isinstance(node, (ast.Assign, ast.AnnAssign)) and node.value is not None:
            value = node.value
            if SHIPPED.search(ast.unparse(value)) or {n.id for n in ast.walk(value) if isinstance(n, ast.Name)} & names:
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                names |= {t.id for t in targets if isinstance(t, ast.Name)}
    return names


def shipped_output_problems(name: str, source: str) -> list[str]:
    """Why the script ``name`` (its ``source``, which names a shipped path) may write a shipped result unasked."""
    tree = ast.parse(source)
    calls = [node for node in ast.walk(tree) if isinstance(node, ast.Call)]
    called = {getattr(c.func, "id", None) or getattr(c.func, "attr", None) for c in calls}
    constants = shipped_names(tree)
    problems = []
    for call in calls:
        func = getattr(call.func, "id", None) or getattr(call.func, "attr", None)
        if func == "add_argument" and call.args and str(getattr(call.args[0], "value", "")).startswith("--out"):
            if any(k.arg == "default" for k in call.keywords):
                problems.append(f"{name}:{call.lineno}: --out has a default")
        if func in WRITERS or (func == "open" and len(call.args) > 1 and "r" not in ast.unparse(call.args[1])):
            for arg in [*call.args, *([call.func.value] if func in ("write_text", "write_bytes") else [])]:
                used = {n.id for n in ast.walk(arg) if isinstance(n, ast.Name)}
                if used & constants or SHIPPED.search(ast.unparse(arg)):
                    problems.append(f"{name}:{call.lineno}: writes a shipped path: {ast.unparse(call)[:100]}")
    if name in NO_DEFAULT_OUTPUT:
        if "add_output_options" in called:
            problems.append(f"{name} now uses algos.bench.outputs: drop its exemption")
    elif "from algos.bench.outputs import" not in source or not {"add_output_options", "output_path"} <= called:
        problems.append(f"{name} names a shipped result but does not get its output path from algos.bench.outputs")
    return problems


def test_every_benchmark_script_writes_a_shipped_result_only_when_asked():
    """Every benchmarks/*.py whose source names a path under benchmarks/results or benchmarks/figures gets its
    output paths from algos.bench.outputs (or is one of NO_DEFAULT_OUTPUT, which write no such file by default): no
    --out with a default, and no write whose path is a shipped location itself."""
    named, problems = [], []
    for path in sorted((ROOT / "benchmarks").glob("*.py")):
        if SHIPPED.search(source := path.read_text()):
            named.append(path.name)
            problems += shipped_output_problems(path.name, source)
    assert not problems, problems
    assert set(NO_DEFAULT_OUTPUT) <= set(named) and len(named) >= 13, named
    # each way of writing a shipped file unasked is caught, in a script that also uses the helper
    helper = "from algos.bench.outputs import add_output_options, output_path\nadd_output_options(p, S)\noutput_path(p, a, S)\n"
    assert not shipped_output_problems("new.py", helper)
    for old in (
        'parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "icnn_speed.csv"))',
        'CSV = ROOT / "benchmarks" / "results" / "certification.csv"\nwrite_csv(CSV, rows, list(rows[-1]))',
        'RESULTS = ROOT / "benchmarks" / "results"\n_write_rows(args.out, rows)\nwrite_csv(RESULTS / "x.csv", rows, [])',
        'FIGURES = ROOT / "benchmarks" / "figures"\nfig.savefig(FIGURES / "trainer_scaling.png", dpi=120)',
    ):
        assert shipped_output_problems("old.py", helper + old), old


def porcelain() -> set[str]:
    """``git status --porcelain`` of the repository, the results store (where a running sweep commits) left out."""
    out = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    return {line for line in out.splitlines() if not line[3:].startswith("benchmarks/results/sweeps/")}


@pytest.mark.slow  # ~6 s: a Python process that imports torch
def test_a_benchmark_script_without_publish_writes_in_the_current_folder(tmp_path):
    """benchmarks/icnn_speed.py (the quickest: a few seconds at --repeats 5) run from a scratch folder without
    --publish: its CSV appears there, the shipped benchmarks/results/icnn_speed.csv and git status are unchanged."""
    before = porcelain(), tracked_state()
    run = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "icnn_speed.py"), "--repeats", "5"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert (tmp_path / "icnn_speed.csv").read_text().startswith("batch,grad_mode,method,")
    assert f"writing {tmp_path / 'icnn_speed.csv'}" in run.stdout and "--publish writes" in run.stdout
    assert (porcelain(), tracked_state()) == before
