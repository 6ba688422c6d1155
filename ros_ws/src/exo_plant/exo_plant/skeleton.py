"""Each model's skeleton: where its segments, joints and contact points are in the world.

The geometry a viewer draws (the plant's ``/skeleton``, ``exo plot --animate``) as a pure
function of the model and its true state: no ROS here, the plant node turns a ``SkeletonPose``
into markers (``exo_plant/nodes/skeleton_markers.py``).

The world frame (``world``) is the same for every model: x forward (the walking direction),
y to the left, z up, metres, with the ground or the belt surface at ``z = 0``. Each model is
placed in it as follows (its own coordinates are in its module's docstring):

* ``ssp4``: the stance ankle at the origin; the model's plane (x forward, y up) is the world's
  x-z plane. Closed form of the paper's absolute angles (eqs 8-11).
* ``leg7``: the hip (the fixed pelvis) at height ``l1 + l2 + a1`` above the origin, so the sole
  touches ``z = 0`` when the leg hangs straight; the base frame's x (up), z (forward) and y
  (lateral) axes are the world's z, x and -y. Pinocchio's forward kinematics of the model's
  chain. The line at ``z = 0`` is a reference only: the leg has no contact.
* ``walker9``: the model's ground frame (x forward, y up, ground at y = 0) is the world's x-z
  plane; the model's own contact-point kinematics (Pinocchio); both legs in the one plane.
* ``prosthesis3``: the hip origin of the paper (``q1 = 0``) at ``S_z`` (the belt's standoff)
  above the belt surface; the paper's depth ``d`` below that origin is ``z = S_z - d``
  (eq. 30's foot position, closed form).

Forces, newtons in the world frame: the fore-aft hip force where the model applies one (ssp4 at
the hip, walker9 at the trunk's centre of mass; leg7's pelvis is fixed and prosthesis3 takes
none) and the ground's reaction on the feet (walker9's per foot, at its centre of pressure;
prosthesis3's belt force, at the foot).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pinocchio as pin

from exo_core.units import FloatArray
from exo_plant.models.base import Model
from exo_plant.models.leg7 import Leg7Model
from exo_plant.models.prosthesis3 import Prosthesis3Model
from exo_plant.models.ssp4 import Ssp4Model
from exo_plant.models.walker9 import CONTACT_POINT_NAMES, Walker9Model
from exo_plant.registry import model_spec

GROUND = "ground"
BELT = "belt"
GROUND_HALF_LENGTH_M = 1.5  # the ground or belt line runs this far either side of the hip
MIN_LOAD_N = 1.0  # a foot carrying less has no centre of pressure worth drawing


@dataclass(frozen=True)
class SkeletonLayout:
    """What a model's skeleton is made of: the same for every pose of a run.

    Attributes:
        model: The model's name.
        points: The named points a pose places, in ``SkeletonPose.points`` order.
        segments: The segments, as pairs of point names (a line each).
        joints: The points that are joints.
        contacts: The points that touch the ground or belt (empty: none).
        surface: ``ground`` or ``belt``: what the line at ``z = 0`` is.
        hip_force: Whether the model takes the fore-aft hip force (an arrow where it acts).
        reactions: The names of the ground-reaction arrows (one per foot; empty: none).
    """

    model: str
    points: tuple[str, ...]
    segments: tuple[tuple[str, str], ...]
    joints: tuple[str, ...]
    contacts: tuple[str, ...] = ()
    surface: str = GROUND
    hip_force: bool = False
    reactions: tuple[str, ...] = ()
    _index: Mapping[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        index = {name: i for i, name in enumerate(self.points)}
        named = {n for pair in self.segments for n in pair} | set(self.joints) | set(self.contacts)
        unknown = sorted(named - set(index))
        if unknown or len(index) != len(self.points):
            raise ValueError(f"skeleton of {self.model}: unknown or repeated points {unknown}")
        object.__setattr__(self, "_index", index)

    def index(self, point: str) -> int:
        """The row of ``point`` in a pose's ``points``."""
        return self._index[point]

    @property
    def segment_indices(self) -> tuple[tuple[int, int], ...]:
        """``segments`` as pairs of rows."""
        return tuple((self._index[a], self._index[b]) for a, b in self.segments)


