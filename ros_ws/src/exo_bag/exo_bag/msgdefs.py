"""Complete ROS 2 message definitions in the ``ros2msg`` form rosbag2 stores in MCAP schemas.

Tools that read a bag without the ROS message packages installed (Foxglove, ``mcap_ros2``,
``rosbags``) build their deserializers from the schema text alone, so the schema must hold the
type's own ``.msg`` text followed by every type it uses, recursively. The layout reproduces what
``ros2 bag record`` (rosbag2 Jazzy) writes: the root ``.msg`` text verbatim, then, for each
dependency in sorted order, depth first and each type once, a newline, a line of 80 ``=``, a line
``MSG: pkg/Type`` and that type's ``.msg`` text verbatim.

The ``.msg`` files are the ones the message packages install under ``share/<pkg>/msg``; they are
found through the ament index when it is configured and under ``sys.prefix/share`` otherwise
(the PyPI wheels of the message packages install there and leave ``AMENT_PREFIX_PATH`` unset).
"""

from __future__ import annotations

import json
import re
import struct
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Final

from exo_core.errors import BagError

SEPARATOR = "=" * 80
"""The delimiter line between definitions in a ``ros2msg`` schema."""

PRIMITIVE_TYPES = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
        "wstring",
    }
)
"""Builtin field types, which have no ``.msg`` file and are never dependencies."""

_TIME_TYPE = "builtin_interfaces/Time"
_MAX_DEPTH = 50  # deeper nesting means a cycle (invalid in ROS) or a corrupt install
_NAME = r"[A-Za-z][A-Za-z0-9_]*"
_TYPE_NAME_RE = re.compile(rf"^({_NAME})/(?:msg/)?({_NAME})$")
_FIELD_TYPE_RE = re.compile(rf"^(?:({_NAME})/(?:msg/)?)?({_NAME})(?:<=\d+)?(\[(?:<=)?\d*\])?$")
_CONSTANT_RE = re.compile(rf"^{_NAME}\s*=")


@dataclass(frozen=True)
class _Field:
    """The part of one field line that dependency resolution needs.

    Attributes:
        type_name: ``pkg/Type`` for message fields, the builtin name for primitive ones.
        is_array: Whether the field is an array or sequence (``T[]``, ``T[3]``, ``T[<=5]``).
        is_constant: Whether the line declares a constant rather than a field.
    """

    type_name: str
    is_array: bool
    is_constant: bool


def normalize_type_name(type_name: str) -> tuple[str, str]:
    """Split a message type name into package and type.

    Both the ROS 2 form (``sensor_msgs/msg/JointState``) and the short form used inside ``.msg``
    files (``sensor_msgs/JointState``) are accepted, because bag schemas use the former while
    dependencies are written in the latter.

    Args:
        type_name: The message type name.

    Returns:
        ``(package, type)``.

    Raises:
        BagError: The name is not a message type name.
    """
    match = _TYPE_NAME_RE.match(type_name)
    if match is None:
        raise BagError(f"{type_name!r} is not a message type name (expected pkg/msg/Type)")
    return match.group(1), match.group(2)


def _share_directory(package: str) -> Path:
    """Find the share directory of ``package``.

    The ament index is authoritative when it is set up (a sourced or colcon-installed
    workspace); without ``AMENT_PREFIX_PATH`` it raises, and the wheels' ``sys.prefix/share``
    is the place the message packages were installed to.
    """
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(package))
    except (ImportError, LookupError, OSError, ValueError):
        return Path(sys.prefix) / "share" / package


