"""The run's configuration, one concept per module:

- :mod:`~algos.config.schema` - the keys and their types (the values live in ``algos/conf``);
- :mod:`~algos.config.compose` - Hydra composition of a command line's overrides;
- :mod:`~algos.config.validate` - names, ranges and the graph, checked before a run;
- :mod:`~algos.config.checkpoint` - a checkpoint's config, rebuilt without running code it names;
- :mod:`~algos.config.cli` - the ``key=value`` command lines of evaluation and execution;
- :mod:`~algos.config.names` - run folders and labels; :mod:`~algos.config.errors` - one-line errors.

The names other modules use are imported here.
"""

from algos.config.checkpoint import checkpoint_config, upgrade
from algos.config.cli import parse_cli
from algos.config.compose import (
    check_overrides,
    compose_config,
    fixed_overrides,
    group_choices,
    register_schema,
)
from algos.config.errors import ConfigError, as_config_error, exit_on_config_error
from algos.config.names import inside, label_of, policy_label, safe_name
from algos.config.schema import CONF_DIR, EVAL_MODES, GROUPS, Config, EvalConfig, field_type
from algos.config.validate import build_graph, check_boolean, check_eval, check_seed, validate

__all__ = [
    "CONF_DIR",
    "EVAL_MODES",
    "GROUPS",
    "Config",
    "ConfigError",
    "EvalConfig",
    "as_config_error",
    "build_graph",
    "check_boolean",
    "check_eval",
    "check_overrides",
    "check_seed",
    "checkpoint_config",
    "compose_config",
    "exit_on_config_error",
    "field_type",
    "fixed_overrides",
    "group_choices",
    "inside",
    "label_of",
    "parse_cli",
    "policy_label",
    "register_schema",
    "safe_name",
    "upgrade",
    "validate",
]
