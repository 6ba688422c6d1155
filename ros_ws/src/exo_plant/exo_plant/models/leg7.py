"""The 7-DOF human lower extremity of Hasan & Dhingra (2022), with joint friction.

Kinematics: the modified Denavit-Hartenberg parameters of Table 3 (Craig's convention, eq. 22:
``T = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)``), one revolute joint each:

====  ================================  ============  ======  =====  =======
 i    joint                              theta_i       d_i     a      alpha
====  ================================  ============  ======  =====  =======
 1    hip abduction/adduction            q1            0       0      0
 2    hip flexion/extension              q2 - pi/2     0       0      -pi/2
 3    hip internal/external rotation     q3            -l1     0      -pi/2
 4    knee flexion/extension             q4            0       0      pi/2
 5    knee internal rotation             q5            -l2     0      -pi/2
 6    ankle dorsiflexion/plantarflexion  q6 - pi/2     0       0      pi/2
 7    ankle pronation/supination         q7            0       a1     -pi/2
====  ================================  ============  ======  =====  =======

Generalized coordinates are the joint angles ``q1..q7`` (rad) of that table. At ``q = 0`` the leg
hangs straight: the base (hip) frame's x axis points up, its z axis (the abduction axis) forward,
y lateral; the knee is ``l1`` and the ankle ``l1 + l2`` below the hip along ``-x``. Gravity is
therefore ``-9.81`` m/s^2 along the base x axis (an upright subject, pelvis fixed).

Choices where the paper is silent (tested in ``tests/test_model_leg7.py``):

* ``l1``, ``l2`` are the thigh and shank lengths; ``a1`` (the offset of the pronation axis below
  the ankle along the shank) is the ankle height ``A_g`` of eq. 15, the only ankle-region length
  the paper defines.
* Segment masses, centre-of-mass distances and inertias come from
  ``exo_plant.models.anthropometry`` (Contini, eqs 1-21; Table 4 by default). Thigh and shank
  centres of mass lie on the segment axis at their distance from the proximal joint; the foot's
  lies ``F_cm`` ahead of the ankle along the foot's long axis (frame 7's z), halfway between
  ankle and sole heights.
* Principal inertias (eqs 19-21) are not assigned to axes in the paper: the smallest one is
  taken about the segment's long axis, the other two about the frame's remaining axes in the
  order printed.
* Friction (eqs 44-46, ``exo_plant.friction``) acts on every joint velocity; it is part of the
  plant only (``with_friction``), never of a controller's model copy.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from exo_core.units import FloatArray
from exo_plant.friction import StribeckFriction
from exo_plant.models.anthropometry import LegSegments, Segment, table4

GRAVITY_M_S2 = 9.81
HALF_PI = math.pi / 2

JOINT_NAMES: tuple[str, ...] = (
    "hip_abduction",
    "hip_flexion",
    "hip_rotation",
    "knee_flexion",
    "knee_rotation",
    "ankle_dorsiflexion",
    "ankle_pronation",
)


def _mdh(alpha: float, a: float, theta_offset: float, d: float) -> pin.SE3:
    """The constant part of one modified-DH transform; the joint adds ``RotZ(q)``."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    rot_x = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    co, so = math.cos(theta_offset), math.sin(theta_offset)
    rot_z = np.array([[co, -so, 0.0], [so, co, 0.0], [0.0, 0.0, 1.0]])
    # RotX(alpha) TransX(a) RotZ(offset) TransZ(d): TransZ(d) commutes with RotZ.
    translation = np.array([a, 0.0, 0.0]) + rot_x @ rot_z @ np.array([0.0, 0.0, d])
    return pin.SE3(rot_x @ rot_z, translation)


def _inertia(segment: Segment, com: tuple[float, float, float], long_axis: int) -> pin.Inertia:
    """Spatial inertia with the smallest principal moment about ``long_axis`` of the frame."""
    moments = sorted(segment.inertia_kg_m2)
    smallest = moments[0]
    others = [m for m in segment.inertia_kg_m2]
    others.remove(smallest)
    diag = [0.0, 0.0, 0.0]
    diag[long_axis] = smallest
    rest = [i for i in range(3) if i != long_axis]
    diag[rest[0]], diag[rest[1]] = others
    return pin.Inertia(segment.mass_kg, np.array(com), np.diag(diag))


