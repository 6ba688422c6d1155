"""Configuration as data: frozen dataclasses built from mappings (YAML, ROS parameters, flags).

``config_from_mapping`` converts each value to its field's type by one set of rules
(``convert_value``) and refuses unknown keys by name; each dataclass validates the rest in its
``__post_init__``. ``bounded`` marks a field's range, which the ROS parameter descriptors show.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import field, fields

from exo_core.errors import ParameterError

RANGE = "range"
"""Field metadata key of a config field's inclusive ``(low, high)`` bounds (see ``bounded``)."""


def bounded[T](default: T, low: float = -math.inf, high: float = math.inf) -> T:
    """A config field of ``default`` whose valid values lie within ``[low, high]``.

    The bounds are what a ROS parameter's range can say (inclusive); the dataclass's
    ``__post_init__`` states the exact rule (``> 0`` is the range ``[0, inf]`` there).
    """
    return field(default=default, metadata={RANGE: (low, high)})


def config_from_mapping[T](cls: type[T], values: Mapping[str, object], what: str) -> T:
    """Build the frozen dataclass ``cls`` from a mapping.

    Each value is converted to the field's type (taken from its default) and unknown keys are
    refused by name; the dataclass validates the rest.
    """
    defaults = cls()
    known = [f.name for f in fields(cls)]  # type: ignore[arg-type]
    kwargs: dict[str, object] = {}
    for key, value in values.items():
        if key not in known:
            raise ParameterError(
                key, value, f"unknown {what} parameter; known: {', '.join(sorted(known))}"
            )
        kwargs[key] = convert_value(key, value, type(getattr(defaults, key)))
    return cls(**kwargs)


def convert_value(key: str, value: object, kind: type) -> object:
    """Convert a parameter to the field's type, or fail naming it (the nodes apply it too).

    Numbers are taken as numbers only (an integer where a float is expected is accepted, a
    string or a bool is not, but for ``inf``, which YAML reads as a string), strings as
    strings, lists as lists of numbers.
    """
    if kind is tuple:
        if isinstance(value, (list, tuple)) and all(_is_number(v) for v in value):
            return tuple(float(v) for v in value)
        raise ParameterError(key, value, "must be a list of numbers")
    if kind is bool:
        if isinstance(value, bool):
            return value
        raise ParameterError(key, value, "must be true or false")
    if kind is int:
        if _is_number(value) and float(value).is_integer():  # type: ignore[arg-type]
            return int(value)  # type: ignore[call-overload]
        raise ParameterError(key, value, "must be an integer")
    if kind is float:
        if _is_number(value):
            return float(value)  # type: ignore[arg-type]
        if isinstance(value, str) and value.strip().lower().lstrip("+-.") == "inf":
            return -math.inf if value.strip().startswith("-") else math.inf  # YAML's plain inf
        raise ParameterError(key, value, "must be a number")
    if kind is str:
        if isinstance(value, str):
            return value
        raise ParameterError(key, value, "must be a string")
    raise TypeError(f"{key}: no conversion to {kind.__name__}")


def _is_number(value: object) -> bool:
    """An int or a float, not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)
