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
transparent. The messages are built once and only their points and stamps change: building
a MarkerArray costs far more than filling one.
"""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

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
    """The MarkerArray of a layout, refilled for each pose (``update``)."""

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

    @property
    def count(self) -> int:
        """Markers per message."""
        return len(self._markers)

    def update(self, pose: SkeletonPose, stamp: Time) -> MarkerArray:
        """The message of ``pose`` stamped ``stamp`` (the same object, refilled)."""
        for marker in self._markers:
            marker.header.stamp = stamp
        xyz = pose.points.tolist()
        _fill(self._segment_points, [xyz[i] for i in self._segment_rows])
        _fill(self._joint_points, [xyz[i] for i in self._joint_rows])
        _fill(self._contact_points, [xyz[i] for i in self._contact_rows])
        _fill(self._surface_points, pose.surface.tolist())
        arrows: list[Arrow] = ([pose.hip_force] if pose.hip_force is not None else []) + list(
            pose.reactions
        )
        for (marker, points, scale), arrow in zip(self._arrows, arrows, strict=True):
            tail = arrow.origin
            head = tail + scale * arrow.force_n
            _fill(points, [tail.tolist(), head.tolist()])
            marker.color.a = 1.0 if np.any(arrow.force_n) else 0.0
        return self.msg


def _fill(points: list[Point], values: list[list[float]]) -> None:
    for point, (x, y, z) in zip(points, values, strict=True):
        point.x, point.y, point.z = x, y, z
