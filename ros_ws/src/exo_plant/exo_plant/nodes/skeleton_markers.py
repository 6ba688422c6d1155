"""A ``SkeletonPose`` as a ``visualization_msgs/MarkerArray``: what the plant puts on ``/skeleton``.

One marker per part, each in its own namespace with id 0 (the ground reactions: one id per
foot), all in frame ``world`` (``exo_plant.skeleton``), stamped with the state's sim time, action
ADD and no lifetime, so each message replaces the last one in a viewer (Foxglove's 3D panel,
rviz):

====================  ===========  ======================================================
namespace             type         what
====================  ===========  ======================================================
``segments``          LINE_LIST    the segments, a pair of points each
``joints``            SPHERE_LIST  the joints
``contacts``          SPHERE_LIST  the points that touch the ground or belt (if any)
``ground``/``belt``   LINE_STRIP   the surface at z = 0 about the hip
``hip_force``         ARROW        the fore-aft hip force where it acts (if the model takes
                                   one), ``HIP_FORCE_M_PER_N`` long per newton
``ground_reaction``   ARROW        the ground's (belt's) force on each foot (if any),
                                   ``REACTION_M_PER_N`` long per newton
====================  ===========  ======================================================

An arrow's ``points`` are its tail (where the force acts) and its head; a zero force is drawn
transparent.

Only the points, the stamps and the arrows' alpha change from one message to the next, so the
message is serialized once (rclpy) and each one after is that CDR with those fields written
in place (``encode``): rclpy's conversion of a MarkerArray with its points costs about 0.3 ms,
the plant's whole step about as much; in place it costs a few tens of microseconds. Where they
are is found once, by serializing the message with a distinct sentinel in every field that
changes and looking each one up in the bytes. The serializer (``cdr``) is this module's own,
from the message's field types: rclpy's leaves its alignment padding uninitialised, and a
bag must be the same bytes for the same run. ``message`` builds the same MarkerArray the slow
way (what ``encode``'s bytes decode to, tested).
"""

from __future__ import annotations

import struct

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from exo_core.units import NS_PER_S, FloatArray
from exo_plant.skeleton import Arrow, SkeletonLayout, SkeletonPose

FRAME = "world"
HIP_FORCE_M_PER_N = 0.005  # m of arrow per N: the perturbations' 50-100 N are 25-50 cm
REACTION_M_PER_N = 0.0005  # m of arrow per N: a body weight of 750 N is 37.5 cm
SEGMENT_WIDTH_M = 0.03
JOINT_DIAMETER_M = 0.06
CONTACT_DIAMETER_M = 0.04
SURFACE_WIDTH_M = 0.01
ARROW_SHAFT_M, ARROW_HEAD_M, ARROW_HEAD_LENGTH_M = 0.02, 0.04, 0.06


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _marker(ns: str, marker_id: int, kind: int, scale: tuple[float, float, float]) -> Marker:
    m = Marker()
    m.header.frame_id = FRAME
    m.ns, m.id, m.type, m.action = ns, marker_id, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = scale
    return m


def _points(marker: Marker, n: int) -> list[Point]:
    marker.points = [Point() for _ in range(n)]
    return list(marker.points)


