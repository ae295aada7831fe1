"""Structured configuration: the Hydra schema and its validation.

The dataclasses declare the keys and their types; every value lives in the YAML files of ``algos/conf``
(``MISSING`` here; ``None`` only where a key may be left unset). Hydra type-checks them. :func:`validate`
checks what types cannot (names, ranges, the graph) and raises :class:`ConfigError` with one line naming
the valid choices.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import ChoiceSweep
from hydra.errors import ConfigCompositionException, MissingConfigException, OverrideParseException
from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf
from omegaconf.errors import ConfigAttributeError, InterpolationResolutionError

import pz_envs
from algos.algorithm import LOSSES
from algos.exploration import EXPLORATIONS
from marl_consensus import HEADS, TOPOLOGIES, head_class, make_graph

CONF_DIR = Path(__file__).parent / "conf"
BACKENDS = ("native", "pettingzoo")  # algos.envs.make_train_env
WANDB_MODES = ("offline", "online", "disabled")  # algos.loggers.make_loggers
# algos.evaluate's modes: the mean law (the deployable controller) | with the trained exploration noise
EVAL_MODES = ("deterministic", "stochastic")
GROUPS = ("task", "policy", "exploration", "algo", "topology", "eval")


class ConfigError(ValueError):
    """A bad configuration value; the message is one line."""


@dataclass
class TaskConfig:  # algos/conf/task/*.yaml
    name: str = MISSING
    episode_length: int | None = None  # None: the task's default
    control: str | None = None  # None: the task's default control mode
    kwargs: dict[str, Any] = field(default_factory=dict)  # the task's own keywords
    entry_point: str | None = None  # "module:function" returning a PettingZoo ParallelEnv
    module: str | None = None  # a module of yours imported first: it registers a task and/or a policy head


@dataclass
class PolicyConfig:  # algos/conf/policy/*.yaml
    name: str = MISSING
    label: str | None = None  # the policy's name in leaderboards (a variant: icnn_relu); None: name
    absolute_positions: bool = MISSING  # the observation also holds the robot's own position (FCNN, Normflow)
    init_std: float = MISSING  # exploration std, a fraction of the action half-range (tuned per policy)
    lr: float | None = None  # the policy's own learning rate (tuned per policy); None: algo.lr
    kwargs: dict[str, Any] = field(default_factory=dict)  # the head's keywords


@dataclass
class ExplorationConfig:  # algos/conf/exploration/*.yaml
    name: str = MISSING
    sde_std: float | None = None  # gsde only
    sde_learn: bool | None = None  # gsde only


@dataclass
class AlgoConfig:  # algos/conf/algo/*.yaml
    name: str = MISSING
    lr: float = MISSING  # Adam's learning rate of the critic, and of the actor unless policy.lr sets its own
    gamma: float = MISSING  # discount factor
    lmbda: float = MISSING  # GAE's lambda
    clip_epsilon: float = MISSING  # PPO's clip range of the probability ratio
    entropy_coeff: float = MISSING  # weight of the entropy bonus
    critic_coeff: float = MISSING  # weight of the value loss
    epochs: int = MISSING  # passes over each iteration's batch
    minibatch_size: int = MISSING
    max_grad_norm: float = MISSING  # gradients clipped to this norm
    critic_hidden: list[int] = MISSING  # hidden sizes of the critic's MLP
    normalize_critic: bool = MISSING


@dataclass
class TopologyConfig:  # algos/conf/topology/*.yaml
    name: str = MISSING
    kwargs: dict[str, Any] = field(default_factory=dict)  # keywords of marl_consensus.make_graph
    adjacency: list[list[int]] | None = None  # only for name=custom


@dataclass
class WandbConfig:
    mode: str = MISSING
    project: str = MISSING  # the wandb project of the runs


@dataclass
class EvalConfig:  # algos/conf/eval/default.yaml: after training (evaluate=true) and python -m algos.evaluate
    displacements: list[float] = MISSING
    trials: int = MISSING
    direction: list[float] = MISSING  # the heading of the displacement (the first one with directions > 1)
    directions: int = MISSING  # > 1: that many horizontal directions, 360/directions degrees apart from `direction`
    video: bool = MISSING
    modes: list[str] = MISSING  # deterministic (the mean law) and/or stochastic (with the trained exploration noise)


@dataclass
class TransferConfig:  # a sweep's zero-shot transfer (algos/bench/transfer.py; the standard experiment sets it)
    sources: list[list[Any]] = MISSING  # [n_robots, topology] cells whose runs are evaluated on the grid below
    n_robots: list[int] = MISSING  # team sizes of the transfer grid
    topologies: list[str] = MISSING  # graphs of the transfer grid
    trials: int = MISSING


@dataclass
class Config:  # algos/conf/config.yaml
    task: TaskConfig = MISSING
    policy: PolicyConfig = MISSING
    exploration: ExplorationConfig = MISSING
    algo: AlgoConfig = MISSING
    topology: TopologyConfig = MISSING
    eval: EvalConfig = MISSING
    n_robots: int = MISSING  # robots in the team (an adjacency matrix sets its own)
    seed: int = MISSING  # seeds torch, the episodes' starts and the evaluation's
    num_envs: int = MISSING
    total_frames: int = MISSING
    checkpoint_every_frames: int = MISSING  # env steps between checkpoints (and one at the end)
    resume: bool = MISSING
    run_dir: str = MISSING  # the run's folder (default: runs/<task>_<policy>_<algo>_n<n>_<graph>_s<seed>)
    device: str = MISSING
    backend: str = MISSING
    nthread: int | None = MISSING
    torch_threads: int | None = MISSING
    progress: bool = MISSING  # progress bars of training and evaluation
    evaluate: bool = MISSING
    wandb: WandbConfig = MISSING
    store: str | None = MISSING  # sweeps: copy each finished run's result rows here (algos.bench.store)
    store_commit: bool = MISSING  # sweeps: and commit them to the git repository holding ``store``
    transfer: TransferConfig = MISSING  # sweeps: evaluate runs of the source cells on other (n, graph) cells


NAME_SEPARATORS = ("/", "\\", "\0")


def safe_name(name, what: str) -> str:
    """``name`` as one file or folder name, or a one-line :class:`ConfigError`: a name built from a config or an
    argument (a run folder from a label, ``--name``) must not climb out of, or below, the folder it is made in."""
    text = str(name)
    if text in ("", ".", "..") or any(sep in text for sep in NAME_SEPARATORS):
        raise ConfigError(
            f"{what} '{text}' must be a plain name, not a path: '.', '..' and names holding '/' or '\\' are "
            f"refused; e.g. icnn_v2"
        )
    return text


def inside(parent, name, what: str) -> Path:
    """``parent / name``, ``name`` checked by :func:`safe_name`."""
    return Path(parent) / safe_name(name, what)


def task_label(name: str, entry_point: str | None = None) -> str:
    """A task's name in run folders: its registered name, or for a PettingZoo entry point the entry point
    (``mpe2.simple_spread_v4:parallel_env`` -> ``mpe2.simple_spread_v4-parallel_env``), so that two envs never
    share a folder."""
    if not entry_point:
        return safe_name(name, "task.name")
    return safe_name(entry_point.replace(":", "-").replace("/", "-"), "task.entry_point")


def policy_label(name: str, label: str | None = None) -> str:
    """A policy's name in run folders and leaderboards: its label (a variant: ``icnn_relu``), else its name."""
    return safe_name(label or name, "policy.label" if label else "policy.name")


