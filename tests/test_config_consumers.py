"""Each value has one home, and every key a shipped experiment sets or sweeps reaches what consumes it.

For every experiment (``algos/conf/experiment/*.yaml``) the sweep job's config is composed - once per value of each
swept key, the other swept keys at their first value - and run through the sweep's own job (``run_or_skip``) with
training and the evaluation's episodes left out: the trainer is built (env, policy, optimiser, loss), a checkpoint
written, the evaluation's call and the transfer grid's captured. Then each key's resolved value is read back from
its consumer: the env's core, the policy's head and noise, the optimiser's param groups, the PPO loss and its
estimator, the trainer's schedule and threads, the loggers, the evaluation's arguments and the transfer cells. A key
that another key shadows (``policy.lr`` once did the ``algo.lr`` the fairness search swept) or that the sweep
overrides (an experiment's ``resume``) fails, and so does a key an experiment sets that :data:`CONSUMERS` lacks.
"""

from __future__ import annotations

import importlib.util
import inspect
import json
import math
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch
import yaml
from algos_helpers import tiny_config
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf
from torch import nn

import algos.bench.transfer as transfer
import algos.train as train
from algos import plots
from algos.bench import sweep
from algos.bench.identity import config_hash
from algos.bench.settings import compose_sweep
from algos.config import CONF_DIR, upgrade
from algos.envs import action_scale
from algos.exploration import EXPLORATIONS
from algos.trainer import Trainer
from marl_consensus import ICNNConsensusHead, ICNNPotential, head_class, make_graph

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml"))
GIVEN = {"custom": ["task.module=custom_task", "task.name=rendezvous"]}  # what its YAML asks the user for


def evaluation(name):
    return lambda job: job.evaluated.get(name, "<not passed>")


def activation(job):
    """The mean head's activation: an ICNN's, or the layers of a Normflow's coupling nets."""
    mean_head = job.trainer.policy.mean_head
    if isinstance(mean_head, ICNNConsensusHead):
        return mean_head.potential.activation
    layers = {type(m).__name__.lower() for m in mean_head.modules() if isinstance(m, (nn.ReLU, nn.SELU))}
    return layers.pop() if len(layers) == 1 else None