class SkeletonMarkers:
    """The MarkerArray of a layout, serialized for each pose (``encode``)."""

    def __init__(self, layout: SkeletonLayout) -> None:
        self.layout = layout
        self.msg = MarkerArray()
        markers: list[Marker] = []
        segments = _marker("segments", 0, Marker.LINE_LIST, (SEGMENT_WIDTH_M, 0.0, 0.0))
        segments.color = _color(0.25, 0.45, 0.85)
        self._segment_rows = [i for pair in layout.segment_indices for i in pair]
        self._segment_points = _points(segments, len(self._segment_rows))
        markers.append(segments)
        d = JOINT_DIAMETER_M
        joints = _marker("joints", 0, Marker.SPHERE_LIST, (d, d, d))
        joints.color = _color(1.0, 0.6, 0.1)
        self._joint_rows = [layout.index(n) for n in layout.joints]
        self._joint_points = _points(joints, len(self._joint_rows))
        markers.append(joints)
        self._contact_rows = [layout.index(n) for n in layout.contacts]
        self._contact_points: list[Point] = []
        if self._contact_rows:
            d = CONTACT_DIAMETER_M
            contacts = _marker("contacts", 0, Marker.SPHERE_LIST, (d, d, d))
            contacts.color = _color(0.9, 0.15, 0.15)
            self._contact_points = _points(contacts, len(self._contact_rows))
            markers.append(contacts)
        surface = _marker(layout.surface, 0, Marker.LINE_STRIP, (SURFACE_WIDTH_M, 0.0, 0.0))
        surface.color = _color(0.45, 0.45, 0.45)
        self._surface_points = _points(surface, 2)
        markers.append(surface)
        arrow_scale = (ARROW_SHAFT_M, ARROW_HEAD_M, ARROW_HEAD_LENGTH_M)
        self._arrows: list[tuple[Marker, list[Point], float]] = []
        if layout.hip_force:
            hip = _marker("hip_force", 0, Marker.ARROW, arrow_scale)
            hip.color = _color(0.8, 0.1, 0.8)
            self._arrows.append((hip, _points(hip, 2), HIP_FORCE_M_PER_N))
            markers.append(hip)
        for i, _foot in enumerate(layout.reactions):
            grf = _marker("ground_reaction", i, Marker.ARROW, arrow_scale)
            grf.color = _color(0.1, 0.7, 0.3)
            self._arrows.append((grf, _points(grf, 2), REACTION_M_PER_N))
            markers.append(grf)
        self.msg.markers = markers
        self._markers = list(self.msg.markers)

        # Rows of [pose.points; pose.surface; each arrow's tail and head] in _all_points order.
        n = len(layout.points)
        ends = range(n + 2, n + 2 + 2 * len(self._arrows))
        rows = [*self._segment_rows, *self._joint_rows, *self._contact_rows, n, n + 1, *ends]
        self._gather = np.array(rows, dtype=np.intp)
        self._scales = np.array([[scale] for _m, _p, scale in self._arrows])
        self._template = _Template(self.msg, self._all_points(), self._markers, self._alphas())

    @property
    def count(self) -> int:
        """Markers per message."""
        return len(self._markers)

    def _all_points(self) -> list[Point]:
        """Every Point that changes, in ``_values`` order."""
        points = self._segment_points + self._joint_points + self._contact_points
        points = points + self._surface_points
        for _marker, arrow_points, _scale in self._arrows:
            points = points + arrow_points
        return points

    def _alphas(self) -> list[ColorRGBA]:
        return [marker.color for marker, _points, _scale in self._arrows]

    def _values(self, pose: SkeletonPose) -> tuple[FloatArray, list[float]]:
        """The changing points' coordinates, flat, and each arrow's alpha (0: a zero force).

        The coordinates are in ``_all_points`` order.
        """
        arrows: list[Arrow] = ([pose.hip_force] if pose.hip_force is not None else []) + list(
            pose.reactions
        )
        if not arrows:
            return np.concatenate((pose.points, pose.surface))[self._gather].ravel(), []
        origins = np.array([a.origin for a in arrows])
        forces = np.array([a.force_n for a in arrows])
        ends = np.stack((origins, origins + self._scales * forces), axis=1).reshape(-1, 3)
        stacked = np.concatenate((pose.points, pose.surface, ends))
        return stacked[self._gather].ravel(), np.any(forces != 0.0, axis=1).astype(float).tolist()

    def encode(self, pose: SkeletonPose, t_ns: int) -> bytes:
        """The serialized MarkerArray of ``pose`` stamped ``t_ns`` (what ``publish`` takes)."""
        values, alphas = self._values(pose)
        return self._template.fill(values, alphas, t_ns)

    def message(self, pose: SkeletonPose, t_ns: int) -> MarkerArray:
        """The MarkerArray of ``pose`` stamped ``t_ns``, built field by field (``encode``'s)."""
        values, alphas = self._values(pose)
        for point, (x, y, z) in zip(self._all_points(), _triples(values.tolist()), strict=True):
            point.x, point.y, point.z = x, y, z
        for color, alpha in zip(self._alphas(), alphas, strict=True):
            color.a = alpha
        stamp = Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)
        for marker in self._markers:
            marker.header.stamp = stamp
        return self.msg


def _triples(values: list[float]) -> list[tuple[float, float, float]]:
    return list(zip(values[0::3], values[1::3], values[2::3], strict=True))


_F64 = struct.Struct("<d")
_F32 = struct.Struct("<f")
_STAMP = struct.Struct("<iI")
_ENCAPSULATION = 4  # bytes before the CDR payload, to which its alignment is relative


