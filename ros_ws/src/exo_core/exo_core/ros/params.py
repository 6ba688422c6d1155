"""Configuration as ROS parameters that ``ros2 param`` can get, describe, dump and set.

Every parameter is declared statically typed (``describe`` shows its real type) with its real
default (``get`` and ``dump`` show it) and a descriptor of its own: the description (from the
docstring that documents it, so the text lives in one place), ``read_only`` unless it is live,
and the range of a bounded number (``exo_core.config.bounded``). Values are checked here,
at the boundary, and a bad one is a ``ParameterError`` naming the parameter and the rule.

Types: a value is converted by the rules of ``config_from_mapping`` (``coerce``), from an
override at start-up (``-p command_timeout_s:=2``, a params file, ``parameter_overrides``) and
from ``ros2 param set`` of a live parameter (``follow_config``): an integer where a double is
declared is taken as that double, integers for a double array likewise, and a string for a
double is refused naming the parameter and the type.

Empty arrays: rcl's YAML parser reads ``Q: []`` (in a params file, or ``-p Q:=[]``) as a
parameter without a value, and rclpy types a Python ``[]`` as a byte array; both mean "not
given" here, that is the default. Every array field defaults to empty, so the ``Q: []`` that
``ros2 param dump`` writes for an empty double array loads back as the same empty double array.
"""

from __future__ import annotations

import array
import inspect
import math
import re
from collections.abc import Callable, Collection, Iterator, Mapping, Sequence
from dataclasses import MISSING, fields
from typing import Any, get_args, get_origin, get_type_hints

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from exo_core import yaml_text
from exo_core.config import (
    INT64,
    RANGE,
    config_from_mapping,
    convert_value,
    range_rule,
    unknown_key,
)
from exo_core.errors import ExoError, ParameterError

Kind = Parameter.Type
_SCALAR_KINDS: Mapping[type, Kind] = {
    bool: Kind.BOOL,
    int: Kind.INTEGER,
    float: Kind.DOUBLE,
    str: Kind.STRING,
}
_ARRAY_KINDS: Mapping[type, Kind] = {float: Kind.DOUBLE_ARRAY, str: Kind.STRING_ARRAY}
_FIELD_TYPES: Mapping[Kind, type] = {
    **{kind: python for python, kind in _SCALAR_KINDS.items()},
    Kind.DOUBLE_ARRAY: tuple,
}
# A docstring entry: "name: text", "name (type): text" or "a, b: text".
_ENTRY = re.compile(r"(?P<names>\w+(?:, \w+)*)(?: \([^)]*\))?: (?P<text>.*)")


def parameter_kind(annotation: object) -> Parameter.Type:
    """The ROS parameter type of a config field's annotation (``tuple[float, ...]``: doubles)."""
    if isinstance(annotation, type) and annotation in _SCALAR_KINDS:
        return _SCALAR_KINDS[annotation]
    args = get_args(annotation)
    if get_origin(annotation) is tuple and args[1:] == (Ellipsis,) and args[0] in _ARRAY_KINDS:
        return _ARRAY_KINDS[args[0]]
    raise TypeError(f"no ROS parameter type for a field of type {annotation!r}")


def docstring_entries(doc: str | None, section: str) -> dict[str, str]:
    """The entries of a Google-style docstring section (``Attributes``, ``Parameters``).

    ``name: text`` or ``name (type): text``, continued on more indented lines; an entry
    ``a, b: text`` documents both. The text comes back on one line, without RST double
    backquotes and without the ``(type)``, which the parameter's type says.
    """
    lines = inspect.cleandoc(doc or "").splitlines()
    entries: dict[str, str] = {}
    try:
        start = lines.index(f"{section}:") + 1
    except ValueError:
        return entries
    names: list[str] = []
    indent = None
    for line in lines[start:]:
        if not line.strip():
            continue
        depth = len(line) - len(line.lstrip())
        if depth == 0:
            break  # the next section
        if indent is None:
            indent = depth
        match = _ENTRY.fullmatch(line.strip()) if depth == indent else None
        if match is not None:
            names = match["names"].split(", ")
            entries.update(dict.fromkeys(names, match["text"]))
        elif names:
            entries.update((n, f"{entries[n]} {line.strip()}") for n in names)
    return {n: text.replace("``", "") for n, text in entries.items()}


def coerce(name: str, kind: Parameter.Type, value: object) -> object:
    """``value`` as a value of the parameter type ``kind``, or a ``ParameterError`` naming both.

    The rules are ``config_from_mapping``'s (``exo_core.config.convert_value``), so a node
    takes what a scenario file takes: an integer for a double, an integral number for an
    integer, YAML's plain ``inf`` for a double, a list of numbers (empty: of any type) for a
    double array; and a list of strings for a string array.
    """
    if isinstance(value, array.array):  # arrays of a parameter message
        value = value.tolist()
    if kind == Kind.STRING_ARRAY:
        if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
            return list(value)
        raise ParameterError(name, value, "must be a list of strings")
    converted = convert_value(name, value, _FIELD_TYPES[kind])
    return list(converted) if kind == Kind.DOUBLE_ARRAY else converted  # type: ignore[call-overload]


