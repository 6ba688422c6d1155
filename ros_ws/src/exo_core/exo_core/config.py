"""Configuration as data: frozen dataclasses built from mappings (YAML, ROS parameters, flags).

``config_from_mapping`` converts each value to its field's type by one set of rules
(``convert_value``) and refuses unknown keys by name; each dataclass validates the rest in its
``__post_init__``. ``bounded`` marks a field's range, which the ROS parameter descriptors show.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Collection, Mapping
from dataclasses import field, fields
from typing import get_type_hints

from exo_core.errors import ParameterError

# Upper bounds of the parameters that size memory or work per step: a value past them is a
# typo or an attack (``nodes:=100000000`` asked for gigabytes), never a study of the papers
# (50-100 nodes, 10 cycles, 5 substeps). Each is the field's range, so ros2 param shows it.
MAX_NODES = 10_000
"""Linearization nodes per phase or per cycle (the papers: 50 and 100)."""
MAX_PHASES = 10_000
"""Phases (gait cycles) of a reference (the papers: 1 to 30)."""
MAX_SUBSTEPS = 1_000
"""Integrator steps per control period (the models' defaults: 1 and 5)."""
MAX_STEPS = 5_000_000
"""Control steps of one run, and of a law's reference table: 83 min at 1 kHz, 250 s at
prosthesis3's 20 kHz (the papers' runs: 0.4 s to 60 s). A headless run keeps every step's row
(about 0.6 kB for walker9), so this also bounds its memory near 3 GB."""
STATE_LIMIT = 1e4
"""Largest magnitude of a usable joint position (rad, or m for walker9's base) or velocity
(rad/s, m/s). No model here comes within two orders of magnitude of it while it walks; past it
a state is a diverged integration or garbage, which the controllers refuse and the plant stops
at (``exo_plant.plant_core``)."""
INT64 = (-(2**63), 2**63 - 1)
"""The range of a ROS integer parameter, and so of every integer of a configuration."""

RATE_RANGE = (1e-3, 1e3)
"""A pace, as a multiple of wall-clock speed (0 aside: as fast as possible). Below 1e-3 one
simulated second takes over a quarter of an hour; above 1e3 a 1 ms step is due every 1 us,
which no graph keeps: both are typos (``--rate 1e-9`` would take 12 days a step)."""


def check_rate(key: str, rate: float) -> None:
    """``rate`` must be 0 (as fast as possible) or within ``RATE_RANGE``."""
    if not (rate == 0.0 or RATE_RANGE[0] <= rate <= RATE_RANGE[1]):  # NaN is neither
        raise ParameterError(
            key,
            rate,
            f"must be 0 (as fast as possible) or within [{RATE_RANGE[0]:g}, {RATE_RANGE[1]:g}]",
        )


RANGE = "range"
"""Field metadata key of a config field's inclusive ``(low, high)`` bounds (see ``bounded``)."""


def bounded[T](default: T, low: float = -math.inf, high: float = math.inf) -> T:
    """A config field of ``default`` whose valid values lie within ``[low, high]``.

    The bounds are what a ROS parameter's range can say (inclusive); the dataclass's
    ``__post_init__`` states the exact rule (``> 0`` is the range ``[0, inf]`` there).
    """
    return field(default=default, metadata={RANGE: (low, high)})


def shown(text: str, limit: int = 64) -> str:
    """``text`` as a refusal shows it: at most ``limit`` characters and how long it was.

    A hostile value may be a megabyte; a log line or a diagnostic must stay one line.
    """
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


def nearest(name: str, known: Collection[str]) -> str:
    """`` (did you mean 'x'?)`` for the known name closest to a mistyped ``name``, else ``""``."""
    close = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown_key(key: str, value: object, known: Collection[str], what: str) -> ParameterError:
    """The refusal of a key no one takes: the known keys, and the nearest one."""
    return ParameterError(
        key,
        value,
        f"unknown {what}{nearest(key, known)}; known: {', '.join(sorted(known))}",
    )


def config_from_mapping[T](cls: type[T], values: Mapping[str, object], what: str) -> T:
    """Build the frozen dataclass ``cls`` from a mapping.

    Each value is converted to the field's type (taken from its default) and unknown keys are
    refused by name; the dataclass validates the rest, then every ``bounded`` field is checked
    against its range (``check_ranges``: an upper bound such as a number of nodes, which the
    dataclass's own rules may leave open).
    """
    defaults = cls()
    known = [f.name for f in fields(cls)]  # type: ignore[arg-type]
    hints = get_type_hints(cls)
    kwargs: dict[str, object] = {}
    for key, value in values.items():
        if key not in known:
            raise unknown_key(key, value, known, f"{what} parameter")
        if hints[key] == STRINGS:
            kwargs[key] = convert_strings(key, value)
            continue
        kwargs[key] = convert_value(key, value, type(getattr(defaults, key)))
    config = cls(**kwargs)
    check_ranges(config)
    return config


def range_rule(low: float, high: float) -> str:
    """The rule of an inclusive range, as a refusal states it."""
    if high == math.inf:
        return f"must be >= {low:g}"
    if low == -math.inf:
        return f"must be <= {high:g}"
    return f"must be within [{low:g}, {high:g}]"


def check_ranges(config: object) -> None:
    """Refuse a ``bounded`` field of the dataclass ``config`` outside its range (NaN too)."""
    for f in fields(config):  # type: ignore[arg-type]
        bounds = f.metadata.get(RANGE)
        if bounds is None:
            continue
        value = getattr(config, f.name)
        low, high = bounds
        if not low <= value <= high:
            raise ParameterError(f.name, value, range_rule(low, high))


TAPS_SUFFIX = "_taps"
"""A node that takes its messages through a helper node names it ``<its name>_taps`` (the
recorder, ``exo_bag.nodes.recorder_node``); the plant counts that node's endpoints as its owner's
(``exo_plant.connection``)."""

MATCHED_KEY_PREFIX = "matched "
"""Such a node reports, on ``<its name>/status`` (a ``diagnostic_msgs/DiagnosticArray``), how many
publishers its helper has matched on each topic, key ``matched TOPIC``: the plant cannot see
matches between two other nodes (a controller's ``/joint_commands`` and the recorder's taps), and
waits for this report before step 0 (``exo_plant.connection``)."""

STRINGS = tuple[str, ...]
"""The annotation of a field that is a list of strings (a ROS string array)."""


def convert_strings(key: str, value: object) -> tuple[str, ...]:
    """A list of strings as a field's tuple, or a ``ParameterError`` naming the key."""
    if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise ParameterError(key, value, "must be a list of strings")


def convert_value(key: str, value: object, kind: type) -> object:
    """Convert a parameter to the field's type, or fail naming it (the nodes apply it too).

    Numbers are taken as numbers only (an integer where a float is expected is accepted, a
    string or a bool is not, but for ``inf``, which YAML reads as a string), strings as
    strings, lists as lists of numbers.
    """
    if kind is tuple:
        if isinstance(value, (list, tuple)) and all(_is_number(v) for v in value):
            try:
                return tuple(float(v) for v in value)
            except OverflowError:
                raise ParameterError(key, value, "must be numbers within +-1.8e308") from None
        raise ParameterError(key, value, "must be a list of numbers")
    if kind is bool:
        if isinstance(value, bool):
            return value
        raise ParameterError(key, value, "must be true or false")
    if kind is int:
        if isinstance(value, float) and value.is_integer():  # inf and NaN are not
            value = int(value)
        if not _is_number(value) or isinstance(value, float):
            raise ParameterError(key, value, "must be an integer")
        if not INT64[0] <= value <= INT64[1]:  # type: ignore[operator]
            raise ParameterError(key, value, f"must be an integer within [{INT64[0]}, {INT64[1]}]")
        return value
    if kind is float:
        if _is_number(value):
            try:
                return float(value)  # type: ignore[arg-type]
            except OverflowError:  # an integer past the doubles' range
                raise ParameterError(key, value, "must be a number within +-1.8e308") from None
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
