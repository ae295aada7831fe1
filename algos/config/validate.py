"""Validation: what types cannot check - names, ranges, the graph, options a choice would ignore.

:func:`validate` runs once per training run (:class:`algos.trainer.Trainer`) and raises :class:`ConfigError`, one
line naming the valid choices, on the first bad value: the keys, then the task, policy, exploration, algorithm,
graph and run settings in turn, and with ``evaluate=true`` the evaluation's settings (:func:`check_eval`).
"""

from __future__ import annotations

import dataclasses
import importlib
import math

import torch
from omegaconf import DictConfig, ListConfig

import pz_envs
from algos.algorithm import LOSSES
from algos.config.errors import ConfigError, as_config_error
from algos.config.names import policy_label, task_label
from algos.config.schema import BACKENDS, EVAL_MODES, WANDB_MODES, field_type, schema_of
from algos.exploration import EXPLORATIONS
from marl_consensus import HEADS, TOPOLOGIES, head_class, make_graph

CORE_KEYS = ("n_robots", "topology", "seed", "absolute_positions", "episode_length", "control")  # set by the config
CORE_KEY_HOME = {
    "n_robots": "n_robots=",
    "topology": "topology=",
    "seed": "seed=",
    "episode_length": "task.episode_length=",
    "control": "task.control=",
    "absolute_positions": "policy.absolute_positions=",
}
SEED_BOUND = 2**63  # torch's generators take 64-bit seeds; evaluation adds its offset to the run's seed


def validate(cfg) -> None:
    """Check keys, names and ranges of ``cfg``; raise :class:`ConfigError` (one line) on the first bad value."""
    check_keys(cfg)
    check_task(cfg)
    check_policy(cfg)
    check_exploration(cfg)
    check_algo(cfg.algo)
    check_graph(cfg)
    check_run(cfg)
    if cfg.evaluate:  # checked before training, not after it
        check_eval(cfg.eval.modes, cfg.eval.trials, cfg.eval.directions, cfg.eval.displacements, cfg.eval.direction)


def positive(name: str, value, strict: bool = True) -> None:
    if value is not None and not (value > 0 if strict else value >= 0):
        raise ConfigError(f"{name} must be {'>' if strict else '>='} 0, got {value}")


def choose(what: str, value, valid) -> None:
    if value not in valid:
        raise ConfigError(f"unknown {what} '{value}'; valid: {', '.join(valid)}")


def check_keys(cfg) -> None:
    """Only declared keys (the config's own schema: training's or a sweep's), the task's module imported, no core
    keyword given twice, names that make a run folder, and finite numbers."""
    found = unknown_key(cfg, schema_of(cfg))
    if found:
        raise ConfigError(found)
    import_task_module(cfg.task)
    twice = [k for k in CORE_KEYS if k in cfg.task.kwargs]
    if twice:
        raise ConfigError(f"task.kwargs.{twice[0]} is set by the config: use {CORE_KEY_HOME[twice[0]]}... instead")
    task_label(cfg.task.name, cfg.task.entry_point)  # names of the run folder and of leaderboard rows
    policy_label(cfg.policy.name, cfg.policy.label)
    for group in ("task", "policy", "exploration", "algo", "topology"):
        for name, value in finite_numbers(cfg[group], group):
            if not math.isfinite(value):
                raise ConfigError(f"{name} must be a finite number, got {value}")


def check_task(cfg) -> None:
    task = cfg.task
    if task.name == "pettingzoo" and task.entry_point is None:
        raise ConfigError("task=pettingzoo needs task.entry_point=package.module:function (returning a ParallelEnv)")
    if task.entry_point is None:
        choose("task", task.name, pz_envs.registered())
    if task.episode_length is not None and task.episode_length < 1:
        raise ConfigError(f"task.episode_length must be >= 1 or null (the task's default), got {task.episode_length}")
    if task.entry_point is not None and task.entry_point.count(":") != 1:
        raise ConfigError(f"task.entry_point must be 'package.module:function', got '{task.entry_point}'")