def declare_typed(
    node: Node,
    name: str,
    kind: Parameter.Type,
    default: object,
    description: str,
    *,
    read_only: bool = True,
    bounds: tuple[float, float] | None = None,
) -> Any:
    """Declare ``name`` statically typed ``kind``, of ``default`` unless overridden; its value.

    The override is read through a dynamically typed declaration, converted (``coerce``) and
    checked against ``bounds``; then the parameter gets its own descriptor and the value, so
    that an integer override of a double and an empty array both end up as typed values.

    Raises:
        ParameterError: The override has the wrong type or is out of bounds.
    """
    value = _given(node, name, kind, default)
    if bounds is not None and not _within(value, bounds):
        raise ParameterError(name, value, range_rule(*bounds))
    _describe(node, name, kind, value, description, read_only, bounds)
    return value


def _given(node: Node, name: str, kind: Parameter.Type, default: object) -> Any:
    """The value given for ``name`` (declared dynamically typed first), as a ``kind``."""
    given = node.declare_parameter(name, None, ParameterDescriptor(dynamic_typing=True)).value
    return coerce(name, kind, default if given is None else given)


def _within(value: object, bounds: tuple[float, float]) -> bool:
    low, high = bounds
    return bool(low <= value <= high)  # type: ignore[operator]  # NaN is not


def _describe(
    node: Node,
    name: str,
    kind: Parameter.Type,
    value: object,
    description: str,
    read_only: bool,
    bounds: tuple[float, float] | None,
) -> None:
    """Give the declared ``name`` its static type, its descriptor (with range) and ``value``."""
    descriptor = ParameterDescriptor(
        name=name, type=kind.value, description=description, read_only=read_only
    )
    if bounds is not None:
        low, high = bounds
        if kind == Kind.DOUBLE:
            descriptor.floating_point_range = [FloatingPointRange(from_value=low, to_value=high)]
        elif kind == Kind.INTEGER:
            first = INT64[0] if low == -math.inf else int(low)
            last = INT64[1] if high == math.inf else int(high)
            descriptor.integer_range = [IntegerRange(from_value=first, to_value=last, step=1)]
    node.set_descriptor(name, descriptor, Parameter(name, kind, value).get_parameter_value())


def declare_fields(
    node: Node,
    cls: Any,
    skip: Collection[str] = (),
    defaults: Mapping[str, object] | None = None,
    live: Collection[str] = (),
) -> dict[str, object]:
    """Declare every field of the config dataclass ``cls`` as a parameter; their values.

    Fields are declared in dataclass order, each described by its entry in the class
    docstring's ``Attributes``, read-only unless named in ``live`` (see ``follow_config``),
    with the range of its ``bounded`` metadata. ``defaults`` replaces the dataclass's defaults
    of the fields it has; it is looked up field by field in that order, so a mapping may work
    a default out from parameters declared before it (``model`` comes first).

    A value outside its field's range is refused with the dataclass's own rule where it has
    one (``control_period_s`` "must be > 0", not the range's ">= 0"), else the range's.
    """
    hints = get_type_hints(cls)
    docs = docstring_entries(cls.__doc__, "Attributes")
    values: dict[str, object] = {}
    for f in fields(cls):
        if f.name in skip:
            continue
        default = MISSING if defaults is None else defaults.get(f.name, MISSING)  # looked up once
        if default is MISSING:
            default = f.default if f.default_factory is MISSING else f.default_factory()
        kind = parameter_kind(hints[f.name])
        value = values[f.name] = _given(node, f.name, kind, default)
        bounds = f.metadata.get(RANGE)
        if bounds is not None and not _within(value, bounds):
            raise _refusal(cls, values, f.name, bounds)
        # Described at once: a default looked up later may read this value (``model``).
        _describe(node, f.name, kind, value, docs.get(f.name, ""), f.name not in live, bounds)
    return values


def _refusal(
    cls: Any, values: Mapping[str, object], name: str, bounds: tuple[float, float]
) -> ParameterError:
    """The refusal of ``values[name]`` out of ``bounds``: the dataclass's rule, else the range's."""
    try:
        config_from_mapping(cls, values, cls.__name__)
    except ParameterError as err:
        if err.name == name:
            return err
    except ExoError:
        pass
    return ParameterError(name, values[name], range_rule(*bounds))


