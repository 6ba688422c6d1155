"""Whether serialized bytes surely decode as a message type: a walk of the CDR layout, no objects.

The recorder's writer keeps out of the bag any message that a standard reader could not decode
(``exo_bag.writer_process.decodable_check``). rclpy's ``deserialize_message`` answers that, but
builds every field as a Python object: 488 us for the plant's ``/skeleton`` MarkerArray (1.6 kB,
measured 2026-12-23), a quarter of the writer's time per control step. What makes rclpy refuse
bytes is only their layout: a length or count that runs past the end (bool values, string
terminators and UTF-8 are taken as they are; checked by hand against rclpy, and in the tests).
So this module walks the layout of the installed type (the message class's ``SLOT_TYPES``,
``rosidl_parser.definition``) over the bytes, reading only the lengths and counts, and answers
``True`` when every one fits. Anything it is not sure of (an encapsulation other than plain CDR,
a bounded string or sequence over its bound, a wide string, any overrun) is ``None``: the
caller then asks rclpy, so a refusal is always rclpy's own, and the walk only saves the time of
the messages that decode. ``tests`` check the two against each other on every recorded type,
whole, cut at every length and with its counts corrupted.

The layout is CDR version 1 as Fast DDS writes it for ROS 2: a 4-byte encapsulation header
(``00 01``: little-endian; big-endian bytes, ``00 00``, are left to rclpy), then the fields in
order, each primitive aligned to its size (at most 8) from the end of the header; a string is a
uint32 length (with its NUL) and its bytes, a sequence a uint32 count and its elements, an array
its elements alone.
"""

from __future__ import annotations

import importlib
import struct
from collections.abc import Callable
from typing import Any

from rosidl_parser.definition import (
    AbstractNestedType,
    AbstractSequence,
    AbstractString,
    AbstractWString,
    Array,
    BasicType,
    BoundedSequence,
    BoundedString,
    NamespacedType,
)

SIZES = {
    "boolean": 1,
    "octet": 1,
    "char": 1,
    "uint8": 1,
    "int8": 1,
    "int16": 2,
    "uint16": 2,
    "wchar": 2,
    "int32": 4,
    "uint32": 4,
    "float": 4,
    "int64": 8,
    "uint64": 8,
    "double": 8,
}
"""Bytes (and alignment) of each primitive of ``rosidl_parser``; ``long double`` is not here."""

_U32 = struct.Struct("<I").unpack_from


class _UnsureError(Exception):
    """The walk cannot say the bytes decode (rclpy decides)."""


# A step of the walk: (kind, a, b). Kinds:
#   FIXED: a = the advance from each offset modulo 8 (a tuple of 8), b unused;
#   STRING: b = the bound of its length, NUL included (0: none);
#   SEQ: a = the element's steps (a tuple), b = the bound (0: none);
#   PRIMSEQ: a = element size (alignment too), b = the bound (0: none): a sequence of primitives;
#   STRSEQ: a unused, b = the bound (0: none): a sequence of unbounded strings (JointState's names);
#   ARRAY: a = the element's steps, b = the length.
FIXED, STRING, SEQ, PRIMSEQ, STRSEQ, ARRAY = range(6)
Step = tuple[int, Any, int]


def _fixed(sizes: list[int]) -> Step:
    """One step for consecutive primitives: how far they take an offset, by its value mod 8."""
    advance = []
    for start in range(8):
        p = start
        for size in sizes:
            p = (p + size - 1) & -size
            p += size
        advance.append(p - start)
    return (FIXED, tuple(advance), 0)


