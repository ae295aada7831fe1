"""Composition: a command line's overrides -> the config Hydra composes, each error one :class:`ConfigError` line.

A primary config ``X.yaml`` of ``algos/conf`` starts its defaults with ``X_schema``, the dataclass that types it:
``config.yaml`` (training) with :class:`~algos.config.schema.Config`, registered by :func:`register_schema`;
``sweep.yaml`` with a sweep's extension of it (:mod:`algos.bench.settings`).
"""

from __future__ import annotations

import re

from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import ChoiceSweep, Glob
from hydra.errors import ConfigCompositionException, MissingConfigException, OverrideParseException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigAttributeError, InterpolationResolutionError

from algos.config.errors import ConfigError
from algos.config.names import default_backend, policy_label, safe_name, task_label
from algos.config.schema import CONF_DIR, GROUPS, Config, declared_type, schema_keys
from algos.config.validate import check_boolean

TRAINING = "config"  # the training config, algos/conf/config.yaml


def register_schema() -> None:
    """Register the schema that the top YAML extends (``defaults: [config_schema, ...]``) and its resolvers: the
    run folders' names (``task_label``, ``policy_label``) and ``default_backend``."""
    resolvers = (("task_label", task_label), ("policy_label", policy_label), ("default_backend", default_backend))
    for name, resolver in resolvers:
        if not OmegaConf.has_resolver(name):
            OmegaConf.register_new_resolver(name, resolver)
    ConfigStore.instance().store(name=f"{TRAINING}_schema", node=Config)  # types every group through Config's fields


def primary_schema(config_name: str):
    """The dataclass registered as ``<config_name>_schema``: what the primary config ``config_name`` declares."""
    node = ConfigStore.instance().load(f"{config_name}_schema.yaml").node
    return OmegaConf.get_type(node)


def compose_config(overrides: list[str], return_hydra_config: bool = False, config_name: str = TRAINING):
    """The config ``config_name`` (training's by default) for command-line style ``overrides``, composed by Hydra
    outside ``@hydra.main``; an unknown config name or a value of the wrong type is a one-line :class:`ConfigError`."""
    register_schema()
    schema = primary_schema(config_name)
    check_booleans(parse_overrides(overrides), schema)
    try:
        with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
            return compose(config_name, overrides=list(overrides), return_hydra_config=return_hydra_config)
    except MissingConfigException as err:
        group, _, name = (err.missing_cfg_file or "").rpartition("/")
        raise ConfigError(f"unknown {group or 'config'} '{name}'; valid: {', '.join(err.options or [])}") from None
    except ConfigCompositionException as err:
        cause = err.__cause__
        parent = (getattr(cause, "full_key", None) or "").rpartition(".")[0]
        keys = schema_keys(parent, schema) if isinstance(cause, ConfigAttributeError) and cause.full_key else None
        if keys:  # a key that the schema does not declare
            where = f" of {parent}" if parent else ""
            raise ConfigError(f"unknown config key '{cause.full_key}'; valid keys{where}: {', '.join(keys)}") from None
        lines = [line.rstrip(".") for line in str(err).splitlines() if line.strip()]  # e.g. "use +key=value"
        because = f": {str(cause).splitlines()[0]}" if cause and len(lines) == 1 else ""
        raise ConfigError("; ".join(lines) + because) from None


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


def check_overrides(argv: list[str], config_name: str = TRAINING):
    """Fail fast, in one line, on a command line's overrides: their syntax, group options
    (:func:`check_group_overrides`), then the config they compose to, whose key and type errors Hydra would print
    over several lines, and the run folder's name (:func:`check_run_folder`). A sweep (``a,b``, ``range(5)``, on
    the command line or in an experiment's grid) is checked at its first value, the config its first job composes
    (the other values are left to their jobs, but for those that name the run folder); with a flag
    (``--multirun``, ``--help``, ``--cfg``) Hydra's own handling runs unchecked. Returns the composed config (with
    its ``hydra`` node), None when unchecked."""
    check_group_overrides(argv)
    if any(a.startswith("-") for a in argv):
        return None
    overrides = parse_overrides(argv)
    register_schema()
    check_booleans(overrides, primary_schema(config_name))
    cfg = compose_config(first_job(argv, overrides), return_hydra_config=True, config_name=config_name)
    # the sweep grid of an experiment file: its first values too (a policy's lr may be an interpolation that only
    # a swept value makes concrete, as in standard_search)
    given = {o.key_or_group for o in overrides}
    grid = {k: v for k, v in (OmegaConf.select(cfg, "hydra.sweeper.params") or {}).items() if k not in given}
    if grid:
        grid_argv = [f"{k}={v}" for k, v in grid.items()]
        more = first_job(grid_argv, parse_overrides(grid_argv))
        cfg = compose_config(first_job(argv, overrides) + more, return_hydra_config=True, config_name=config_name)
    check_given(cfg)
    check_not_circular(cfg)
    check_run_folder(cfg, overrides)
    return cfg


def check_not_circular(cfg) -> None:
    """No key's value refers back to itself through interpolations (``policy.lr: ${algo.critic_lr}`` with an
    experiment's ``algo.critic_lr: ${policy.lr}``), or one line naming the key; other resolution errors (Hydra's
    runtime resolvers, not set before its run) are left to the run."""
    for key in cfg:
        if key == "hydra":
            continue
        try:
            node = cfg._get_node(key)  # a child keeps its root: its interpolations resolve against the whole config
            OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else cfg[key]
        except InterpolationResolutionError as err:
            if "Recursive interpolation" in str(err):
                where = getattr(err, "full_key", None) or key
                raise ConfigError(
                    f"{where}: its value refers back to itself through interpolations; give it a value (e.g. {where}=...)"
                ) from None


def first_job(argv: list[str], overrides: list) -> list[str]:
    """The command line of a sweep's first job: every sweep (``a,b``, ``range(5)``) replaced by its first value
    (a ``glob`` is left out: it needs the config store to expand)."""
    out = []
    for arg, override in zip(argv, overrides):
        if not override.is_sweep_override():
            out.append(arg)
            continue
        if isinstance(override.value(), Glob):
            continue
        first = next(iter(override.sweep_string_iterator()), None)
        if first is not None:
            out.append(f"{override.get_key_element()}={first}")
    return out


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


def check_booleans(overrides: list, schema=Config) -> None:
    """:func:`check_boolean` on every value that parsed overrides give a key ``schema`` declares ``bool``."""
    for override in overrides:
        if override.is_delete() or declared_type(override.key_or_group, schema) != "bool":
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