def declare_config(
    node: Node,
    cls: Any,
    skip: Collection[str] = (),
    defaults: Mapping[str, object] | None = None,
    live: Collection[str] = (),
) -> Any:
    """Declare the fields of ``cls`` (``declare_fields``) and build it from their values.

    Returns:
        ``cls.from_mapping`` of the values, which validates them (``ParameterError``).
    """
    return cls.from_mapping(declare_fields(node, cls, skip, defaults, live))


def follow_config[C](node: Node, current: Callable[[], C], apply: Callable[[C], None]) -> None:
    """Let ``ros2 param set`` change the live fields of the config ``current()`` during a run.

    Call it once per node, once its parameters are declared. Before a set, an integer for a
    double parameter becomes a double (so ``ros2 param set /plant command_timeout_s 3``
    works). On set, changes to the config's fields are validated by building the config with
    them, and refused with the rule they break as the reason. After a set, ``apply`` gets the
    new config. rclpy itself refuses read-only parameters ("Trying to set a read-only
    parameter: NAME.") and other types ("Wrong parameter type, expected ...").
    """

    def widen(parameters: list[Parameter]) -> list[Parameter]:
        return [_widened(node, p) for p in parameters]

    def rebuilt(parameters: Sequence[Parameter]) -> C | None:
        config = current()
        values = {f.name: getattr(config, f.name) for f in fields(config)}  # type: ignore[arg-type]
        changes = {p.name: p.value for p in parameters if p.name in values}
        if not changes:
            return None
        return type(config).from_mapping({**values, **changes})  # type: ignore[attr-defined, no-any-return]

    def validate(parameters: list[Parameter]) -> SetParametersResult:
        try:
            rebuilt(parameters)
        except ExoError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def after(parameters: list[Parameter]) -> None:
        config = rebuilt(parameters)
        if config is not None:
            apply(config)

    node.add_pre_set_parameters_callback(widen)
    node.add_on_set_parameters_callback(validate)
    node.add_post_set_parameters_callback(after)


def _widened(node: Node, parameter: Parameter) -> Parameter:
    """``parameter`` converted to its declared type where ``coerce`` may, else unchanged."""
    if not node.has_parameter(parameter.name):
        return parameter
    descriptor = node.describe_parameter(parameter.name)
    if descriptor.dynamic_typing:
        return parameter
    kind = Kind(descriptor.type)
    try:
        return Parameter(parameter.name, kind, coerce(parameter.name, kind, parameter.value))
    except ParameterError:
        return parameter  # rclpy refuses it, naming both types


def ros_arguments(argv: Sequence[str]) -> list[tuple[str, str]]:
    """``(flag, value)`` for each flag with a value inside ``--ros-args`` ... ``--``."""
    pairs: list[tuple[str, str]] = []
    ros = False
    tokens = list(argv)
    for i, token in enumerate(tokens):
        if token == "--ros-args":
            ros = True
        elif token == "--":
            ros = False
        elif ros and i + 1 < len(tokens):
            pairs.append((token, tokens[i + 1]))
    return pairs


def params_file_refusal(argv: Sequence[str]) -> str | None:
    """Why a ``--params-file`` of ``argv`` cannot be read (None: each can), before rcl tries.

    rcl refuses a missing or malformed file in ``rclpy.init`` with a log line of its own
    ("Failed to parse global arguments") and then the error: two lines. This check names the
    file and what is wrong with it in one, for what it can see: a file that is missing or
    unreadable, not UTF-8, not YAML (``yaml_text.load``, as the scenario loader reads it), or
    not a mapping of node sections. What only rcl's parser refuses (a list mixing integers
    and doubles) still gets rcl's two lines.
    """
    for flag, path in ros_arguments(argv):
        if flag != "--params-file":
            continue
        try:
            with open(path, encoding="utf-8") as f:
                doc = yaml_text.load(f.read(), path)
        except OSError as exc:
            return f"cannot read --params-file {path}: {exc.strerror or exc}"
        except UnicodeDecodeError as exc:
            return f"cannot read --params-file {path}: not UTF-8 text (byte {exc.start})"
        except ExoError as exc:  # its message names the file and the line
            return f"cannot read --params-file {exc}"
        if not isinstance(doc, dict):
            return f"cannot read --params-file {path}: it must map node names to their sections"
    return None


def _settings(node: Node, argv: Sequence[str]) -> Iterator[tuple[str, str, object]]:
    """Each setting the command line makes for ``node``, in order: ``(source, name, value)``.

    ``source``: ``"own"`` for a ``--params-file`` section named after the node (with or
    without its namespace), ``"all"`` for its ``/**`` section, ``"-p"`` for an override
    (``value``: its text, which rcl reads as YAML).
    """
    names = {node.get_name(), node.get_fully_qualified_name(), f"/{node.get_name()}"}
    for token, value in ros_arguments(argv):
        if token == "--params-file":
            try:
                doc = yaml_text.load(open(value, encoding="utf-8").read(), value)  # noqa: SIM115
            except (OSError, UnicodeDecodeError, ExoError):
                continue  # rcl has refused it already, naming the file
            for section, body in (doc or {}).items() if isinstance(doc, dict) else ():
                params = body.get("ros__parameters") if isinstance(body, dict) else None
                if isinstance(params, dict) and (section in names or section == "/**"):
                    source = "all" if section == "/**" else "own"
                    for name, given in params.items():
                        yield source, name, given
        elif token in ("-p", "--param") and ":=" in value:
            target, _, text = value.partition(":=")
            prefix, _, name = target.rpartition(":")
            if not prefix or prefix in names:
                yield "-p", name, text