def default_backend(entry_point: str | None) -> str:
    """``backend``'s default: a task given by ``task.entry_point`` (a PettingZoo ParallelEnv, ``task=pettingzoo``)
    trains through torchrl's PettingZooWrapper, every other task on its batched core."""
    return "pettingzoo" if entry_point else "native"


def register_schema() -> None:
    """Register the schema that the top YAML extends (``defaults: [config_schema, ...]``) and its resolvers: the
    run folders' names (``task_label``, ``policy_label``) and ``default_backend``."""
    resolvers = (("task_label", task_label), ("policy_label", policy_label), ("default_backend", default_backend))
    for name, resolver in resolvers:
        if not OmegaConf.has_resolver(name):
            OmegaConf.register_new_resolver(name, resolver)
    ConfigStore.instance().store(name="config_schema", node=Config)  # types every group through Config's fields


def compose_config(overrides: list[str], return_hydra_config: bool = False):
    """The training config for command-line style ``overrides``, composed by Hydra outside ``@hydra.main``;
    an unknown config name or a value of the wrong type is a one-line :class:`ConfigError`."""
    register_schema()
    check_booleans(parse_overrides(overrides))
    try:
        with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
            return compose("config", overrides=list(overrides), return_hydra_config=return_hydra_config)
    except MissingConfigException as err:
        group, _, name = (err.missing_cfg_file or "").rpartition("/")
        raise ConfigError(f"unknown {group or 'config'} '{name}'; valid: {', '.join(err.options or [])}") from None
    except ConfigCompositionException as err:
        cause = err.__cause__
        parent = (getattr(cause, "full_key", None) or "").rpartition(".")[0]
        keys = schema_keys(parent) if isinstance(cause, ConfigAttributeError) and cause.full_key else None
        if keys:  # a key that the schema does not declare
            where = f" of {parent}" if parent else ""
            raise ConfigError(f"unknown config key '{cause.full_key}'; valid keys{where}: {', '.join(keys)}") from None
        lines = [line.rstrip(".") for line in str(err).splitlines() if line.strip()]  # e.g. "use +key=value"
        because = f": {str(cause).splitlines()[0]}" if cause and len(lines) == 1 else ""
        raise ConfigError("; ".join(lines) + because) from None


