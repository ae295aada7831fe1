"""``--help`` of ``ic-train`` and ``ic-sweep``: each config group's options, then every key with its default and
one line saying what it is - the comment beside its field in the schema (``algos/config/schema.py``, a sweep's
``algos/bench/settings.py``) or, where that has none, beside its default in ``algos/conf``. ``--cfg job`` still
prints the whole composed config."""

from __future__ import annotations

import dataclasses
import inspect
import io
import json
import re
import sys
import tokenize
from pathlib import Path

from omegaconf import OmegaConf

from algos import config
from algos.config.compose import TRAINING, primary_schema

YAML_KEY = re.compile(r"^(?P<indent> *)(?P<key>[A-Za-z_][\w.-]*):(?P<value>[^#]*)(#\s*(?P<comment>.*))?$")


def yaml_comments(path: Path) -> dict[str, str]:
    """``{dotted key: comment}`` of the keys a YAML file comments on their own line (nested keys dotted)."""
    found, stack = {}, []
    for line in path.read_text().splitlines():
        match = YAML_KEY.match(line)
        if not match:
            continue
        depth = len(match["indent"]) // 2
        stack[depth:] = [match["key"]]
        if match["comment"]:
            found[".".join(stack)] = match["comment"].strip()
    return found


def schema_comments(schema: type) -> dict[str, str]:
    """``{field: comment}`` of a schema dataclass: the comment that ends each field's line in its source."""
    lines, _ = inspect.getsourcelines(schema)
    found = {}
    for token in tokenize.generate_tokens(io.StringIO("".join(lines)).readline):
        if token.type == tokenize.COMMENT:
            field = re.match(r"\s*(\w+)\s*:", token.line)
            if field and token.line.lstrip().startswith(field[1]):
                found[field[1]] = token.string.lstrip("# ").strip()
    return found


def describe(key: str, comments: dict[str, str]) -> str:
    """The line of help of dotted ``key``: its comment, else a generic one for a group's ``name`` and ``kwargs``."""
    if key in comments:
        return comments[key]
    group, _, rest = key.partition(".")
    if rest == "name":
        return f"the {group} option (the group's choice, above)"
    if rest.startswith("kwargs."):
        return f"a keyword of the {group} (its constructor's, passed as is)"
    return ""


def default_choices() -> dict[str, str]:
    """``{group: default option}`` of the top config's defaults list."""
    defaults = OmegaConf.load(config.CONF_DIR / "config.yaml").defaults
    return {k: v for item in defaults if OmegaConf.is_dict(item) for k, v in item.items() if k in config.GROUPS}


def all_comments(config_name: str = TRAINING) -> dict[str, str]:
    """Every key's line of the primary config ``config_name``: its schema field's comment (what the key is), else
    the comment beside its default in the default option's YAML, ``config.yaml`` or the primary's own YAML."""
    comments = yaml_comments(config.CONF_DIR / f"{TRAINING}.yaml")
    comments.update(yaml_comments(config.CONF_DIR / f"{config_name}.yaml"))
    chosen = default_choices()
    schema = primary_schema(config_name)
    for name in (f.name for f in dataclasses.fields(schema)):
        if name in config.GROUPS:
            yaml = yaml_comments(config.CONF_DIR / name / f"{chosen[name]}.yaml")
            comments.update({f"{name}.{k}": c for k, c in yaml.items()})
        group = config.field_type(schema, name)
        if dataclasses.is_dataclass(group):
            comments.update({f"{name}.{k}": c for k, c in schema_comments(group).items()})
    for cls in reversed([c for c in schema.__mro__ if dataclasses.is_dataclass(c)]):  # Config, then its extension
        comments.update(schema_comments(cls))
    return comments


def leaves(node: dict, prefix: str = "") -> list[tuple[str, str]]:
    """``(dotted key, value as written)`` of every leaf of a plain config tree (an empty dict is a leaf)."""
    out = []
    for key, value in node.items():
        if isinstance(value, dict) and value:
            out += leaves(value, f"{prefix}{key}.")
        else:
            out.append((f"{prefix}{key}", value if isinstance(value, str) else json.dumps(value)))
    return out


def config_help(usage: str, config_name: str = TRAINING) -> str:
    """The help text: usage, the groups and their options, and every key of the default config ``config_name``
    (training's, or a sweep's), one line each."""
    cfg = config.compose_config([], config_name=config_name)
    comments = all_comments(config_name)
    chosen = default_choices()
    lines = [f"usage: {usage}", "", "groups (GROUP=OPTION; the default in brackets):"]
    for group in config.GROUPS:
        lines.append(f"  {group:<12} {' | '.join(config.group_choices(group))}  [{chosen[group]}]")
    lines.append(f"  {'+experiment':<12} {' | '.join(config.group_choices('experiment'))}  (a sweep's settings)")
    lines += ["", "keys (KEY=VALUE; the default config's values):"]
    plain = OmegaConf.to_container(cfg, resolve=False)  # interpolations as written: run_dir, backend
    for key, value in leaves({k: v for k, v in plain.items() if k != "hydra"}):
        shown = value if len(value) <= 24 else value[:21] + "..."
        lines.append(f"  {key:<34} {shown:<25} {describe(key, comments)}".rstrip())
    lines += ["", "--cfg job prints the whole composed config; -m KEY=A,B sweeps (python -m algos.bench.sweep to skip,"]
    lines += ["resume and evaluate); a group option's other keys: algos/conf/<group>/<option>.yaml"]
    return "\n".join(lines)


def exit_with_help(argv: list[str], usage: str, config_name: str = TRAINING) -> None:
    """Print :func:`config_help` of ``config_name`` and exit when ``argv`` asks for help (``-h``, ``--help``)."""
    if any(a in ("-h", "--help") for a in argv):
        print(config_help(usage, config_name))
        sys.exit(0)
