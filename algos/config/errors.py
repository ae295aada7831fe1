"""How a bad configuration is reported: one :class:`ConfigError` line, printed as ``error: ...`` with exit status 2."""

from __future__ import annotations

import contextlib
import sys


class ConfigError(ValueError):
    """A bad configuration value; the message is one line."""


@contextlib.contextmanager
def as_config_error():
    """Turn a ``ValueError`` raised while building envs or models into a :class:`ConfigError`."""
    try:
        yield
    except ConfigError:
        raise
    except ValueError as err:
        raise ConfigError(str(err).splitlines()[0]) from None


def exit_on_config_error(fn):
    """Run ``fn()``; print a :class:`ConfigError` as one ``error:`` line and exit with status 2."""
    try:
        return fn()
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