def check_policy(cfg) -> None:
    policy = cfg.policy
    choose("policy", policy.name, tuple(HEADS))
    positive("policy.init_std", policy.init_std)
    positive("policy.lr", policy.lr)
    if head_class(policy.name).absolute_positions and not policy.absolute_positions:
        raise ConfigError(f"policy={policy.name} needs policy.absolute_positions=true (it acts on absolute positions)")


def check_exploration(cfg) -> None:
    exploration = cfg.exploration
    choose("exploration", exploration.name, EXPLORATIONS)
    if exploration.name == "gsde":
        if exploration.sde_std is None or exploration.sde_learn is None:
            raise ConfigError(
                "exploration=gsde needs exploration.sde_std and exploration.sde_learn "
                "(algos/conf/exploration/gsde.yaml sets them)"
            )
        positive("exploration.sde_std", exploration.sde_std)
    else:
        unused = [k for k in ("sde_std", "sde_learn") if exploration[k] is not None]
        if unused:
            raise ConfigError(f"exploration.{unused[0]} is for exploration=gsde only; {exploration.name} ignores it")


def check_algo(a) -> None:
    choose("algo", a.name, LOSSES)
    positive("algo.critic_lr", a.critic_lr)
    positive("algo.clip_epsilon", a.clip_epsilon)
    positive("algo.max_grad_norm", a.max_grad_norm)
    positive("algo.entropy_coeff", a.entropy_coeff, strict=False)
    positive("algo.critic_coeff", a.critic_coeff, strict=False)
    if a.epochs < 1 or a.minibatch_size < 1:
        raise ConfigError(f"algo.epochs and algo.minibatch_size must be >= 1, got {a.epochs}, {a.minibatch_size}")
    if not (0 < a.gamma <= 1 and 0 <= a.lmbda <= 1):
        raise ConfigError(f"need 0 < algo.gamma <= 1 and 0 <= algo.lmbda <= 1, got {a.gamma}, {a.lmbda}")
    if min(a.critic_hidden, default=1) < 1:
        raise ConfigError(f"algo.critic_hidden must be layer sizes >= 1, got {list(a.critic_hidden)}")


def check_graph(cfg) -> None:
    topology = cfg.topology
    choose("topology", topology.name, TOPOLOGIES + ("custom",))
    if topology.name != "custom" and topology.adjacency is not None:
        raise ConfigError(f"topology.adjacency is for topology=custom only; topology={topology.name} ignores it")
    if cfg.n_robots < 2:
        raise ConfigError(f"n_robots must be >= 2 (a team), got {cfg.n_robots}")
    if topology.name == "custom" and topology.adjacency is not None and len(topology.adjacency) != cfg.n_robots:
        raise ConfigError(
            f"topology.adjacency has {len(topology.adjacency)} robots but n_robots={cfg.n_robots}; "
            f"pass n_robots={len(topology.adjacency)}"
        )
    with as_config_error():
        build_graph(cfg)


def check_run(cfg) -> None:
    choose("backend", cfg.backend, BACKENDS)
    choose("wandb.mode", cfg.wandb.mode, WANDB_MODES)
    for name in ("num_envs", "total_frames", "checkpoint_every_frames"):
        if cfg[name] < 1:
            raise ConfigError(f"{name} must be >= 1, got {cfg[name]}")
    check_seed(cfg.seed)
    for name in ("torch_threads", "nthread"):
        if cfg[name] is not None and cfg[name] < 1:
            raise ConfigError(f"{name} must be >= 1 or null (the default), got {cfg[name]}")
    check_device(cfg.device)


def check_seed(seed: int | None) -> None:
    """The tasks' rule for a seed (:func:`pz_envs.core.check_seed`) and torch's bound, as a :class:`ConfigError`."""
    with as_config_error():
        pz_envs.core.check_seed(seed)
    if seed is not None and seed >= SEED_BOUND:
        raise ConfigError(f"seed must be < 2**63 (torch seeds are 64-bit integers), got {seed}")