def schema_keys(dotted: str) -> list[str] | None:
    """The keys :class:`Config` declares at ``dotted`` (``""``: the top level, ``algo``: AlgoConfig's); None
    where ``dotted`` is a free-form dict (``task.kwargs``)."""
    schema = Config
    for part in filter(None, dotted.split(".")):
        schema = field_type(schema, part)
        if not dataclasses.is_dataclass(schema):
            return None
    return [f.name for f in dataclasses.fields(schema)]


def field_type(schema, name: str):
    """The declared type of ``schema``'s field ``name`` (a dataclass of this module where it names one)."""
    kind = {f.name: f.type for f in dataclasses.fields(schema)}.get(name)
    return getattr(sys.modules[__name__], kind, None) if isinstance(kind, str) else kind


def group_choices(group: str) -> list[str]:
    """The YAML options of a config group."""
    return sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))


def check_group_overrides(argv: list[str]) -> None:
    """Fail fast, in one line, on ``task=foo`` style overrides naming no YAML option."""
    for arg in argv:
        key, sep, value = arg.partition("=")
        key = key.lstrip("+~")
        if not sep or key not in GROUPS or "(" in value:  # choice(...), glob(...): left to Hydra
            continue
        choices = group_choices(key)
        for option in value.split(","):
            if option not in choices:
                raise ConfigError(f"unknown {key} '{option}'; valid: {', '.join(choices)}")


def check_overrides(argv: list[str]):
    """Fail fast, in one line, on a command line's overrides: their syntax, group options
    (:func:`check_group_overrides`), then the config they compose to, whose key and type errors Hydra would print
    over several lines, and the run folder's name (:func:`check_run_folder`). Sweep values (``a,b``,
    ``range(5)``) are left to the sweep's own jobs but for those that name the run folder; with a flag
    (``--multirun``, ``--help``, ``--cfg``) Hydra's own handling runs unchecked. Returns the composed config (with
    its ``hydra`` node), None when unchecked."""
    check_group_overrides(argv)
    if any(a.startswith("-") for a in argv):
        return None
    overrides = parse_overrides(argv)
    check_booleans(overrides)
    cfg = compose_config([a for a, o in zip(argv, overrides) if not o.is_sweep_override()], return_hydra_config=True)
    check_given(cfg)
    check_run_folder(cfg, overrides)
    return cfg