# dotted key -> (what its consumer holds, what the config says, given the resolved config and the core's action
# scale, linear gain and episode length); a group choice (``task``) is checked by what its options differ in
CONSUMERS = {
    "task": (lambda job: job.core.name, lambda cfg: cfg.task.name),
    "task.module": (lambda job: type(job.core).__module__, lambda cfg: cfg.task.module),
    "task.name": (lambda job: job.core.name, lambda cfg: cfg.task.name),
    "n_robots": (lambda job: job.core.n_robots, lambda cfg: cfg.n_robots),
    "topology": (
        lambda job: job.core.graph.adjacency.tolist(),
        lambda cfg: make_graph(
            cfg.topology.name, cfg.n_robots, seed=cfg.seed, **cfg.topology.kwargs
        ).adjacency.tolist(),
    ),
    "seed": (lambda job: job.torch_seed, lambda cfg: cfg.seed),
    "policy": (lambda job: type(job.trainer.policy.mean_head), lambda cfg: head_class(cfg.policy.name)),
    "policy.kwargs.activation": (activation, lambda cfg: cfg.policy.kwargs.get("activation")),
    "policy.init_std": (
        lambda job: float(job.trainer.policy.exploration.log_std.detach().exp().mean()),
        lambda cfg: cfg.policy.init_std * cfg.action_scale,
    ),
    "policy.lr": (lambda job: job.trainer.optimizer.param_groups[0]["lr"], lambda cfg: cfg.policy.lr),
    "algo.critic_lr": (lambda job: job.trainer.optimizer.param_groups[1]["lr"], lambda cfg: cfg.algo.critic_lr),
    "algo.entropy_coeff": (lambda job: float(job.trainer.loss.entropy_coeff), lambda cfg: cfg.algo.entropy_coeff),
    "algo.critic_coeff": (lambda job: float(job.trainer.loss.critic_coeff), lambda cfg: cfg.algo.critic_coeff),
    "algo.clip_epsilon": (lambda job: float(job.trainer.loss.clip_epsilon), lambda cfg: cfg.algo.clip_epsilon),
    "algo.gamma": (lambda job: float(job.trainer.loss._value_estimator.gamma), lambda cfg: cfg.algo.gamma),
    "algo.lmbda": (lambda job: float(job.trainer.loss._value_estimator.lmbda), lambda cfg: cfg.algo.lmbda),
    "exploration": (lambda job: type(job.trainer.policy.exploration), lambda cfg: EXPLORATIONS[cfg.exploration.name]),
    "exploration.sde_std": (
        lambda job: float(job.trainer.policy.exploration.log_sigma.detach().exp().mean()),
        lambda cfg: cfg.exploration.sde_std * cfg.linear_gain,
    ),
    "total_frames": (
        lambda job: job.trainer.iterations,
        lambda cfg: math.ceil(cfg.total_frames / (cfg.num_envs * cfg.episode_length)),
    ),
    "checkpoint_every_frames": (lambda job: job.trainer.next_checkpoint(), lambda cfg: cfg.checkpoint_every_frames),
    "resume": (lambda job: job.trainer.cfg.resume, lambda cfg: cfg.resume),
    "nthread": (lambda job: job.core.batch.nthread, lambda cfg: cfg.nthread),
    "torch_threads": (lambda job: job.trainer.update_threads, lambda cfg: cfg.torch_threads),
    "wandb.mode": (lambda job: len(job.trainer.loggers) > 1, lambda cfg: cfg.wandb.mode != "disabled"),
    "evaluate": (lambda job: bool(job.evaluated), lambda cfg: cfg.evaluate),
    "progress": (evaluation("progress"), lambda cfg: cfg.progress),
    "eval.displacements": (evaluation("displacements"), lambda cfg: list(cfg.eval.displacements)),
    "eval.trials": (evaluation("trials"), lambda cfg: cfg.eval.trials),
    "eval.direction": (evaluation("direction"), lambda cfg: list(cfg.eval.direction)),
    "eval.directions": (evaluation("directions"), lambda cfg: cfg.eval.directions),
    "eval.modes": (evaluation("modes"), lambda cfg: list(cfg.eval.modes)),
    "eval.video": (evaluation("video"), lambda cfg: cfg.eval.video),
    "transfer.sources": (
        lambda job: job.transferred,
        lambda cfg: (
            ([(n, t) for t in cfg.transfer.topologies for n in cfg.transfer.n_robots], cfg.transfer.trials)
            if [cfg.n_robots, cfg.topology.name] in [list(s) for s in cfg.transfer.sources]
            else None
        ),
    ),
}
# null: a built-in task, the consumer's own default, the head's own activation
NULL_IS_UNSET = ("task.module", "nthread", "torch_threads", "policy.kwargs.activation")
UNCHECKED_WITHOUT_EVALUATION = {k for k in CONSUMERS if k == "progress" or k.startswith("eval.")}


def experiment_keys(name: str) -> set[str]:
    """The keys an experiment's YAML sets (nested keys dotted), chooses (``override /task: ...``) or sweeps."""
    raw = yaml.safe_load((CONF_DIR / "experiment" / f"{name}.yaml").read_text())

    def leaves(node, prefix=""):
        for key, value in node.items():
            if isinstance(value, dict) and value:
                yield from leaves(value, f"{prefix}{key}.")
            else:
                yield f"{prefix}{key}"

    keys = set(leaves({k: v for k, v in raw.items() if k not in ("defaults", "hydra")}))
    for entry in raw.get("defaults", []):
        for key in entry if isinstance(entry, dict) else ():
            group = key.removeprefix("override /")
            if not group.startswith("hydra"):
                keys.add(group)
    keys |= set(swept(name))
    return keys | {a.split("=")[0] for a in GIVEN.get(name, [])}


def swept(name: str) -> dict[str, list[str]]:
    """The values each key of the experiment's sweep takes."""
    params = (
        (yaml.safe_load((CONF_DIR / "experiment" / f"{name}.yaml").read_text()).get("hydra") or {})
        .get("sweeper", {})
        .get("params", {})
    )
    parsed = OverridesParser.create().parse_overrides([f"{k}={v}" for k, v in params.items()])
    return {
        o.get_key_element(): list(o.sweep_string_iterator())
        if o.is_sweep_override()
        else [o.get_value_element_as_str()]
        for o in parsed
    }


def settings(name: str) -> list[list[str]]:
    """One sweep job per value of each swept key, the others at their first value (no setting twice)."""
    grid = swept(name)
    first = {k: v[0] for k, v in grid.items()}
    out = []
    for key, values in grid.items():
        for value in values:
            one = [f"{k}={value if k == key else v}" for k, v in first.items()]
            if one not in out:
                out.append(one)
    return out or [[]]