@dataclass(frozen=True)
class Arrow:
    """A force drawn where it acts: ``origin`` (m) and ``force_n`` (N), world frame, 3 each."""

    origin: FloatArray
    force_n: FloatArray


@dataclass(frozen=True)
class SkeletonPose:
    """A skeleton at one state.

    Attributes:
        points: ``(len(layout.points), 3)`` world positions, m.
        surface: ``(2, 3)``: the ends of the ground or belt line, m.
        hip_force: The hip force where it acts (None: the model takes none).
        reactions: The ground reaction on each foot of ``layout.reactions``.
    """

    points: FloatArray
    surface: FloatArray
    hip_force: Arrow | None = None
    reactions: tuple[Arrow, ...] = ()


class Skeleton(Protocol):
    """A model's skeleton: its layout and its pose at a state."""

    @property
    def layout(self) -> SkeletonLayout:
        """What the skeleton is made of."""
        ...

    def pose(self, q: FloatArray, qd: FloatArray, hip_force_x_n: float = 0.0) -> SkeletonPose:
        """The skeleton at the true state ``(q, qd)`` with the fore-aft hip force held, N."""
        ...


def _surface(x_m: float) -> FloatArray:
    """The ground or belt line about ``x_m``."""
    half = GROUND_HALF_LENGTH_M
    return np.array([[x_m - half, 0.0, 0.0], [x_m + half, 0.0, 0.0]])


def _planar(xz: FloatArray) -> FloatArray:
    """Points ``(n, 2)`` of a sagittal plane (x forward, up) in the world, ``(n, 3)``."""
    out = np.zeros((len(xz), 3))
    out[:, 0] = xz[:, 0]
    out[:, 2] = xz[:, 1]
    return out


def _forward(fx_n: float) -> FloatArray:
    return np.array([fx_n, 0.0, 0.0])


class Ssp4Skeleton:
    """ssp4: the stance leg (knee locked) and the swing leg with its foot.

    With the paper's absolute angles (eqs 8-11) and ``R(a) v`` the rotation of ``v`` by ``a``:
    hip ``= R(phi) [0, L]``, stance knee ``= R(phi) [0, l_shank]``, swing knee ``= hip +
    R(theta1) [0, -l_thigh]``, swing ankle ``= knee + R(theta2) [0, -l_shank]``, toe ``= ankle +
    R(thetaA) [0, -l_foot]``. The hip force acts at the hip.
    """

    def __init__(self, model: Ssp4Model) -> None:
        p = model.params
        self._l = (p.l_shank_m + p.l_thigh_m, p.l_shank_m, p.l_thigh_m, p.l_foot_m)
        self.layout = SkeletonLayout(
            model=model.name,
            points=("stance_ankle", "stance_knee", "hip", "swing_knee", "swing_ankle", "swing_toe"),
            segments=(
                ("stance_ankle", "stance_knee"),
                ("stance_knee", "hip"),
                ("hip", "swing_knee"),
                ("swing_knee", "swing_ankle"),
                ("swing_ankle", "swing_toe"),
            ),
            joints=("stance_ankle", "hip", "swing_knee", "swing_ankle"),
            contacts=("stance_ankle",),
            hip_force=True,
        )

    def pose(self, q: FloatArray, qd: FloatArray, hip_force_x_n: float = 0.0) -> SkeletonPose:
        """The pose of eqs 8-11 (``qd`` unused: nothing drawn depends on it)."""
        del qd
        leg, shank, thigh, foot = self._l
        phi, theta1, theta2, theta_a = (float(v) for v in q[:4])

        def down(length: float, angle: float) -> tuple[float, float]:  # R(angle) [0, -length]
            return length * math.sin(angle), -length * math.cos(angle)

        hip = (-leg * math.sin(phi), leg * math.cos(phi))
        stance_knee = (-shank * math.sin(phi), shank * math.cos(phi))
        dx, dz = down(thigh, theta1)
        knee = (hip[0] + dx, hip[1] + dz)
        dx, dz = down(shank, theta2)
        ankle = (knee[0] + dx, knee[1] + dz)
        dx, dz = down(foot, theta_a)
        toe = (ankle[0] + dx, ankle[1] + dz)
        points = _planar(np.array([(0.0, 0.0), stance_knee, hip, knee, ankle, toe]))
        return SkeletonPose(points, _surface(0.0), Arrow(points[2].copy(), _forward(hip_force_x_n)))