def _steps(slot_types: tuple[Any, ...]) -> tuple[Step, ...]:
    """The walk of a structure's fields, consecutive primitives merged into one step."""
    steps: list[Step] = []
    run: list[int] = []

    def flush() -> None:
        if run:
            steps.append(_fixed(run))
            run.clear()

    for slot in slot_types:
        if isinstance(slot, BasicType):
            if slot.typename not in SIZES:
                raise _UnsureError(slot.typename)
            run.append(SIZES[slot.typename])
            continue
        if isinstance(slot, NamespacedType):
            flush()
            steps.extend(_steps(_message_class(slot).SLOT_TYPES))  # a structure: its fields
            continue
        flush()
        steps.append(_nested_step(slot))
    flush()
    return _merge(steps)


def _merge(steps: list[Step]) -> tuple[Step, ...]:
    """Consecutive FIXED steps as one."""
    out: list[Step] = []
    for step in steps:
        if out and step[0] == FIXED and out[-1][0] == FIXED:
            first, second = out[-1][1], step[1]
            out[-1] = (FIXED, tuple(first[m] + second[(m + first[m]) & 7] for m in range(8)), 0)
        else:
            out.append(step)
    return tuple(out)


def _nested_step(slot: Any) -> Step:
    if isinstance(slot, AbstractWString):
        raise _UnsureError("wstring")
    if isinstance(slot, AbstractString):
        # The bound counts characters, the length its NUL too.
        return (STRING, 0, slot.maximum_size + 1 if isinstance(slot, BoundedString) else 0)
    if isinstance(slot, AbstractNestedType):
        element = slot.value_type
        bound = slot.maximum_size if isinstance(slot, BoundedSequence) else 0
        if isinstance(slot, AbstractSequence) and isinstance(element, BasicType):
            if element.typename not in SIZES:
                raise _UnsureError(element.typename)
            return (PRIMSEQ, SIZES[element.typename], bound)
        inner = _steps((element,))
        if isinstance(slot, AbstractSequence) and inner == ((STRING, 0, 0),):  # unbounded ones
            return (STRSEQ, None, bound)
        if isinstance(slot, Array):
            return (ARRAY, inner, slot.size)
        return (SEQ, inner, bound)
    raise _UnsureError(type(slot).__name__)


def _message_class(slot: NamespacedType) -> Any:
    module = importlib.import_module(".".join(slot.namespaces))
    return getattr(module, slot.name)


def _walk(steps: tuple[Step, ...], data: bytes, p: int, end: int, u32: Callable[..., Any]) -> int:
    """The offset after ``steps`` from ``p`` (relative to the header's end); raises _UnsureError."""
    for kind, a, b in steps:
        if kind == FIXED:
            p += a[p & 7]
            continue
        if kind == ARRAY:
            n = b
        else:  # a uint32 length or count first
            p = (p + 3) & -4
            if p + 4 > end:
                raise _UnsureError
            (n,) = u32(data, p + 4)
            if b and n > b:
                raise _UnsureError
            p += 4
        if kind == STRING:
            p += n
        elif kind == PRIMSEQ:
            if n:
                p = ((p + a - 1) & -a) + n * a
        elif kind == STRSEQ:
            for _ in range(n):  # each a string: its length, its bytes
                p = (p + 3) & -4
                if p + 4 > end:
                    raise _UnsureError
                p += 4 + u32(data, p + 4)[0]
        else:  # SEQ, ARRAY
            for _ in range(n):
                p = _walk(a, data, p, end, u32)
                if p > end:
                    raise _UnsureError
    if p > end:
        raise _UnsureError
    return p


def layout_check(cls: type) -> Callable[[bytes], bool | None] | None:
    """The walk for message class ``cls``: True when bytes surely decode, None when unsure.

    None instead of a function when the type has what the walk does not handle (a wide string,
    ``long double``).
    """
    try:
        steps = _steps(cls.SLOT_TYPES)  # type: ignore[attr-defined]
    except _UnsureError:
        return None

    def check(data: bytes) -> bool | None:
        if len(data) < 4 or data[0] != 0 or data[1] != 1:  # little-endian plain CDR only
            return None
        try:
            _walk(steps, data, 0, len(data) - 4, _U32)
        except (_UnsureError, struct.error):
            return None
        return True

    return check