def given_parameters(node: Node, argv: Sequence[str]) -> dict[str, object]:
    """The parameters the command line gives ``node`` by its name.

    Its own sections of every ``--params-file`` (named after the node, with or without its
    namespace) and its ``-p`` overrides; ``/**`` is left out, since it holds keys for every
    node of a scenario.
    """
    return _by_name(list(_settings(node, argv)))


def _by_name(settings: Sequence[tuple[str, str, object]]) -> dict[str, object]:
    return {name: value for source, name, value in settings if source != "all"}


def refuse_given_parameters(node: Node, argv: Sequence[str]) -> None:
    """``refuse_unknown_parameters`` and ``refuse_dropped_overrides``, the command line read once.

    Raises:
        ParameterError: What either check refuses, the unknown parameter first.
    """
    settings = list(_settings(node, argv))
    _refuse_unknown(node, settings)
    _refuse_dropped(node, settings)


def refuse_unknown_parameters(node: Node, argv: Sequence[str]) -> None:
    """A parameter given to ``node`` by name that it does not declare is a typo: refused.

    ROS itself ignores such a parameter silently (the node runs with the default); this says
    which one, the nearest declared name, and the known ones (``ParameterError``).
    """
    _refuse_unknown(node, list(_settings(node, argv)))


def _refuse_unknown(node: Node, settings: Sequence[tuple[str, str, object]]) -> None:
    declared = set(node.list_parameters([], 0).names)
    for name, value in _by_name(settings).items():
        if name not in declared:
            raise unknown_key(name, value, declared, f"parameter of /{node.get_name()}")


def _last_overrides(settings: Sequence[tuple[str, str, object]]) -> dict[str, tuple[str, bool]]:
    """``(text, set_before)`` of each parameter of ``node`` last set by a ``-p``.

    ``set_before``: an earlier params file (its section for the node, or ``/**``) or ``-p``
    set it too. A params file after the ``-p`` sets it again: then it is not listed.
    """
    last: dict[str, tuple[str, bool]] = {}
    seen: set[str] = set()
    for source, name, value in settings:
        if source == "-p":
            last[name] = (str(value), name in seen)
        else:
            last.pop(name, None)
        seen.add(name)
    return last


def refuse_dropped_overrides(node: Node, argv: Sequence[str]) -> None:
    """A ``-p NAME:=VALUE`` that rcl did not apply is refused, naming why.

    rcl merges the command line in order, a later setting over an earlier one, except that
    when a params file (or a ``-p``) has set the parameter before, a ``-p`` of another YAML
    type keeps the earlier value without a word whenever the earlier type comes first in
    rcl's order bool, integer, double, string, arrays: ``--params-file ssp4_lqr.yaml -p
    duration_s:=soon`` ran the file's 2 s, and so did ``-p duration_s:=2.5`` after a file's
    ``duration_s: 2``. Without the earlier setting the same ``-p`` is applied, or refused by
    the node's typed declaration (``declare_typed``); this refuses it when it was dropped.

    Raises:
        ParameterError: The last ``-p`` of a declared parameter does not convert to its type
            (the type's rule), or rcl kept an earlier value over it.
    """
    _refuse_dropped(node, list(_settings(node, argv)))


def _refuse_dropped(node: Node, settings: Sequence[tuple[str, str, object]]) -> None:
    for name, (text, set_before) in _last_overrides(settings).items():
        if not set_before or not node.has_parameter(name):
            continue  # applied as given (``refuse_unknown_parameters`` names the typos)
        kind = Kind(node.describe_parameter(name).type)
        if kind not in _FIELD_TYPES and kind != Kind.STRING_ARRAY:
            continue  # not a type of ours (dynamically typed, or an integer array)
        try:
            value = yaml_text.load(text, f"-p {name}")
        except ExoError:
            continue  # rcl has refused it already
        wanted = coerce(name, kind, value)
        applied = coerce(name, kind, node.get_parameter(name).value)
        if repr(wanted) != repr(applied):  # repr: a NaN equals a NaN
            raise ParameterError(
                name,
                value,
                f"not applied: rcl kept the {applied!r} set before it, as it does for a -p "
                "of another type (give the parameter once, or in the earlier one's type)",
            )