class _Template:
    """A serialized MarkerArray and where its changing fields are (see the module docstring).

    Sentinels: the k-th coordinate ``1e200 * (1 + k / 2**20)``, the k-th alpha ``1000 + k``
    (float32), the k-th marker's stamp ``(1_234_567_000 + k, 987_654_000 + k)``; each must occur
    exactly once in the bytes, or the layout is not what this expects (then it raises).
    """

    def __init__(
        self,
        msg: MarkerArray,
        points: list[Point],
        markers: list[Marker],
        alphas: list[ColorRGBA],
    ) -> None:
        k = 0
        for point in points:
            point.x, point.y, point.z = (1e200 * (1 + (k + i) / 2**20) for i in range(3))
            k += 3
        for i, color in enumerate(alphas):
            color.a = 1000.0 + i
        for i, marker in enumerate(markers):
            marker.header.stamp = Time(sec=1_234_567_000 + i, nanosec=987_654_000 + i)
        data = cdr(msg)
        self._buf = bytearray(data)
        coords = [_find(data, _F64.pack(1e200 * (1 + i / 2**20))) for i in range(k)]
        if any((o - _ENCAPSULATION) % 8 for o in coords):
            raise ValueError("skeleton markers: a coordinate is not 8-byte aligned")
        self._doubles = np.ndarray(
            ((len(data) - _ENCAPSULATION) // 8,),
            dtype="<f8",
            buffer=self._buf,
            offset=_ENCAPSULATION,
        )
        self._coords = np.array([(o - _ENCAPSULATION) // 8 for o in coords], dtype=np.intp)
        self._alphas = [_find(data, _F32.pack(1000.0 + i)) for i in range(len(alphas))]
        self._stamps = [
            _find(data, _STAMP.pack(1_234_567_000 + i, 987_654_000 + i))
            for i in range(len(markers))
        ]

    def fill(self, values: FloatArray, alphas: list[float], t_ns: int) -> bytes:
        """The message's bytes with these coordinates, alphas and stamp."""
        self._doubles[self._coords] = values
        buf = self._buf
        for offset, alpha in zip(self._alphas, alphas, strict=True):
            _F32.pack_into(buf, offset, alpha)
        sec, nanosec = divmod(t_ns, NS_PER_S)
        for offset in self._stamps:
            _STAMP.pack_into(buf, offset, sec, nanosec)
        return bytes(buf)


_PRIMITIVES = {
    "boolean": "?",
    "octet": "B",
    "uint8": "B",
    "char": "B",
    "int8": "b",
    "int16": "h",
    "uint16": "H",
    "int32": "i",
    "uint32": "I",
    "int64": "q",
    "uint64": "Q",
    "float": "f",
    "double": "d",
}


def cdr(msg: object) -> bytes:
    """``msg`` as little-endian CDR (encapsulation header included), padding zeroed.

    Written from the message's ``get_fields_and_field_types()``: primitives aligned to their
    size from the payload's start, strings as a uint32 length (the NUL counted) and the bytes,
    sequences as a uint32 count and the elements, nested messages in field order; the layout
    rclpy's typesupport reads (its ``deserialize_message`` of these bytes is ``msg``, tested).
    """
    out = bytearray(b"\x00\x01\x00\x00")  # CDR_LE

    def align(size: int) -> None:
        out.extend(b"\x00" * (-(len(out) - _ENCAPSULATION) % size))

    def primitive(kind: str, value: object) -> None:
        code = _PRIMITIVES[kind]
        size = struct.calcsize(code)
        align(size)
        if kind in ("octet", "char") and isinstance(value, bytes | str):
            value = ord(value)
        out.extend(struct.pack("<" + code, value))

    def string(value: str) -> None:
        raw = value.encode() + b"\x00"
        primitive("uint32", len(raw))
        out.extend(raw)

    def field(kind: str, value: object) -> None:
        if kind.startswith("sequence<"):
            element = kind[len("sequence<") : -1].split(",")[0]
            items = list(value)  # type: ignore[call-overload]
            primitive("uint32", len(items))
            for item in items:
                field(element, item)
        elif kind.endswith("]"):  # a fixed array T[N]
            element = kind[: kind.index("[")]
            for item in value:  # type: ignore[attr-defined]
                field(element, item)
        elif kind.startswith("string"):
            string(value)  # type: ignore[arg-type]
        elif kind in _PRIMITIVES:
            primitive(kind, value)
        else:
            message(value)

    def message(value: object) -> None:
        for name, kind in value.get_fields_and_field_types().items():  # type: ignore[attr-defined]
            field(kind, getattr(value, name))

    message(msg)
    return bytes(out)


def _find(data: bytes, pattern: bytes) -> int:
    """The one offset of ``pattern`` in ``data``."""
    first = data.find(pattern)
    if first < 0 or data.find(pattern, first + 1) >= 0:
        raise ValueError("skeleton markers: a sentinel is missing or repeated in the CDR")
    return first