def parse_overrides(argv: list[str]) -> list:
    """Hydra's parse of each override, or a one-line :class:`ConfigError` naming the one that does not parse."""
    parser = OverridesParser.create()
    parsed = []
    for arg in argv:
        try:
            parsed.append(parser.parse_overrides([arg])[0])
        except OverrideParseException as err:
            raise ConfigError(f"cannot parse the override '{arg}': {str(err).splitlines()[0]}") from None
    return parsed


def fixed_overrides(overrides: list[str]) -> list[str]:
    """The overrides that set one value (not a sweep such as ``a,b`` or ``range(5)``)."""
    return [a for a, o in zip(overrides, parse_overrides(overrides)) if not o.is_sweep_override()]


def declared_type(dotted: str) -> str | None:
    """The type :class:`Config` declares for key ``dotted`` (``"evaluate"``: ``"bool"``); None for a free-form key."""
    schema, kind = Config, None
    for part in dotted.split("."):
        if not dataclasses.is_dataclass(schema):
            return None
        kind = {f.name: f.type for f in dataclasses.fields(schema)}.get(part)
        schema = field_type(schema, part)
    return kind if isinstance(kind, str) else None


def check_boolean(key: str, value) -> None:
    """A bool key takes true or false: OmegaConf would read any number, and yes/on/y, as a bool."""
    if not isinstance(value, bool):
        raise ConfigError(f"{key} must be true or false, got {value!r}")


def check_booleans(overrides: list) -> None:
    """:func:`check_boolean` on every value that parsed overrides give a key the schema declares ``bool``."""
    for override in overrides:
        if override.is_delete() or declared_type(override.key_or_group) != "bool":
            continue
        value = override.value()
        for one in value.list if isinstance(value, ChoiceSweep) else [value]:  # a range() is never of bools
            check_boolean(override.key_or_group, one)