# leg7's base frame (x up, y lateral, z forward) in the world (x forward, y left, z up).
_LEG7_BASE = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])


class Leg7Skeleton:
    """leg7: thigh, shank and the foot (ankle, sole under it, toe), from Pinocchio's kinematics.

    The knee is frame 3's origin, the ankle frame 5's, the sole frame 7's (``a1`` below the
    ankle) and the toe the foot's length ahead of the sole along frame 7's z (Table 3's frames,
    ``exo_plant.models.leg7``). The pelvis is fixed: no hip force, no contact.
    """

    def __init__(self, model: Leg7Model) -> None:
        seg = model.segments
        self._model = model.pin_model
        self._data = self._model.createData()
        self._hip_height_m = seg.thigh.length_m + seg.shank.length_m + seg.ankle_height_m
        self._toe = np.array([0.0, 0.0, seg.foot.length_m])
        self.layout = SkeletonLayout(
            model=model.name,
            points=("hip", "knee", "ankle", "sole", "toe"),
            segments=(
                ("hip", "knee"),
                ("knee", "ankle"),
                ("ankle", "sole"),
                ("sole", "toe"),
                ("toe", "ankle"),
            ),
            joints=("hip", "knee", "ankle"),
        )

    def pose(self, q: FloatArray, qd: FloatArray, hip_force_x_n: float = 0.0) -> SkeletonPose:
        """Forward kinematics of Table 3's chain (``qd`` and the hip force unused)."""
        del qd, hip_force_x_n
        pin.forwardKinematics(self._model, self._data, np.asarray(q, dtype=float))
        placements = self._data.oMi
        foot = placements[7]
        base = np.array(
            [
                np.zeros(3),
                placements[3].translation,
                placements[5].translation,
                foot.translation,
                foot.rotation @ self._toe + foot.translation,
            ]
        )
        points = base @ _LEG7_BASE.T
        points[:, 2] += self._hip_height_m
        return SkeletonPose(points, _surface(0.0))


class Walker9Skeleton:
    """walker9: the original model's stick figure, its ten contact points, and the feet's GRF.

    The points are ``CONTACT_POINT_NAMES`` (``Walker9Model.contact_point_positions``); the trunk
    is drawn from the hip to its centre of mass, where the hip force acts (the original input
    ``Fx``). Each foot's ground reaction (heel plus toe, ``Walker9Model.ground_reaction``) is
    drawn at its centre of pressure on the ground, ``x = Mz / Fy``; a foot off the ground has
    none (below ``MIN_LOAD_N``), drawn under its heel-toe midpoint.
    """

    def __init__(self, model: Walker9Model) -> None:
        self._model = model
        segments = [("hip", "trunk_com")]
        for side in ("r", "l"):
            segments += [
                ("hip", f"knee_{side}"),
                (f"knee_{side}", f"ankle_{side}"),
                (f"ankle_{side}", f"heel_{side}"),
                (f"heel_{side}", f"toe_{side}"),
                (f"toe_{side}", f"ankle_{side}"),
            ]
        self._feet = tuple(
            (CONTACT_POINT_NAMES.index(f"heel_{s}"), CONTACT_POINT_NAMES.index(f"toe_{s}"))
            for s in ("r", "l")
        )
        self.layout = SkeletonLayout(
            model=model.name,
            points=CONTACT_POINT_NAMES,
            segments=tuple(segments),
            joints=("hip", "knee_r", "ankle_r", "knee_l", "ankle_l"),
            contacts=("heel_r", "toe_r", "heel_l", "toe_l"),
            hip_force=True,
            reactions=("foot_r", "foot_l"),
        )

    def pose(self, q: FloatArray, qd: FloatArray, hip_force_x_n: float = 0.0) -> SkeletonPose:
        """The contact points' kinematics and the feet's contact forces at ``(q, qd)``."""
        model = self._model
        xy = model.contact_point_positions(q)
        points = _planar(xy)
        grf = model.ground_reaction(q, qd)
        reactions = []
        for side, (heel, toe) in enumerate(self._feet):
            fx, fy, mz = (float(v) for v in grf[3 * side : 3 * side + 3])
            x = mz / fy if fy > MIN_LOAD_N else 0.5 * float(xy[heel, 0] + xy[toe, 0])
            reactions.append(Arrow(np.array([x, 0.0, 0.0]), np.array([fx, 0.0, fy])))
        hip = Arrow(points[0].copy(), _forward(hip_force_x_n))
        return SkeletonPose(points, _surface(float(q[0])), hip, tuple(reactions))


