"""A bag's ``/skeleton`` as frames to draw: lines, points and arrows in the world, by sim time.

The plant publishes its model's skeleton as ``visualization_msgs/MarkerArray`` in frame
``world`` (x forward, y left, z up; ``exo_plant.skeleton``). A frame is read by marker type,
not by namespace, so a bag of another tool's markers draws too: LINE_LIST markers give
segments (pairs of points), SPHERE_LIST and POINTS markers points (joints, contacts),
LINE_STRIP markers polylines (the ground or belt) and ARROW markers given by two points an
arrow, unless drawn fully transparent (a zero force). Other markers are left out.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Final

import numpy as np

from exo_bag.reader import read_messages
from exo_core.errors import BagError
from exo_core.units import FloatArray

SKELETON_TOPIC: Final = "/skeleton"
MARKER_ARRAY_TYPE: Final = "visualization_msgs/msg/MarkerArray"
ARROW, LINE_STRIP, LINE_LIST, SPHERE_LIST, POINTS = 0, 4, 5, 7, 8  # visualization_msgs/Marker
_DELETE, _DELETEALL = 2, 3


@dataclass(frozen=True)
class SkeletonFrame:
    """One ``/skeleton`` message, world frame, m.

    Attributes:
        t_s: Its sim time (the markers' stamp), s.
        segments: ``(k, 2, 3)``: each segment's ends.
        points: ``(m, 3)``: the joints and contact points.
        lines: Polylines, ``(n_i, 3)`` each: the ground or belt.
        arrows: ``(tail, head)`` of each force drawn, 3 each.
    """

    t_s: float
    segments: FloatArray
    points: FloatArray
    lines: tuple[FloatArray, ...]
    arrows: tuple[tuple[FloatArray, FloatArray], ...]

    @property
    def extent(self) -> FloatArray:
        """Every position of the frame, ``(N, 3)``."""
        parts = [self.segments.reshape(-1, 3), self.points, *self.lines]
        parts += [np.array(pair) for pair in self.arrows]
        return np.concatenate([p for p in parts if p.size] or [np.zeros((0, 3))])


def _xyz(points: list[SimpleNamespace]) -> FloatArray:
    return np.array([(p.x, p.y, p.z) for p in points], dtype=float).reshape(-1, 3)


def frame_of(msg: SimpleNamespace) -> SkeletonFrame:
    """The frame of one decoded MarkerArray (stamped by its first marker; 0 without any)."""
    segments, points, lines, arrows = [], [], [], []
    stamp = 0
    for marker in msg.markers:
        if not stamp:
            stamp = int(marker.header.stamp.sec) * 1_000_000_000 + int(marker.header.stamp.nanosec)
        if marker.action in (_DELETE, _DELETEALL):
            continue
        xyz = _xyz(marker.points)
        if marker.type == LINE_LIST and len(xyz) >= 2:
            segments.append(xyz[: len(xyz) // 2 * 2].reshape(-1, 2, 3))
        elif marker.type in (SPHERE_LIST, POINTS):
            points.append(xyz)
        elif marker.type == LINE_STRIP and len(xyz) >= 2:
            lines.append(xyz)
        elif marker.type == ARROW and len(xyz) == 2 and marker.color.a > 0.0:
            arrows.append((xyz[0], xyz[1]))
    return SkeletonFrame(
        t_s=stamp * 1e-9,
        segments=np.concatenate(segments) if segments else np.zeros((0, 2, 3)),
        points=np.concatenate(points) if points else np.zeros((0, 3)),
        lines=tuple(lines),
        arrows=tuple(arrows),
    )


def skeleton_frames(path: pathlib.Path | str) -> list[SkeletonFrame]:
    """The bag's ``/skeleton`` messages as frames, in log-time order (empty: none).

    Raises:
        BagError: The bag is unreadable, or ``/skeleton`` is not a MarkerArray.
    """
    frames = []
    for message in read_messages(path, (SKELETON_TOPIC,)):
        if message.type_name != MARKER_ARRAY_TYPE:
            raise BagError(
                f"topic {SKELETON_TOPIC} holds {message.type_name}, expected {MARKER_ARRAY_TYPE}"
            )
        frames.append(frame_of(message.msg))
    return frames
