"""Configuration errors give one clear line (``error: ...``) and exit status 2."""

import subprocess
import sys
from pathlib import Path

import pytest
from algos_helpers import tiny_config

from algos.config import ConfigError, compose_config, group_choices, validate

ROOT = Path(__file__).resolve().parents[1]


def cli(*args):
    proc = subprocess.run(
        [sys.executable, "-m", "algos.train", *args, "wandb.mode=disabled"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    return proc.returncode, lines


@pytest.mark.parametrize(
    "args,expected",
    [
        (["task=nosuchtask"], "unknown task 'nosuchtask'; valid: crossing, custom, docking, formation"),
        (
            ["policy=mlp"],
            "unknown policy 'mlp'; valid: central_fcnn, custom, fcnn, icnn, icnn_relu, icnn_relu_learned_a, "
            "icnn_relu_learned_d, "
            "icnn_relu_paper, linear, normflow, normflow_relu, normflow_relu_centred, normflow_relu_dm, normflow_relu_extras",
        ),
        (["n_robots=1"], "n_robots must be >= 2"),
        (["task=pettingzoo"], "task=pettingzoo needs task.entry_point="),
        (["topology=custom", "topology.adjacency=[[0,1,0],[1,0,0],[0,0,0]]"], "is disconnected"),
        # Hydra's message: 4 lines
        (["algo.lrr=0.1"], "unknown config key 'algo.lrr'; valid keys of algo: name, critic_lr, gamma,"),
    ],
)
@pytest.mark.slow
def test_cli_errors_are_one_line(args, expected, tmp_path):
    code, lines = cli(*args, f"run_dir={tmp_path}")
    assert code == 2
    assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0], lines


@pytest.mark.parametrize(
    "override,expected",
    [
        ("algo.name=sac", "unknown algo 'sac'; valid: mappo, ippo"),
        ("topology.name=torus", "unknown topology 'torus'"),
        ("wandb.mode=cloud", "unknown wandb.mode 'cloud'; valid: offline, online, disabled"),
        ("policy.absolute_positions=false", "policy=normflow needs policy.absolute_positions=true"),
        ("num_envs=0", "num_envs must be >= 1"),
        ("device=tpu", "device must be 'cpu' or 'cuda[:i]'"),
    ],
)
def test_validate_names_the_valid_choices(tmp_path, override, expected):
    extra = ["policy=normflow"] if "absolute" in override else []
    with pytest.raises(ConfigError, match=expected.replace("[", r"\[").replace("(", r"\(")):
        validate(tiny_config(tmp_path, *extra, override))


def test_group_choices_match_registered_tasks():
    from pz_envs.registry import BUILTIN

    assert set(BUILTIN) <= set(group_choices("task"))  # every built-in task has a YAML (a user's may be registered)
    from marl_consensus import HEADS

    templates = {"custom"}  # a head of one's own: policy=custom policy.name=<its registered name>
    names = {compose_config([f"policy={p}"]).policy.name for p in set(group_choices("policy")) - templates}
    built_in = {name for name, cls in HEADS.items() if cls.__module__ == "marl_consensus.heads"}
    assert names == built_in  # every head has a YAML; variants (icnn_relu) reuse a head


@pytest.mark.parametrize(
    "overrides, message",
    [
        (
            ["+experiment=nope"],
            r"^unknown experiment 'nope'; valid: custom, fairness, hard, insertion_gsde, paper, paper_search, smoke, standard, standard_search$",
        ),
        (["policy=mlp"], r"^unknown policy 'mlp'; valid: central_fcnn, custom, fcnn, icnn, icnn_relu,"),
        (
            ["seed=abc"],
            r"^Error merging override seed=abc: Value 'abc' of type 'str' could not be converted to Integer$",
        ),
        (["eval.trialz=3"], r"^unknown config key 'eval\.trialz'; valid keys of eval: displacements, trials,"),
        (["nokey=1"], r"^unknown config key 'nokey'; valid keys: task, policy, exploration, algo, topology, eval,"),
        (
            ["task.kwargs.k=1"],
            r"^Could not override 'task\.kwargs\.k'; To append to your config use \+task\.kwargs\.k=1$",
        ),
    ],
)
def test_compose_config_errors_are_one_line(overrides, message):
    """Outside @hydra.main (sweep_plan, the timing helpers) Hydra's composition errors are one ConfigError line."""
    with pytest.raises(ConfigError, match=message):
        compose_config(overrides)


def test_check_overrides_leaves_sweeps_and_flags_to_hydra():
    """A sweep's value lists go to its jobs, and with a flag Hydra's own handling runs: neither is an error here."""
    from algos.config import check_overrides

    check_overrides(["+experiment=paper", "policy=icnn,fcnn", "seed=range(5)", "hydra.launcher.n_jobs=2"])
    check_overrides(["--multirun", "n_robots=abc"])
    with pytest.raises(ConfigError, match="^Error merging override n_robots=abc"):
        check_overrides(["+experiment=paper", "n_robots=abc", "seed=range(5)"])


def test_check_overrides_composes_the_first_job_of_a_sweep():
    """Normflow's lr is the critic's, which standard_search sets to the policy's: only a swept lr makes it concrete,
    so the check must compose the sweep's first job (command line and experiment grid), not the bare config."""
    from omegaconf import OmegaConf

    from algos.bench.sweep import SWEEP
    from algos.config import check_overrides

    cfg = check_overrides(
        ["+experiment=standard_search", "policy=normflow", "policy.init_std=0.03", "policy.lr=3e-4,1e-3"], SWEEP
    )
    assert OmegaConf.select(cfg, "hydra.sweep.subdir") == "crossing_normflow_n9_ring_std0.03_lr0.0003_s100"
    cfg = check_overrides(["+experiment=standard_search", "policy=normflow"], SWEEP)  # lr from the file's grid
    assert OmegaConf.select(cfg, "hydra.sweep.subdir") == "crossing_normflow_n9_ring_std0.1_lr0.0003_s100"


def test_check_overrides_names_a_value_that_refers_back_to_itself():
    """The standard sweep ties the critic's rate to the policy's, and Normflow's and the linear law's YAML tie
    theirs to the critic's: without a value on the command line, one line names the key (not a failed job)."""
    from algos.bench.sweep import SWEEP
    from algos.config import check_overrides

    with pytest.raises(ConfigError, match=r"^policy\.lr: its value refers back to itself through interpolations"):
        check_overrides(["+experiment=standard", "policy=normflow"], SWEEP)
    cfg = check_overrides(["+experiment=standard", "policy=normflow", "policy.lr=3e-4"], SWEEP)
    assert cfg.algo.critic_lr == 3e-4
