"""The training command line as a user meets it: --help lists every group's options and every key with one line
saying what it is; task=pettingzoo needs no backend=...; a multirun that will not evaluate says so once."""

import pytest
from omegaconf import OmegaConf

from algos.cli_help import config_help, leaves
from algos.config import GROUPS, ConfigError, check_overrides, compose_config, group_choices
from algos.train import note_unevaluated_multirun

SPREAD = ["task=pettingzoo", "task.entry_point=mpe2.simple_spread_v4:parallel_env", "policy=fcnn"]


def test_help_lists_each_group_and_describes_every_key():
    text = config_help("python -m algos.train [KEY=VALUE ...]")
    lines = text.splitlines()
    assert len(lines) < 100 and "_schema" not in text
    for group in GROUPS:  # the group's options, its default in brackets
        (row,) = [line for line in lines if line.split()[:1] == [group]]
        assert " | ".join(group_choices(group)) in row and row.endswith("]")
    plain = OmegaConf.to_container(compose_config([]), resolve=False)
    keys = [key for key, _ in leaves({k: v for k, v in plain.items() if k != "hydra"})]
    described = {line.split()[0]: line for line in lines if line.startswith("  ")}
    for key in keys:  # every key of the default config, with its value and a description
        assert key in described, key
        assert len(described[key].split(None, 2)) == 3, described[key]
    assert "algo.gamma" in described and "discount factor" in described["algo.gamma"]


def test_pettingzoo_task_implies_its_backend():
    assert compose_config([]).backend == "native"
    assert compose_config(SPREAD).backend == "pettingzoo"
    assert compose_config([*SPREAD, "backend=native"]).backend == "native"  # an explicit choice still wins
    assert compose_config(["backend=pettingzoo"]).backend == "pettingzoo"  # a built-in task through its face


def test_a_multirun_that_does_not_evaluate_says_so_once(capsys):
    note_unevaluated_multirun(["-m", "policy=icnn,fcnn"], None)
    out = capsys.readouterr().out
    assert out.count("note: this multirun trains only (evaluate=false)") == 1 and len(out.splitlines()) == 1
    for argv in (["-m", "policy=icnn,fcnn", "evaluate=true"], ["policy=icnn"], ["--cfg", "job", "-m"]):
        note_unevaluated_multirun(argv, None)
    note_unevaluated_multirun(["+experiment=smoke"], compose_config(["+experiment=smoke"], return_hydra_config=True))
    assert capsys.readouterr().out == ""  # evaluating, a single run, a config print, an evaluating experiment


def test_the_custom_sweep_without_its_task_is_one_line():
    with pytest.raises(ConfigError, match=r"^no value for task.name: give task.name=\.\.\. on the command line$"):
        check_overrides(["+experiment=custom"])