class Leg7Model:
    """Pinocchio model of the leg; ``friction`` (plant only) adds ``-T_f(qd)`` to the inputs."""

    name = "leg7"
    joint_names = JOINT_NAMES

    def __init__(
        self,
        segments: LegSegments | None = None,
        friction: StribeckFriction | None = None,
        gravity_m_s2: float = GRAVITY_M_S2,
    ) -> None:
        self.segments = seg = segments if segments is not None else table4()
        self.friction = friction
        l1, l2, a1 = seg.thigh.length_m, seg.shank.length_m, seg.ankle_height_m
        rows = (  # alpha_{i-1}, a_{i-1}, theta offset, d_i  (Table 3)
            (0.0, 0.0, 0.0, 0.0),
            (-HALF_PI, 0.0, -HALF_PI, 0.0),
            (-HALF_PI, 0.0, 0.0, -l1),
            (HALF_PI, 0.0, 0.0, 0.0),
            (-HALF_PI, 0.0, 0.0, -l2),
            (HALF_PI, 0.0, -HALF_PI, 0.0),
            (-HALF_PI, a1, 0.0, 0.0),
        )
        model = pin.Model()
        model.name = "leg7"
        model.gravity = pin.Motion(np.array([-gravity_m_s2, 0.0, 0.0, 0.0, 0.0, 0.0]))
        parent = 0
        joint_ids = []
        for name, (alpha, a, offset, d) in zip(JOINT_NAMES, rows, strict=True):
            parent = model.addJoint(parent, pin.JointModelRZ(), _mdh(alpha, a, offset, d), name)
            joint_ids.append(parent)
        # Frame 3's origin is at the knee with z up the thigh; frame 5's at the ankle, z up the
        # shank; frame 7's a1 below the ankle, z forward along the foot, x down.
        thigh, shank, foot = seg.thigh, seg.shank, seg.foot
        model.appendBodyToJoint(
            joint_ids[2], _inertia(thigh, (0.0, 0.0, l1 - thigh.com_m), 2), pin.SE3.Identity()
        )
        model.appendBodyToJoint(
            joint_ids[4], _inertia(shank, (0.0, 0.0, l2 - shank.com_m), 2), pin.SE3.Identity()
        )
        model.appendBodyToJoint(
            joint_ids[6], _inertia(foot, (-a1 / 2, 0.0, foot.com_m), 2), pin.SE3.Identity()
        )
        self.pin_model = model
        self._data = model.createData()

    @property
    def nq(self) -> int:
        """Seven joints."""
        return 7

    def with_friction(self, friction: StribeckFriction | None) -> Leg7Model:
        """The same leg with (or without) joint friction."""
        return Leg7Model(self.segments, friction, -float(self.pin_model.gravity.linear[0]))

    def friction_torque(self, qd: FloatArray) -> FloatArray:
        """Friction opposing the joint velocities (zero without friction)."""
        if self.friction is None:
            return np.zeros(7)
        return self.friction.torque(qd)

    def acceleration(
        self, q: FloatArray, qd: FloatArray, u: FloatArray, hip_force_x_n: float = 0.0
    ) -> FloatArray:
        """ABA with friction; the pelvis is fixed, so a hip force does nothing here."""
        del hip_force_x_n
        tau = u - self.friction_torque(qd) if self.friction is not None else u
        return np.asarray(pin.aba(self.pin_model, self._data, q, qd, tau)).copy()

    def internal_state(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``[q, qd]``: Pinocchio's coordinates are the paper's."""
        return np.concatenate((q, qd))

    def generalized_state(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Split ``[q, qd]``."""
        return x[:7].copy(), x[7:].copy()

    def rhs(self, u: FloatArray, hip_force_x_n: float) -> Callable[[FloatArray], FloatArray]:
        """``xdot`` with ``u`` held; friction is evaluated at every stage."""
        del hip_force_x_n
        model, data, aba = self.pin_model, self._data, pin.aba
        friction = self.friction

        if friction is None:

            def f(x: FloatArray) -> FloatArray:
                v = x[7:]
                return np.concatenate((v, aba(model, data, x[:7], v, u)))

            return f

        def f_friction(x: FloatArray) -> FloatArray:
            v = x[7:]
            return np.concatenate((v, aba(model, data, x[:7], v, u - friction.torque(v))))

        return f_friction

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """RNEA (plus friction when this is a plant model with friction)."""
        tau = np.asarray(pin.rnea(self.pin_model, self._data, q, qd, qdd)).copy()
        if self.friction is not None:
            tau = tau + self.friction.torque(qd)
        return tau

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """Joint-space inertia (CRBA, symmetrized)."""
        m = pin.crba(self.pin_model, self._data, q)
        return np.asarray(np.triu(m) + np.triu(m, 1).T)

    def linearize(
        self, q: FloatArray, qd: FloatArray, u: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``A, B`` from Pinocchio's ABA derivatives.

        Friction, if any, is left out: near the breakaway it has no useful derivative.
        """
        f_q, f_v, f_tau = pin.computeABADerivatives(self.pin_model, self._data, q, qd, u)
        f_tau = np.triu(f_tau) + np.triu(f_tau, 1).T
        a = np.zeros((14, 14))
        a[:7, 7:] = np.eye(7)
        a[7:, :7] = f_q
        a[7:, 7:] = f_v
        b = np.zeros((14, 7))
        b[7:, :] = f_tau
        return a, b

    def energy(self, q: FloatArray, qd: FloatArray) -> tuple[float, float]:
        """Kinetic and potential energy, J (potential zero at the hip's height)."""
        kinetic = pin.computeKineticEnergy(self.pin_model, self._data, q, qd)
        potential = pin.computePotentialEnergy(self.pin_model, self._data, q)
        return float(kinetic), float(potential)

    def joint_positions(self, q: FloatArray) -> FloatArray:
        """Origins of the seven joint frames in the hip frame, shape ``(7, 3)``, m."""
        pin.forwardKinematics(self.pin_model, self._data, q)
        return np.array([self._data.oMi[i].translation for i in range(1, 8)])


def with_paper_friction(
    model: Leg7Model, q_ref: FloatArray, qd_ref: FloatArray, qdd_ref: FloatArray
) -> Leg7Model:
    """The plant's leg: friction from the peak |torque| of each joint along the reference.

    The paper takes the peaks from frictionless inverse dynamics along the trajectory, then
    ``T_c = 0.1``, ``T_brk = 0.15`` of each peak, ``f = 0.1`` N m s/rad, ``w_brk = 0.01`` rad/s.
    """
    bare = model.with_friction(None)
    torques = np.array(
        [bare.inverse_dynamics(q, v, a) for q, v, a in zip(q_ref, qd_ref, qdd_ref, strict=True)]
    )
    return model.with_friction(StribeckFriction.from_peak_torques(np.abs(torques).max(axis=0)))