class Prosthesis3Skeleton:
    """prosthesis3: the hip on its vertical slide, thigh and shank to the point foot, the belt.

    With the paper's depth below the hip origin (z down, eq. 30): hip ``(0, q1)``, knee ``(l2
    cos q2, q1 + l2 sin q2)``, foot ``(L_x, L_z)``; the belt's force on the foot
    (``Treadmill.ground_reaction``) is drawn at the foot. The hip force is not the model's
    (its ``F_hip`` is an actuator input): none is drawn.
    """

    def __init__(self, model: Prosthesis3Model) -> None:
        p = model.params
        self._treadmill = model.treadmill
        self._l2, self._l3, self._standoff_m = p.l2_m, p.l3_m, p.treadmill.standoff_m
        self.layout = SkeletonLayout(
            model=model.name,
            points=("hip", "knee", "foot"),
            segments=(("hip", "knee"), ("knee", "foot")),
            joints=("hip", "knee"),
            contacts=("foot",),
            surface=BELT,
            reactions=("foot",),
        )

    def pose(self, q: FloatArray, qd: FloatArray, hip_force_x_n: float = 0.0) -> SkeletonPose:
        """Eq. 30's geometry and the belt's force (eqs 31-32) at ``(q, qd)``."""
        del hip_force_x_n
        q1, q2, q3 = (float(v) for v in q[:3])
        l2, l3, top = self._l2, self._l3, self._standoff_m
        knee = (l2 * math.cos(q2), q1 + l2 * math.sin(q2))
        foot = (knee[0] + l3 * math.cos(q2 + q3), knee[1] + l3 * math.sin(q2 + q3))
        depths = np.array([(0.0, q1), knee, foot])
        points = _planar(np.column_stack((depths[:, 0], top - depths[:, 1])))
        fx, fz = self._treadmill.ground_reaction(q, qd)
        reaction = Arrow(points[2].copy(), np.array([fx, 0.0, fz]))
        return SkeletonPose(points, _surface(0.0), None, (reaction,))


def ssp4_skeleton(model: Model) -> Skeleton:
    """``Ssp4Skeleton`` of an ssp4 model (a ``ModelSpec.skeleton``)."""
    assert isinstance(model, Ssp4Model)
    return Ssp4Skeleton(model)


def leg7_skeleton(model: Model) -> Skeleton:
    """``Leg7Skeleton`` of a leg7 model."""
    assert isinstance(model, Leg7Model)
    return Leg7Skeleton(model)


def walker9_skeleton(model: Model) -> Skeleton:
    """``Walker9Skeleton`` of a walker9 model."""
    assert isinstance(model, Walker9Model)
    return Walker9Skeleton(model)


def prosthesis3_skeleton(model: Model) -> Skeleton:
    """``Prosthesis3Skeleton`` of a prosthesis3 model."""
    assert isinstance(model, Prosthesis3Model)
    return Prosthesis3Skeleton(model)


def make_skeleton(model: Model) -> Skeleton | None:
    """The skeleton of ``model`` (its ``ModelSpec``'s), or None for a model that defines none."""
    build = model_spec(model.name).skeleton
    return None if build is None else build(model)


def next_due_ns(t_ns: int, period_ns: int) -> int:
    """The first multiple of ``period_ns`` after ``t_ns``: when the next skeleton is due.

    A skeleton goes out at the first state at or after each multiple of the period, so its rate
    is the period's on average whatever the control period (a period shorter than the control
    period gives one per state).
    """
    return (t_ns // period_ns + 1) * period_ns
