"""``sensor_msgs/msg/JointState`` to and from CDR bytes, for the lockstep hot path.

Why this exists (a library should do it, and does, slowly): rclpy turns a JointState into bytes
in about 10-13 us and back in about 30 us (measured on this machine; rosbags' pure-Python codec
takes 15 and 22 us), while the lockstep loop moves four JointStates a step. The nodes therefore
publish and take the serialized form themselves. The layout is plain XCDR1 (ROS 2's encoding):
a 4-byte encapsulation header, then each field aligned to its size, counted from the end of the
header; sequences and strings are a uint32 length first (strings include their NUL).
``exo_core/test/test_joint_state_cdr.py`` checks both directions against rclpy's own serializer.

Padding bytes are written as zeros, so equal messages give equal bytes (rclpy leaves them
uninitialised).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from exo_core.units import NS_PER_S, FloatArray

HEADER_LE = b"\x00\x01\x00\x00"  # CDR little endian, no options
U32 = struct.Struct("<I")
STAMP = struct.Struct("<iI")


class CdrError(ValueError):
    """Bytes that are not a JointState in CDR."""


@dataclass(frozen=True)
class JointStateData:
    """The fields of one JointState the nodes use."""

    t_ns: int
    frame_id: str
    names: tuple[str, ...]
    position: FloatArray
    velocity: FloatArray
    effort: FloatArray


def pad(offset: int, size: int) -> int:
    """Bytes of padding that align payload ``offset`` to ``size``."""
    return (-offset) % size


def cdr_string(text: str, offset: int) -> tuple[bytes, int]:
    """A CDR string at payload ``offset`` (its alignment padding first) and the offset after it."""
    raw = text.encode() + b"\x00"
    fill = pad(offset, 4)
    return b"\x00" * fill + U32.pack(len(raw)) + raw, offset + fill + 4 + len(raw)


class JointStateEncoder:
    """Serializes JointStates with a fixed ``names`` list.

    The bytes from ``frame_id`` to the end of ``name`` depend only on the frame and the names, so
    they are built once per ``frame_id`` (the graph uses a handful: who is addressed or answers).
    """

    def __init__(self, names: Sequence[str]) -> None:
        self._names = tuple(names)
        self._middles: dict[str, tuple[bytes, int]] = {}

    def _middle(self, frame_id: str) -> tuple[bytes, int]:
        hit = self._middles.get(frame_id)
        if hit is not None:
            return hit
        parts = []
        part, offset = cdr_string(frame_id, 8)  # after the stamp's 8 bytes
        parts.append(part)
        fill = pad(offset, 4)
        parts.append(b"\x00" * fill + U32.pack(len(self._names)))
        offset += fill + 4
        for name in self._names:
            part, offset = cdr_string(name, offset)
            parts.append(part)
        hit = (b"".join(parts), offset)
        if len(self._middles) < 64:
            self._middles[frame_id] = hit
        return hit

    def encode(
        self,
        t_ns: int,
        position: Sequence[float],
        velocity: Sequence[float],
        effort: Sequence[float],
        frame_id: str = "",
    ) -> bytes:
        """The CDR bytes of the message (payload offsets count from after the 4-byte header)."""
        sec, nanosec = divmod(t_ns, NS_PER_S)
        middle, offset = self._middle(frame_id)
        parts = [HEADER_LE, STAMP.pack(sec, nanosec), middle]
        for values in (position, velocity, effort):
            n = len(values)
            fill = pad(offset, 4)
            parts.append(b"\x00" * fill + U32.pack(n))
            offset += fill + 4
            if n:
                fill = pad(offset, 8)
                parts.append(b"\x00" * fill + struct.pack(f"<{n}d", *values))
                offset += fill + 8 * n
        return b"".join(parts)


@dataclass(frozen=True)
class _Layout:
    """Where a parsed message's parts lay: what a message of the same prefix shares with it.

    ``prefix``: the bytes from the encapsulation header's end past the stamp (``data[12:]``) to
    the position count; ``counts_at`` and ``arrays_at``: the offsets (in ``data``) of the three
    array counts and arrays (the message's length is its key in ``_LAYOUTS``).
    """

    prefix: bytes
    frame_id: str
    names: tuple[str, ...]
    counts: tuple[int, int, int]
    counts_at: tuple[int, int, int]
    arrays_at: tuple[int, int, int]


_LAYOUTS: dict[int, list[_Layout]] = {}  # by message length; a few senders and frames each
_MAX_LAYOUTS = 64  # in all
_LE_F8 = np.dtype("<f8")


def decode_joint_state(data: bytes) -> JointStateData:
    """Parse a JointState (either endianness); ``CdrError`` if the bytes do not fit.

    A little-endian message whose frame, names, array counts and length equal those of one
    parsed before is read at that one's offsets (``_Layout``): the same result as parsing it
    (tested), in 6.3 us instead of 10.8 (a 4-joint state, measured one after the other on
    2026-12-23), since the lockstep loop decodes two JointStates a step from a handful of
    senders. Anything else is parsed in full; at most ``_MAX_LAYOUTS`` layouts are kept, so a
    flood of odd messages costs speed, never memory or correctness.
    """
    if data[:4] == HEADER_LE:
        for layout in _LAYOUTS.get(len(data), ()):
            fast = _read_at(data, layout)
            if fast is not None:
                return fast
    return _parse(data)


def _read_at(data: bytes, layout: _Layout) -> JointStateData | None:
    """``data`` read at ``layout``'s offsets when it shares its layout, else None."""
    if data[12 : 12 + len(layout.prefix)] != layout.prefix:
        return None
    a, b, c = layout.counts_at
    counts = (
        U32.unpack_from(data, a)[0],
        U32.unpack_from(data, b)[0],
        U32.unpack_from(data, c)[0],
    )
    if counts != layout.counts:
        return None
    sec, nanosec = STAMP.unpack_from(data, 4)
    arrays = [
        np.frombuffer(data, _LE_F8, n, at).copy() if n else np.zeros(0)
        for n, at in zip(counts, layout.arrays_at, strict=True)
    ]
    return JointStateData(
        sec * NS_PER_S + nanosec, layout.frame_id, layout.names, arrays[0], arrays[1], arrays[2]
    )


def _parse(data: bytes) -> JointStateData:
    """The full parse; a little-endian message's layout is kept for ``_read_at``."""
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise CdrError("not a CDR-encapsulated message")
    end = "<" if data[1] == 1 else ">"
    u32 = struct.Struct(end + "I")
    counts_at: list[int] = []
    arrays_at: list[int] = []
    try:
        sec, nanosec = struct.unpack_from(end + "iI", data, 4)
        pos = 8
        (n,) = u32.unpack_from(data, 4 + pos)
        frame_id = data[4 + pos + 4 : 4 + pos + 3 + n].decode()
        pos += 4 + n
        pos += pad(pos, 4)
        (count,) = u32.unpack_from(data, 4 + pos)
        pos += 4
        names = []
        for _ in range(count):
            pos += pad(pos, 4)
            (n,) = u32.unpack_from(data, 4 + pos)
            names.append(data[4 + pos + 4 : 4 + pos + 3 + n].decode())
            pos += 4 + n
        arrays = []
        counts = []
        for _ in range(3):
            pos += pad(pos, 4)
            (n,) = u32.unpack_from(data, 4 + pos)
            counts_at.append(4 + pos)
            counts.append(n)
            pos += 4
            if n:
                pos += pad(pos, 8)
                arrays_at.append(4 + pos)
                arrays.append(np.array(struct.unpack_from(f"{end}{n}d", data, 4 + pos)))
                pos += 8 * n
            else:
                arrays_at.append(4 + pos)
                arrays.append(np.zeros(0))
    except (struct.error, UnicodeDecodeError) as err:
        raise CdrError(f"not a JointState: {err}") from None
    if end == "<" and sum(map(len, _LAYOUTS.values())) < _MAX_LAYOUTS:
        _LAYOUTS.setdefault(len(data), []).append(
            _Layout(
                bytes(data[12 : counts_at[0]]),
                frame_id,
                tuple(names),
                (counts[0], counts[1], counts[2]),
                (counts_at[0], counts_at[1], counts_at[2]),
                (arrays_at[0], arrays_at[1], arrays_at[2]),
            ),
        )
    return JointStateData(
        sec * NS_PER_S + nanosec, frame_id, tuple(names), arrays[0], arrays[1], arrays[2]
    )