@pytest.fixture(scope="module")
def user_task():
    spec = importlib.util.spec_from_file_location("custom_task", ROOT / "examples" / "custom_task.py")
    module = sys.modules["custom_task"] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    yield
    del sys.modules["custom_task"]


EVALUATE = list(inspect.signature(train.evaluate_checkpoint).parameters)  # its positional arguments' names


def run_job(cfg, monkeypatch) -> SimpleNamespace:
    """The sweep's job for ``cfg`` without training's iterations or the evaluation's episodes: what each consumer
    received."""
    job = SimpleNamespace(evaluated={}, transferred=None)

    def built(trainer):  # the trainer as the job built it: one checkpoint (what a finished job leaves), no iteration
        job.trainer, job.core, job.torch_seed = trainer, trainer.env_info.core, torch.initial_seed()
        trainer.save_checkpoint()
        return {}

    def cells(path, grid, trials, *args, **kwargs):
        job.transferred = (list(grid), trials)
        return []

    monkeypatch.setattr(Trainer, "train", built)
    monkeypatch.setattr(plots, "learning_curves", lambda run_dir, path: path)
    monkeypatch.setattr(train, "evaluate_checkpoint", lambda *a, **kw: job.evaluated.update(zip(EVALUATE, a), **kw))
    monkeypatch.setattr(transfer, "checkpoint_rows", cells)
    sweep.run_or_skip(cfg)
    return job


@pytest.mark.slow
@pytest.mark.parametrize("name", EXPERIMENTS)
def test_every_key_of_an_experiment_reaches_its_consumer(name, tmp_path, monkeypatch, user_task):
    keys = experiment_keys(name)
    assert not keys - set(CONSUMERS), f"{name} sets {sorted(keys - set(CONSUMERS))}, which no check here reads back"
    for i, setting in enumerate(settings(name)):
        harness = [k for k in ("num_envs=2", "wandb.mode=disabled") if k.split("=")[0] not in keys]  # nothing trains
        cfg = compose_sweep(
            [f"+experiment={name}", *GIVEN.get(name, []), *setting, *harness, f"run_dir={tmp_path / str(i)}"]
        )
        planned = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))  # before the job: it sets resume
        with monkeypatch.context() as patch:
            job = run_job(cfg, patch)
        resolved = SimpleNamespace(
            **{k: planned[k] for k in planned},
            action_scale=action_scale(job.core.action_low, job.core.action_high),
            linear_gain=job.core.linear_law[0],
            episode_length=job.core.episode_length,
        )
        for key, (consumed, expected) in CONSUMERS.items():
            if key in UNCHECKED_WITHOUT_EVALUATION and not planned.evaluate:
                continue
            if key.startswith("exploration.") and planned.exploration.name != "gsde":
                continue
            got, want = consumed(job), expected(resolved)
            if want is None and key in NULL_IS_UNSET:
                continue
            same = np.allclose(got, want, rtol=1e-6) if isinstance(want, float) else got == want
            assert same, f"{name} {setting}: {key} = {want!r} in the config, but its consumer has {got!r}"


def test_the_icnn_yaml_writes_out_the_library_defaults():
    """``policy/icnn.yaml`` records the ICNN's architecture in every run's config (and hash); the values are
    :class:`marl_consensus.ICNNPotential`'s defaults, the one home of them, which the head forwards to."""
    written = yaml.safe_load((CONF_DIR / "policy" / "icnn.yaml").read_text())["kwargs"]
    defaults = {k: p.default for k, p in inspect.signature(ICNNPotential).parameters.items() if k != "dim"}
    for key in ("hidden_sizes", "activation", "strong_convexity", "beta"):
        assert written[key] == (list(defaults[key]) if key == "hidden_sizes" else defaults[key]), key
    head = set(inspect.signature(ICNNConsensusHead).parameters)
    assert not head & set(defaults), f"ICNNConsensusHead repeats the potential's keywords {head & set(defaults)}"


