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
from typing import NamedTuple

import numpy as np

from exo_core.units import NS_PER_S, FloatArray

HEADER_LE = b"\x00\x01\x00\x00"  # CDR little endian, no options
U32 = struct.Struct("<I")
STAMP = struct.Struct("<iI")


class CdrError(ValueError):
    """Bytes that are not a JointState in CDR."""


class JointStateData(NamedTuple):
    """The fields of one JointState the nodes use.

    A named tuple: two are made every lockstep step, and a frozen dataclass of these six fields
    took 1.6 us to construct where the named tuple takes 0.9 (``timeit``, 2026-12-23).
    """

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

    Everything but the stamp and the values depends only on the frame, the names and the three
    array lengths, so it is built once per ``(frame_id, lengths)`` (the graph uses a handful:
    who is addressed or answers): the bytes from ``frame_id`` to the first array, and the count
    and padding before each of the other two. A message is then those pieces joined with the
    stamp and the values' own bytes (a float64 array's ``tobytes``, else one precompiled
    ``struct``): 2.9 us for a 4-joint state from arrays, where building each part from lists
    took 5.2 (``timeit``, measured one after the other, 2026-12-23).
    """

    def __init__(self, names: Sequence[str]) -> None:
        self._names = tuple(names)
        self._middles: dict[str, tuple[bytes, int]] = {}
        self._glue: dict[tuple[str, int, int, int], tuple[bytes, bytes, bytes]] = {}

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

    def _pieces(self, key: tuple[str, int, int, int]) -> tuple[bytes, bytes, bytes]:
        """The bytes before each of the three arrays (from ``frame_id`` on, for the first)."""
        middle, offset = self._middle(key[0])
        glue = []
        for n in key[1:]:
            fill = pad(offset, 4)
            piece = b"\x00" * fill + U32.pack(n)
            offset += fill + 4
            if n:
                fill = pad(offset, 8)
                piece += b"\x00" * fill
                offset += fill + 8 * n
            glue.append(piece)
        pieces = (middle + glue[0], glue[1], glue[2])
        if len(self._glue) < 64:
            self._glue[key] = pieces
        return pieces

    def encode(
        self,
        t_ns: int,
        position: Sequence[float] | FloatArray,
        velocity: Sequence[float] | FloatArray,
        effort: Sequence[float] | FloatArray,
        frame_id: str = "",
    ) -> bytes:
        """The CDR bytes of the message (payload offsets count from after the 4-byte header).

        The values may be sequences of floats or float64 arrays (written as they are).
        """
        sec, nanosec = divmod(t_ns, NS_PER_S)
        key = (frame_id, len(position), len(velocity), len(effort))
        pieces = self._glue.get(key) or self._pieces(key)
        return b"".join(
            (
                HEADER_LE,
                STAMP.pack(sec, nanosec),
                pieces[0],
                _values(position),
                pieces[1],
                _values(velocity),
                pieces[2],
                _values(effort),
            )
        )


_PACKERS: dict[int, struct.Struct] = {}


def _values(values: Sequence[float] | FloatArray) -> bytes:
    """Little-endian float64 bytes of ``values`` (an array's own, else packed)."""
    if type(values) is np.ndarray and values.dtype == _LE_F8:
        return values.tobytes()
    n = len(values)
    packer = _PACKERS.get(n)
    if packer is None:
        packer = _PACKERS[n] = struct.Struct(f"<{n}d")
    return packer.pack(*values)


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
    head: struct.Struct
    """The stamp and the three counts in one read from offset 4 (``head_of``)."""
    span: tuple[tuple[int, int], tuple[int, int], tuple[int, int], int] | None = None
    """Where none of the arrays is empty and each starts a whole number of float64s after the
    first: each one's ``[start, stop)`` in float64s from the first, and the float64s in all."""

    @staticmethod
    def head_of(counts_at: tuple[int, int, int]) -> struct.Struct:
        """``(sec, nanosec, count, count, count)`` of a message read from offset 4.

        The bytes between (the frame, the names, the arrays) are skipped: one ``unpack_from``
        where a stamp and three counts took four (0.5 us of a 3.6 us read, ``timeit``).
        """
        a, b, c = counts_at
        return struct.Struct(f"<iI{a - 12}xI{b - a - 4}xI{c - b - 4}xI")

    @staticmethod
    def span_of(
        counts: tuple[int, int, int], arrays_at: tuple[int, int, int]
    ) -> tuple[tuple[int, int], tuple[int, int], tuple[int, int], int] | None:
        """``span`` of arrays of ``counts`` at ``arrays_at`` (None: not one aligned read)."""
        starts = [(at - arrays_at[0]) for at in arrays_at]
        if min(counts) == 0 or any(s % 8 for s in starts):
            return None
        bounds = [(s // 8, s // 8 + n) for s, n in zip(starts, counts, strict=True)]
        return bounds[0], bounds[1], bounds[2], bounds[2][1]


_LAYOUTS: dict[int, list[_Layout]] = {}  # by message length; a few senders and frames each
_MAX_LAYOUTS = 64  # in all
_LE_F8 = np.dtype("<f8")


class EffortReader:
    """The stamp and efforts of a command in the one layout the plant expects from its controller.

    The answer of the controller the plant asks, as ``JointStateEncoder`` writes it, has a
    layout known before it comes: that controller's name in ``header.frame_id``, the command's
    joint names, no positions or velocities, one effort a joint, zero padding. Everything but
    the stamp and the efforts is then a fixed run of bytes, compared in place, and the efforts
    are one ``struct`` read of Python floats, what the plant's command check takes: 0.85 us
    where ``decode_joint_state`` and ``effort.tolist()`` take 4.5 (``timeit``, 2026-12-24; in
    the graph, 2.4 us off a 165 us ssp4 step, within the noise of 12 rounds).

    ``read`` gives what ``decode_joint_state`` would for bytes in exactly that layout (tested)
    and None for any other bytes, which the caller then decodes in full (and so refuses or
    reads them as it always did): another signer, other names, values of other kinds, the other
    endianness, nonzero padding (rclpy leaves padding uninitialised), a byte more or less.
    """

    def __init__(self, names: Sequence[str]) -> None:
        self._encoder = JointStateEncoder(names)
        self._n = len(tuple(names))
        self._layouts: dict[str, tuple[int, bytes, int, struct.Struct]] = {}

    def _layout(self, frame_id: str) -> tuple[int, bytes, int, struct.Struct]:
        """``(length, fixed bytes from offset 12, efforts' offset, their struct)`` of a frame."""
        sample = self._encoder.encode(0, (), (), [0.0] * self._n, frame_id)
        at = len(sample) - 8 * self._n
        layout = (len(sample), sample[12:at], at, struct.Struct(f"<{self._n}d"))
        if len(self._layouts) < 64:  # the controllers of a run: a handful
            self._layouts[frame_id] = layout
        return layout

    def read(self, data: bytes, frame_id: str) -> tuple[int, tuple[float, ...]] | None:
        """``(t_ns, efforts)`` of ``data`` signed ``frame_id`` in the layout, else None."""
        length, fixed, at, values = self._layouts.get(frame_id) or self._layout(frame_id)
        if len(data) != length or not data.startswith(HEADER_LE) or not data.startswith(fixed, 12):
            return None
        sec, nanosec = STAMP.unpack_from(data, 4)
        return sec * NS_PER_S + nanosec, values.unpack_from(data, at)


def decode_joint_state(data: bytes) -> JointStateData:
    """Parse a JointState (either endianness); ``CdrError`` if the bytes do not fit.

    A little-endian message whose frame, names, array counts and length equal those of one
    parsed before is read at that one's offsets (``_Layout``): the same result as parsing it
    (tested), in 3.6 us instead of 10.8 for the full parse (a 4-joint state, measured one after
    the other on 2026-12-23; 7.0 us before the three arrays became one read), since the
    lockstep loop decodes two JointStates a step from a handful of senders. Anything else is
    parsed in full; at most ``_MAX_LAYOUTS`` layouts are kept, so a flood of odd messages costs
    speed, never memory or correctness.
    """
    if not isinstance(data, bytes | bytearray):  # a memoryview (a bag reader's buffer)
        data = bytes(data)
    if data.startswith(HEADER_LE):
        for layout in _LAYOUTS.get(len(data), ()):
            fast = _read_at(data, layout)
            if fast is not None:
                return fast
    return _parse(data)


def _read_at(data: bytes, layout: _Layout) -> JointStateData | None:
    """``data`` read at ``layout``'s offsets when it shares its layout, else None."""
    if not data.startswith(layout.prefix, 12):  # compared in place, no slice copied
        return None
    sec, nanosec, a, b, c = layout.head.unpack_from(data, 4)
    counts = (a, b, c)
    if counts != layout.counts:
        return None
    span = layout.span
    if span is not None:  # the three arrays 8-aligned to each other: one read, three views
        values = np.frombuffer(data, _LE_F8, span[3], layout.arrays_at[0]).copy()
        return JointStateData(
            sec * NS_PER_S + nanosec,
            layout.frame_id,
            layout.names,
            values[span[0][0] : span[0][1]],
            values[span[1][0] : span[1][1]],
            values[span[2][0] : span[2][1]],
        )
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
    except struct.error:  # a count or length that runs past the end: said so, not in struct's words
        raise CdrError(
            f"{len(data)} bytes that end inside a field (truncated, or not CDR)"
        ) from None
    except UnicodeDecodeError:
        raise CdrError(f"{len(data)} bytes whose frame_id or a name is not UTF-8") from None
    if end == "<" and sum(map(len, _LAYOUTS.values())) < _MAX_LAYOUTS:
        _LAYOUTS.setdefault(len(data), []).append(
            _Layout(
                bytes(data[12 : counts_at[0]]),
                frame_id,
                tuple(names),
                (counts[0], counts[1], counts[2]),
                (counts_at[0], counts_at[1], counts_at[2]),
                (arrays_at[0], arrays_at[1], arrays_at[2]),
                _Layout.head_of((counts_at[0], counts_at[1], counts_at[2])),
                _Layout.span_of(
                    (counts[0], counts[1], counts[2]), (arrays_at[0], arrays_at[1], arrays_at[2])
                ),
            ),
        )
    return JointStateData(
        sec * NS_PER_S + nanosec, frame_id, tuple(names), arrays[0], arrays[1], arrays[2]
    )