def _msg_text(type_name: str) -> str:
    """Read the installed ``.msg`` text of ``pkg/Type`` byte for byte (decoded as UTF-8)."""
    package, name = normalize_type_name(type_name)
    path = _share_directory(package) / "msg" / f"{name}.msg"
    try:
        return path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise BagError(
            f"unknown message type {package}/msg/{name}: no {name}.msg installed for {package}"
        ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BagError(f"cannot read the definition of {package}/msg/{name}: {exc}") from None


def _parse_fields(text: str, package: str, owner: str) -> list[_Field]:
    """Extract the field and constant types of a ``.msg`` text, in declaration order.

    Only the first token of each line is a type; comments (``#`` at the start of the remaining
    text) and blank lines carry none. A constant's value may contain ``#`` or ``=``, which is why
    the line is not split on them before the type is taken.

    Args:
        text: The ``.msg`` text.
        package: The package of the type being parsed, for relative type names.
        owner: ``pkg/Type`` of the text, for error messages.

    Raises:
        BagError: A line is not a field or constant declaration.
    """
    fields: list[_Field] = []
    for number, raw_line in enumerate(text.splitlines(), start=1):
        line = raw_line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split(None, 1)
        match = _FIELD_TYPE_RE.match(parts[0])
        if match is None or len(parts) < 2:
            raise BagError(f"malformed line {number} in the definition of {owner}: {raw_line!r}")
        type_package, base, array = match.group(1), match.group(2), match.group(3)
        if type_package is None and base in PRIMITIVE_TYPES:
            type_name = base
        elif type_package is None:
            # rosidl resolves a bare Header to std_msgs; other bare names are package-relative.
            type_name = "std_msgs/Header" if base == "Header" else f"{package}/{base}"
        else:
            type_name = f"{type_package}/{base}"
        is_constant = _CONSTANT_RE.match(parts[1]) is not None
        fields.append(_Field(type_name, array is not None, is_constant))
    return fields


def _dependencies(type_name: str, text: str) -> list[str]:
    """The distinct message types ``type_name`` uses directly, sorted like rosbag2 sorts them."""
    package, _ = normalize_type_name(type_name)
    names = {
        field.type_name
        for field in _parse_fields(text, package, type_name)
        if field.type_name not in PRIMITIVE_TYPES
    }
    return sorted(names)


def message_definition(type_name: str) -> str:
    """Build the complete ``ros2msg`` definition of a message type.

    Args:
        type_name: ``pkg/msg/Type`` (or ``pkg/Type``), e.g. ``sensor_msgs/msg/JointState``.

    Returns:
        The text to store as the data of an MCAP schema with encoding ``ros2msg``.

    Raises:
        BagError: The type, or a type it depends on, is not installed or its definition is
            malformed.
    """
    package, name = normalize_type_name(type_name)
    seen: set[str] = set()

    def append(current: str, depth: int) -> str:
        if depth > _MAX_DEPTH:
            raise BagError(f"definition of {package}/msg/{name} nests deeper than {_MAX_DEPTH}")
        text = _msg_text(current)
        result = text
        for dependency in _dependencies(current, text):
            if dependency in seen:
                continue
            seen.add(dependency)
            result += f"\n{SEPARATOR}\nMSG: {dependency}\n" + append(dependency, depth + 1)
        return result

    return append(f"{package}/{name}", 0)


_TYPE_HASH_RE = re.compile(r"^RIHS01_[0-9a-f]{64}$")


def type_description_hash(type_name: str) -> str:
    """The type description hash of a message type, ``RIHS01_<64 hex>`` (REP 2011).

    It is the ``topic_type_hash`` rosbag2 stores per channel, the hash a publisher of the type
    announces in the graph. Jazzy's rclpy has no call that gives it for a type (only the graph's
    endpoint infos carry it, so it would need a publisher); rosidl generates it, with the type
    description, into ``share/<pkg>/msg/<Type>.json`` beside the ``.msg`` file, and compiles the
    same value into the type support. This reads it from there: the hash of the type installed
    here, whose definition the bag's schema holds.

    Raises:
        BagError: The type's ``.json`` is not installed or holds no hash for it.
    """
    package, name = normalize_type_name(type_name)
    full = f"{package}/msg/{name}"
    path = _share_directory(package) / "msg" / f"{name}.json"
    try:
        description = json.loads(path.read_bytes())
    except FileNotFoundError:
        raise BagError(f"no type description of {full} is installed ({path.name})") from None
    except (OSError, ValueError) as exc:
        raise BagError(f"cannot read the type description of {full}: {exc}") from None
    hashes = description.get("type_hashes") if isinstance(description, dict) else None
    for entry in hashes if isinstance(hashes, list) else []:
        if isinstance(entry, dict) and entry.get("type_name") == full:
            value = entry.get("hash_string")
            if isinstance(value, str) and _TYPE_HASH_RE.match(value):
                return value
    raise BagError(f"the type description of {full} holds no RIHS01 hash for it")


def starts_with_stamp(type_name: str) -> bool:
    """Tell whether a message's CDR payload begins with a ``builtin_interfaces/Time``.

    True when the first field is a ``builtin_interfaces/Time`` (``rosgraph_msgs/Clock``) or a
    message whose own first field starts with one (``std_msgs/Header header`` first). Such a
    payload holds ``int32 sec, uint32 nanosec`` right after the 4-byte encapsulation header,
    because the first member of a CDR struct is never preceded by padding; the recorder reads
    the stamp there without deserializing.

    Args:
        type_name: ``pkg/msg/Type`` (or ``pkg/Type``).

    Raises:
        BagError: The type or one of its first-field types is not installed.
    """
    package, name = normalize_type_name(type_name)
    current = f"{package}/{name}"
    for _ in range(_MAX_DEPTH):
        if current == _TIME_TYPE:
            return True
        current_package, _unused = normalize_type_name(current)
        fields = [
            field
            for field in _parse_fields(_msg_text(current), current_package, current)
            if not field.is_constant
        ]
        if not fields or fields[0].is_array or fields[0].type_name in PRIMITIVE_TYPES:
            return False
        current = fields[0].type_name
    return False


_ENCAPSULATION_BYTES: Final = 4
_STAMP_LE: Final = struct.Struct("<iI")
_STAMP_BE: Final = struct.Struct(">iI")


def stamp_from_cdr(data: bytes) -> int | None:
    """Read the leading ``builtin_interfaces/Time`` of a serialized message, in ns.

    Valid for types where ``starts_with_stamp`` holds: the stamp (``int32 sec``, ``uint32
    nanosec``) is the first member, right after the 4-byte encapsulation header, whose second
    byte's low bit tells little (1) from big (0) endian in all CDR and XCDR variants.

    Args:
        data: The serialized message, encapsulation header included.

    Returns:
        The stamp in nanoseconds, or None when the payload is too short to hold one.
    """
    if len(data) < _ENCAPSULATION_BYTES + _STAMP_LE.size:
        return None
    layout = _STAMP_LE if data[1] & 0x01 else _STAMP_BE
    sec, nanosec = layout.unpack_from(data, _ENCAPSULATION_BYTES)
    return int(sec) * 1_000_000_000 + int(nanosec)