def check_given(cfg) -> None:
    """Every ``???`` of the composed config (its ``hydra`` node aside) has a value, or one line naming the keys."""
    missing = []

    def walk(node, prefix: str) -> None:
        for key in node:
            if OmegaConf.is_missing(node, key):
                missing.append(f"{prefix}{key}")
            elif isinstance(child := node._get_node(key), DictConfig):  # the node itself: nothing is resolved
                walk(child, f"{prefix}{key}.")

    walk(OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"]), "")
    if missing:
        given = " ".join(f"{k}=..." for k in missing)
        raise ConfigError(f"no value for {', '.join(missing)}: give {given} on the command line")


def check_run_folder(cfg, overrides: list) -> None:
    """The run folder's name that Hydra will build (``hydra.sweep.subdir``; ``hydra.run.dir`` is ``runs/`` and
    it) must be one plain name (:func:`safe_name`), checked before Hydra creates the folder: for the composed
    config, and for every value swept of a key the name is built from."""
    task_label(cfg.task.name, cfg.task.entry_point)
    policy_label(cfg.policy.name, cfg.policy.label)
    template = OmegaConf.to_container(cfg.hydra.sweep, resolve=False)["subdir"]
    try:
        name = OmegaConf.select(cfg, "hydra.sweep.subdir")
    except InterpolationResolutionError as err:
        raise ConfigError(f"hydra.sweep.subdir: {str(err).splitlines()[0]}") from None
    safe_name(name, "the run folder's name (hydra.sweep.subdir)")
    named_by = set(re.findall(r"\$\{([\w.]+)\}", str(template)))
    for override in overrides:
        value = override.value()
        if override.key_or_group in named_by and isinstance(value, ChoiceSweep):
            for one in value.list:
                safe_name(one, override.key_or_group)


CORE_KEYS = ("n_robots", "topology", "seed", "absolute_positions", "episode_length", "control")  # set by the config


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


def checkpoint_config(saved: dict, where, task_module: str | None = None, entry_point: str | None = None) -> DictConfig:
    """The config a checkpoint was trained with, to rebuild its task and policy from, without running code that
    the checkpoint names: a built-in (or already registered) task is rebuilt from the registry by name; a user's
    task module or a PettingZoo entry point is imported only when the caller names it again (``task_module``,
    ``entry_point``, equal to the checkpoint's), never taken from the file - its digest is no signature, anyone
    can recompute it. A config holding an interpolation (``${...}``; a checkpoint's config is resolved) is
    refused as well. Every refusal is one :class:`ConfigError` line."""
    task = saved.get("task") if isinstance(saved.get("task"), dict) else {}
    for key, argument, given in (("module", "task_module", task_module), ("entry_point", "entry_point", entry_point)):
        recorded = task.get(key)
        if given is not None and recorded is None:
            raise ConfigError(f"{where}: {argument}={given} given, but its task {task.get('name')!r} has no task.{key}")
        if recorded is not None and given is None:
            raise ConfigError(
                f"{where} was trained on task.{key}={recorded!r}: a checkpoint never imports the code it names; "
                f"pass {argument}={recorded!r} to load it with that code, if you trust it"
            )
        if recorded != given:
            raise ConfigError(f"{where}: {argument}={given} does not match its task.{key}={recorded!r}")
    if any("${" in text for text in _strings(saved)):
        raise ConfigError(f"{where}: its config holds an interpolation (${{...}}); a checkpoint's config is resolved")
    cfg = OmegaConf.create(saved)
    if task_module is not None:
        import_task_module(cfg.task)
    if entry_point is None and task.get("name") not in pz_envs.registered():
        raise ConfigError(
            f"{where}: its task {task.get('name')!r} is not registered here; registered: {', '.join(pz_envs.registered())}"
        )
    return cfg


def _strings(node):
    """Every text leaf below ``node`` (dicts and lists)."""
    if isinstance(node, str):
        yield node
    elif isinstance(node, dict):
        for value in node.values():
            yield from _strings(value)
    elif isinstance(node, (list, tuple)):
        for value in node:
            yield from _strings(value)


def build_graph(cfg):
    """The communication graph of ``cfg`` (a connected :class:`marl_consensus.Graph`)."""
    topo = cfg.topology
    if topo.name == "custom":
        if topo.adjacency is None:
            raise ConfigError("topology=custom needs topology.adjacency=[[0,1],[1,0]] (a symmetric 0/1 matrix)")
        return make_graph([list(row) for row in topo.adjacency])
    return make_graph(topo.name, cfg.n_robots, seed=cfg.seed, **dict(topo.kwargs))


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


def _finite_numbers(node, prefix: str):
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
            yield from _finite_numbers(value, name)


def validate(cfg) -> None:
    """Check keys, names and ranges of ``cfg``; raise :class:`ConfigError` (one line) on the first bad value."""
    found = unknown_key(cfg, Config)
    if found:
        raise ConfigError(found)
    import_task_module(cfg.task)
    twice = [k for k in CORE_KEYS if k in cfg.task.kwargs]
    if twice:
        where = {
            "n_robots": "n_robots=",
            "topology": "topology=",
            "seed": "seed=",
            "episode_length": "task.episode_length=",
            "control": "task.control=",
            "absolute_positions": "policy.absolute_positions=",
        }
        raise ConfigError(f"task.kwargs.{twice[0]} is set by the config: use {where[twice[0]]}... instead")
    task_label(cfg.task.name, cfg.task.entry_point)  # names of the run folder and of leaderboard rows
    policy_label(cfg.policy.name, cfg.policy.label)
    for group in ("task", "policy", "exploration", "algo", "topology"):
        for name, value in _finite_numbers(cfg[group], group):
            if not math.isfinite(value):
                raise ConfigError(f"{name} must be a finite number, got {value}")

    def positive(name, value, strict=True):
        if value is not None and not (value > 0 if strict else value >= 0):
            raise ConfigError(f"{name} must be {'>' if strict else '>='} 0, got {value}")

    def choose(what, value, valid):
        if value not in valid:
            raise ConfigError(f"unknown {what} '{value}'; valid: {', '.join(valid)}")

    if cfg.task.name == "pettingzoo" and cfg.task.entry_point is None:
        raise ConfigError("task=pettingzoo needs task.entry_point=package.module:function (returning a ParallelEnv)")
    if cfg.task.entry_point is None:
        choose("task", cfg.task.name, pz_envs.registered())
    choose("policy", cfg.policy.name, tuple(HEADS))
    choose("exploration", cfg.exploration.name, EXPLORATIONS)
    positive("policy.init_std", cfg.policy.init_std)
    positive("policy.lr", cfg.policy.lr)
    if cfg.exploration.name == "gsde":
        if cfg.exploration.sde_std is None or cfg.exploration.sde_learn is None:
            raise ConfigError(
                "exploration=gsde needs exploration.sde_std and exploration.sde_learn "
                "(algos/conf/exploration/gsde.yaml sets them)"
            )
        positive("exploration.sde_std", cfg.exploration.sde_std)
    choose("algo", cfg.algo.name, LOSSES)
    choose("backend", cfg.backend, BACKENDS)
    choose("wandb.mode", cfg.wandb.mode, WANDB_MODES)
    choose("topology", cfg.topology.name, TOPOLOGIES + ("custom",))
    if cfg.topology.name != "custom" and cfg.topology.adjacency is not None:
        raise ConfigError(f"topology.adjacency is for topology=custom only; topology={cfg.topology.name} ignores it")
    if cfg.exploration.name != "gsde":
        unused = [k for k in ("sde_std", "sde_learn") if cfg.exploration[k] is not None]
        if unused:
            raise ConfigError(
                f"exploration.{unused[0]} is for exploration=gsde only; {cfg.exploration.name} ignores it"
            )
    if head_class(cfg.policy.name).absolute_positions and not cfg.policy.absolute_positions:
        raise ConfigError(
            f"policy={cfg.policy.name} needs policy.absolute_positions=true (it acts on absolute positions)"
        )
    if cfg.n_robots < 2:
        raise ConfigError(f"n_robots must be >= 2 (a team), got {cfg.n_robots}")
    if (
        cfg.topology.name == "custom"
        and cfg.topology.adjacency is not None
        and len(cfg.topology.adjacency) != cfg.n_robots
    ):
        raise ConfigError(
            f"topology.adjacency has {len(cfg.topology.adjacency)} robots but n_robots={cfg.n_robots}; "
            f"pass n_robots={len(cfg.topology.adjacency)}"
        )
    for name in ("num_envs", "total_frames", "checkpoint_every_frames"):
        if cfg[name] < 1:
            raise ConfigError(f"{name} must be >= 1, got {cfg[name]}")
    check_seed(cfg.seed)
    for name in ("torch_threads", "nthread"):
        if cfg[name] is not None and cfg[name] < 1:
            raise ConfigError(f"{name} must be >= 1 or null (the default), got {cfg[name]}")
    if cfg.task.episode_length is not None and cfg.task.episode_length < 1:
        raise ConfigError(
            f"task.episode_length must be >= 1 or null (the task's default), got {cfg.task.episode_length}"
        )
    if cfg.task.entry_point is not None and cfg.task.entry_point.count(":") != 1:
        raise ConfigError(f"task.entry_point must be 'package.module:function', got '{cfg.task.entry_point}'")
    a = cfg.algo
    positive("algo.lr", a.lr)
    positive("algo.clip_epsilon", a.clip_epsilon)
    positive("algo.max_grad_norm", a.max_grad_norm)
    positive("algo.entropy_coeff", a.entropy_coeff, strict=False)
    positive("algo.critic_coeff", a.critic_coeff, strict=False)
    if a.epochs < 1 or a.minibatch_size < 1:
        raise ConfigError(f"algo.epochs and algo.minibatch_size must be >= 1, got {a.epochs}, {a.minibatch_size}")
    if not (0 < a.gamma <= 1 and 0 <= a.lmbda <= 1):
        raise ConfigError(f"need 0 < algo.gamma <= 1 and 0 <= algo.lmbda <= 1, got {a.gamma}, {a.lmbda}")
    check_device(cfg.device)
    if min(a.critic_hidden, default=1) < 1:
        raise ConfigError(f"algo.critic_hidden must be layer sizes >= 1, got {list(a.critic_hidden)}")
    if cfg.evaluate:  # checked before training, not after it
        check_eval(cfg.eval.modes, cfg.eval.trials, cfg.eval.directions, cfg.eval.displacements, cfg.eval.direction)
    t = cfg.transfer
    if t.sources:
        for source in t.sources:
            if len(source) != 2:
                raise ConfigError(f"transfer.sources holds [n_robots, topology] pairs, got {list(source)}")
            choose("transfer.sources topology", source[1], TOPOLOGIES)
        for topology in t.topologies:
            choose("transfer.topologies entry", topology, TOPOLOGIES)
        if min(t.n_robots, default=0) < 2 or t.trials < 1:
            raise ConfigError(f"transfer needs n_robots >= 2 and trials >= 1, got {list(t.n_robots)}, {t.trials}")
    with as_config_error():
        build_graph(cfg)


SEED_BOUND = 2**63  # torch's generators take 64-bit seeds; evaluation adds its offset to the run's seed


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


@contextlib.contextmanager
def as_config_error():
    """Turn a ``ValueError`` raised while building envs or models into a :class:`ConfigError`."""
    try:
        yield
    except ConfigError:
        raise
    except ValueError as err:
        raise ConfigError(str(err).splitlines()[0]) from None


def parse_cli(schema, argv: list[str], usage: str, defaults: str | None = None):
    """``key=value`` arguments merged into the dataclass ``schema`` over the values of the YAML file
    ``defaults`` (a path under ``algos/conf``, e.g. ``eval/default.yaml``), if given; ``--help`` prints the
    keys and their defaults. Returns an instance. Bad keys or values raise a one-line :class:`ConfigError`."""
    base = OmegaConf.merge(OmegaConf.structured(schema), OmegaConf.load(CONF_DIR / defaults) if defaults else {})
    if any(a in ("-h", "--help") for a in argv):
        lines = [f"usage: {usage}", "", "options (key=value; defaults in brackets):"]
        for f in dataclasses.fields(schema):
            default = "required" if OmegaConf.is_missing(base, f.name) else OmegaConf.to_container(base)[f.name]
            lines.append(f"  {f.name:<14} [{default}]")
        print("\n".join(lines))
        sys.exit(0)
    bad = [a for a in argv if "=" not in a]
    if bad:
        raise ConfigError(f"arguments are key=value, got '{bad[0]}'; see --help")
    try:
        given = OmegaConf.from_cli(argv)
        for f in dataclasses.fields(schema):
            if f.type == "bool" and f.name in given:
                check_boolean(f.name, given[f.name])
        args = OmegaConf.merge(base, given)
    except ConfigError:
        raise
    except Exception as err:  # OmegaConf's validation errors span several lines
        raise ConfigError(str(err).splitlines()[0]) from None
    missing = [f.name for f in dataclasses.fields(schema) if OmegaConf.is_missing(args, f.name)]
    if missing:
        raise ConfigError(f"usage: {usage} (missing {', '.join(missing)})")
    return schema(**OmegaConf.to_container(args))


def exit_on_config_error(fn):
    """Run ``fn()``; print a :class:`ConfigError` as one ``error:`` line and exit with status 2."""
    try:
        return fn()
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
