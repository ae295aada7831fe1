"""The ``key=value`` command lines of ``algos.evaluate`` and ``algos.execute`` (training's is Hydra's): a dataclass
of arguments over the defaults of a YAML file of ``algos/conf``."""

from __future__ import annotations

import dataclasses
import sys

from omegaconf import OmegaConf

from algos.config.errors import ConfigError
from algos.config.schema import CONF_DIR
from algos.config.validate import check_boolean


def parse_cli(schema, argv: list[str], usage: str, defaults: str | None = None):
    """``key=value`` arguments merged into the dataclass ``schema`` over the values of the YAML file
    ``defaults`` (a path under ``algos/conf``, e.g. ``eval/default.yaml``), if given; ``--help`` prints the
    keys and their defaults. Returns an instance. Bad keys or values raise a one-line :class:`ConfigError`."""
    base = defaults_of(schema, defaults)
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
    except Exception as err:  # OmegaConf's errors span several lines
        raise ConfigError(str(err).splitlines()[0]) from None
    return merged(schema, base, given, f"usage: {usage}")


def arguments(schema, defaults: str | None = None, **given):
    """The Python API of such a command line: keyword arguments ``given`` over the values of ``defaults``."""
    return merged(schema, defaults_of(schema, defaults), OmegaConf.create(given), schema.__name__)


def defaults_of(schema, defaults: str | None):
    """``schema``'s keys with the values of the YAML file ``defaults`` (``MISSING`` where it has none)."""
    return OmegaConf.merge(OmegaConf.structured(schema), OmegaConf.load(CONF_DIR / defaults) if defaults else {})


def merged(schema, base, given, usage: str):
    """``given`` over ``base`` as an instance of ``schema``; a bool that is not true/false, a bad value or a missing
    argument is a one-line :class:`ConfigError`."""
    for f in dataclasses.fields(schema):
        if f.type == "bool" and f.name in given:
            check_boolean(f.name, given[f.name])
    try:
        args = OmegaConf.merge(base, given)
    except Exception as err:  # OmegaConf's validation errors span several lines
        raise ConfigError(str(err).splitlines()[0]) from None
    missing = [f.name for f in dataclasses.fields(schema) if OmegaConf.is_missing(args, f.name)]
    if missing:
        raise ConfigError(f"{usage} (missing {', '.join(missing)})")
    return schema(**OmegaConf.to_container(args))
