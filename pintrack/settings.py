"""Tracker options set by name from text: ``NAME=VALUE`` as the command line's ``--set`` gives them."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any

import numpy as np

from pintrack.errors import NameNotFoundError, OptionError
from pintrack.options import TrackerOptions

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


def _value(name: str, text: str, default: Any) -> Any:
    """``text`` read as the type of the option's default (bool, int, float, str, or a tuple of one of them)."""
    if isinstance(default, tuple):
        kind = type(default[0]) if default else str
        items = [t.strip() for t in text.split(",") if t.strip()] if text.strip() else []
        value = tuple(_value(name, t, kind()) for t in items)
        if default and len(value) != len(default) and kind is not str:
            raise OptionError(f"tracker option {name}={text!r} needs {len(default)} comma-separated values, "
                              f"e.g. {name}={','.join(str(v) for v in default)}")
        return value
    if isinstance(default, bool):
        if text.strip().lower() in _TRUE:
            return True
        if text.strip().lower() in _FALSE:
            return False
        raise OptionError(f"tracker option {name}={text!r} must be true or false")
    try:
        value = type(default)(text)
    except ValueError:
        what = "a whole number" if isinstance(default, int) else "a number"
        raise OptionError(f"tracker option {name}={text!r} must be {what}, e.g. {name}={default!r}") from None
    if isinstance(value, float) and not np.isfinite(value):
        raise OptionError(f"tracker option {name}={text!r} must be finite")
    return value


def parse_settings(specs: Iterable[str]) -> dict[str, Any]:
    """Typed :class:`TrackerOptions` fields from ``NAME=VALUE`` strings (a later one wins).

    Values are read as the field's type: ``true`` / ``false`` for flags, numbers, and comma-separated lists
    for tuples (``gain_range=0.5,2``, ``restarts=velocity,flow``, ``restarts=`` for none). Whether a value is
    in range is the tracker's to check when it is built (an :class:`~pintrack.errors.InitError`).

    Raises:
        NameNotFoundError: no option has that name.
        OptionError: a spec without ``=``, or a value that cannot be read as the option's type.
    """
    defaults = TrackerOptions()
    names = sorted(f.name for f in dataclasses.fields(TrackerOptions))
    out: dict[str, Any] = {}
    for spec in specs:
        name, sep, text = spec.partition("=")
        name = name.strip()
        if not sep:
            raise OptionError(f"tracker option {spec!r} must be NAME=VALUE, e.g. recall=true")
        if name not in names:
            raise NameNotFoundError("tracker option", name, names)
        out[name] = _value(name, text, getattr(defaults, name))
    return out

