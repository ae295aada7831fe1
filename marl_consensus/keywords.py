"""Keyword arguments checked against their declared types: a bool where a bool is meant, a finite number where
a number is meant, text where text is meant - never a truthy string taken for ``True``, ``True`` taken for 1,
or ``"2"`` taken for 2.

The types come from the callable's annotations (:func:`check_keywords`) or, for a task's own keywords, from
its defaults (:func:`check_like_defaults`). Only plain types are checked (``bool``, ``int``, ``float``,
``str``, and unions of them with ``None``); anything else (``Sequence[int]``, an adjacency matrix) is the
callee's to check.
"""

from __future__ import annotations

import math
import numbers
import types
import typing

import numpy as np

PLAIN = (bool, int, float, str)


def fits(value, kind: type) -> bool:
    """Whether ``value`` is of the plain type ``kind`` (numpy scalars included; a float may be an int, as in
    the numeric tower, but no number is a bool, no non-integer an int, and no NaN or infinity a float)."""
    if kind is bool:
        return isinstance(value, (bool, np.bool_))
    if kind is str:
        return isinstance(value, str)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return False
    if kind is int:
        return isinstance(value, numbers.Integral)
    return math.isfinite(value)


def describe(kinds: tuple[type, ...], none_ok: bool) -> str:
    names = {bool: "true or false", int: "an integer", float: "a finite number", str: "text"}
    return " or ".join([names[k] for k in kinds] + (["None"] if none_ok else []))


def plain_kinds(hint) -> tuple[tuple[type, ...], bool] | None:
    """``(types, None allowed)`` of an annotation made of plain types, else None (not checked here)."""
    union = isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union
    args = typing.get_args(hint) if union else (hint,)
    kinds = tuple(a for a in args if a is not type(None))
    if not kinds or not all(k in PLAIN for k in kinds):
        return None
    return kinds, type(None) in args


def refuse(owner: str, name: str, value, expected: str) -> None:
    text = " ".join(repr(value).split())
    raise ValueError(f"{owner}: {name} must be {expected}, got {text if len(text) <= 60 else text[:57] + '...'}")


def check_keywords(fn, given: dict, owner: str) -> None:
    """Refuse (``ValueError``, one line) a keyword of ``given`` whose value does not fit the annotation of ``fn``
    (a function, or a class: its ``__init__``)."""
    hints = typing.get_type_hints(fn.__init__ if isinstance(fn, type) else fn)
    for name, value in given.items():
        found = plain_kinds(hints[name]) if name in hints else None
        if found is None:
            continue
        kinds, none_ok = found
        if value is None and none_ok:
            continue
        if not any(fits(value, k) for k in kinds):
            refuse(owner, name, value, describe(kinds, none_ok))


def check_like_defaults(defaults: dict, given: dict, owner: str) -> None:
    """Refuse a keyword of ``given`` whose value is not of its default's plain type (a float default takes any
    finite number, an int default an integer); keywords whose default is no plain type are not checked."""
    for name, value in given.items():
        kind = next((k for k in PLAIN if type(defaults.get(name)) is k), None)
        if kind is not None and not fits(value, kind):
            refuse(owner, name, value, describe((kind,), False))