def check_device(device: str) -> None:
    """``cpu``, or ``cuda[:i]`` where this torch build has CUDA and GPU ``i``; else a one-line :class:`ConfigError`."""
    kind, _, index = device.partition(":")
    if kind == "cpu" and not index:
        return
    if kind != "cuda" or (index and not index.isdigit()):
        raise ConfigError(f"device must be 'cpu' or 'cuda[:i]', got '{device}'")
    count = torch.cuda.device_count() if torch.cuda.is_available() else 0
    if int(index or 0) >= count:
        have = ", ".join(["cpu", *(f"cuda:{i}" for i in range(count))])
        build = "has no CUDA" if torch.version.cuda is None else f"sees {count} GPU(s)"
        raise ConfigError(f"device={device}, but this torch build ({torch.__version__}) {build}; valid: {have}")


def check_eval(modes, trials: int, directions: int, displacements, direction) -> None:
    """The displacement evaluation's settings (:func:`algos.evaluate.evaluate_checkpoint`); one-line :class:`ConfigError`."""
    modes = list(modes)
    if not modes or any(m not in EVAL_MODES for m in modes) or len(set(modes)) < len(modes):
        raise ConfigError(f"modes must be a list of distinct {' | '.join(EVAL_MODES)}, got {modes}")
    if trials < 1:
        raise ConfigError(f"trials must be >= 1, got {trials}")
    if directions < 1:
        raise ConfigError(f"directions must be >= 1, got {directions}")
    if not displacements or not all(math.isfinite(float(d)) for d in displacements):
        raise ConfigError(f"displacements must be a non-empty list of finite distances (m), got {list(displacements)}")
    if (
        len(direction) != 3
        or not any(float(c) != 0 for c in direction)
        or not all(math.isfinite(float(c)) for c in direction)
    ):
        raise ConfigError(f"direction must be a non-zero finite [dx, dy, dz], got {list(direction)}")


def check_boolean(key: str, value) -> None:
    """A bool key takes true or false: OmegaConf would read any number, and yes/on/y, as a bool."""
    if not isinstance(value, bool):
        raise ConfigError(f"{key} must be true or false, got {value!r}")


def import_task_module(task_cfg) -> None:
    """Import ``task.module`` (a user's module that registers its task on import), or a one-line error."""
    module = task_cfg.get("module")
    if module:
        try:
            importlib.import_module(module)
        except ImportError as err:
            raise ConfigError(
                f"task.module '{module}' does not import ({err}); run from the folder that holds it "
                f"or put that folder on PYTHONPATH"
            ) from None


def build_graph(cfg):
    """The communication graph of ``cfg`` (a connected :class:`marl_consensus.Graph`): a composed config or a
    stored run's (a plain mapping, where an older layout may lack ``kwargs``); a random graph from the run's seed."""
    topo = cfg["topology"]
    if topo["name"] == "custom":
        if topo.get("adjacency") is None:
            raise ConfigError("topology=custom needs topology.adjacency=[[0,1],[1,0]] (a symmetric 0/1 matrix)")
        return make_graph([list(row) for row in topo["adjacency"]])
    return make_graph(topo["name"], cfg["n_robots"], seed=cfg.get("seed"), **dict(topo.get("kwargs") or {}))


def unknown_key(node, schema, prefix: str = "") -> str | None:
    """The first key of ``node`` (a config) that ``schema`` (a dataclass) does not declare, with its valid siblings.

    Free-form dict fields (``kwargs``) are not checked: their keys belong to the task or policy.
    """
    fields = {f.name: f for f in dataclasses.fields(schema)}
    for key in node.keys() if hasattr(node, "keys") else ():
        if key not in fields:
            return f"unknown config key '{prefix}{key}'; valid keys{f' of {prefix[:-1]}' if prefix else ''}: {', '.join(fields)}"
        sub = field_type(schema, key)
        if dataclasses.is_dataclass(sub) and node[key] is not None:
            found = unknown_key(node[key], sub, f"{prefix}{key}.")
            if found:
                return found
    return None


def finite_numbers(node, prefix: str):
    """(dotted key, value) of every int/float leaf below ``node`` (dicts and lists)."""
    if isinstance(node, (dict, DictConfig)):
        items = node.items()
    elif isinstance(node, (list, tuple, ListConfig)):
        items = enumerate(node)
    else:
        return
    for key, value in items:
        name = f"{prefix}.{key}"
        if isinstance(value, bool) or value is None or isinstance(value, str):
            continue
        if isinstance(value, (int, float)):
            yield name, value
        else:
            yield from finite_numbers(value, name)