def test_the_icnn_floor_relative_to_the_gain(tmp_path):
    """``strong_convexity_ratio`` sets the floor to ratio x the task's gain: on docking at (9, complete), gain 0.5,
    the ratio 0.05 gives mu = 0.025 where the absolute default is 0.1; its default (null) hashes as before the key
    existed; both floors at once, or a ratio outside (0, 1), are refused."""
    from algos.envs import make_core
    from algos.policy import build_policy

    base = ["task=docking", "n_robots=9", "topology=complete", "policy=icnn"]
    relative = ["policy.kwargs.strong_convexity=null", "policy.kwargs.strong_convexity_ratio=0.05"]
    core = make_core(tiny_config(tmp_path, *base), 1)
    for extra, mu in (([], 0.1), (relative, 0.025)):
        cfg = tiny_config(tmp_path, *base, *extra)
        policy = build_policy(cfg.policy, cfg.exploration, core.layout, core.act_dim, 1.0, core.linear_law)
        assert core.linear_law.gain == 0.5 and policy.mean_head.potential.strong_convexity == pytest.approx(mu)
    default = OmegaConf.to_container(tiny_config(tmp_path, *base), resolve=True)
    assert default["policy"]["kwargs"]["strong_convexity_ratio"] is None
    del default["policy"]["kwargs"]["strong_convexity_ratio"]
    assert config_hash(default) == config_hash(tiny_config(tmp_path, *base))
    layout = core.layout
    with pytest.raises(ValueError, match="not both"):
        ICNNConsensusHead(layout, strong_convexity=0.1, strong_convexity_ratio=0.05)
    with pytest.raises(ValueError, match=r"strong_convexity_ratio must be in \(0, 1\)"):
        ICNNConsensusHead(layout, strong_convexity_ratio=1.5)


STORES = ROOT / "benchmarks" / "results" / "sweeps"


def test_a_stored_run_keeps_its_hash_in_the_current_layout():
    """The stored runs' configs are of the layout before the actor's and the critic's rates had keys of their own
    (``algo.lr``; ``policy.lr`` null for linear and normflow): read in the current layout (:func:`upgrade`) each
    hashes as its ``done.json`` records, and so does a run of then whose ``policy.lr`` shadowed ``algo.lr``; two
    different rates, which that layout could not state, hash apart."""
    stored = sorted(p.parent for s in ("smoke", "hard", "paper") for p in (STORES / s).glob("*/done.json"))
    assert len(stored) == 208
    for run in stored:
        old = yaml.safe_load((run / "config.yaml").read_text())
        new = upgrade(old)
        assert "lr" not in new["algo"] and new["policy"]["lr"] == new["algo"]["critic_lr"] == 0.003
        assert config_hash(new) == config_hash(old) == json.loads((run / "done.json").read_text())["config_hash"]
    icnn = yaml.safe_load((STORES / "smoke" / "formation_icnn_mappo_n3_complete_s0" / "config.yaml").read_text())
    shadowed = {**icnn, "policy": {**icnn["policy"], "lr": 3e-4}}  # then: actor and critic at 3e-4, algo.lr unused
    assert config_hash(upgrade(shadowed)) == config_hash(shadowed)
    linear = upgrade(yaml.safe_load(next((STORES / "hard").glob("*_linear_*/config.yaml")).read_text()))
    slower_critic = {**linear, "algo": {**linear["algo"], "critic_lr": 3e-4}}
    assert config_hash(slower_critic) != config_hash(linear)
    assert config_hash({**slower_critic, "policy": {**linear["policy"], "lr": 3e-4}}) != config_hash(slower_critic)


def test_a_checkpoint_of_one_rate_resumes_with_two(tmp_path):
    """A checkpoint saved with one rate and one optimiser group over ``loss.parameters()`` (``algo.lr``) resumes in
    the current layout: the config check passes and each parameter keeps its Adam state."""
    from algos import files

    run = tmp_path / "run"
    Trainer(tiny_config(run, "total_frames=200")).train()
    path = run / "checkpoints" / files.LAST
    state = files.load_checkpoint(path)
    trainer = Trainer(tiny_config(tmp_path / "order", "total_frames=200"))
    grouped = trainer.actor_params + trainer.critic_params
    saved_index = {id(p): i for i, p in enumerate(trainer.loss.parameters())}  # one group: loss.parameters()' order
    old_index = [saved_index[id(p)] for p in grouped]
    two = state["optimizer"]
    state["optimizer"] = {
        "state": {old_index[k]: value for k, value in two["state"].items()},
        "param_groups": [{**two["param_groups"][0], "params": sorted(old_index)}],
    }
    algo = {k: v for k, v in state["config"]["algo"].items() if k != "critic_lr"}
    state["config"] = {**state["config"], "algo": {**algo, "lr": two["param_groups"][1]["lr"]}}
    files.save_checkpoint(path, state)
    resumed = Trainer(tiny_config(run, "total_frames=300", "resume=true"))
    assert [g["lr"] for g in resumed.optimizer.param_groups] == [g["lr"] for g in two["param_groups"]]
    for k, p in enumerate(resumed.actor_params + resumed.critic_params):
        for key, value in two["state"].get(k, {}).items():
            assert torch.equal(resumed.optimizer.state[p][key], value), (k, key)
