"""The 3-DOF prosthesis test robot of Khademi et al. (2018) with a regenerative knee.

Generalized coordinates (Section VI-A, Fig. 2), all in the sagittal plane:

* ``q1`` vertical hip displacement, m, positive DOWN (the paper's z axis points down);
* ``q2`` thigh angle, rad, from the forward horizontal towards down: ``pi/2`` = thigh vertical,
  ``q2 < pi/2`` puts the knee in front of the hip (hip flexion);
* ``q3`` knee angle, rad, relative to the thigh, positive = flexion (the shank rotates back);
  ``q3 < 0`` is hyperextension (the constraint ``q3 >= rho3 = -2.3 deg`` of Section VI-C).

With that, the foot (point foot at the end of the shank) is at ``L_z = q1 + l2 sin q2 +
l3 sin(q2 + q3)`` below the hip origin (eq. 30) and ``L_x = l2 cos q2 + l3 cos(q2 + q3)`` ahead
of it. The Pinocchio model is built in a z-up world frame: a prismatic joint along ``-z`` and
two revolute joints about ``+y`` (a rotation ``q`` about ``+y`` turns a link's local ``x`` axis to
``(cos q, 0, -sin q)``), so Pinocchio's coordinates are the paper's.

Dynamics (eqs 1-4), with the masses, lengths and inertias of Table I:

    M(q) qdd + C(q, qd) qd + R(qd) + g(q) + T_e = u

* ``M`` includes the knee drive's reflected rotor inertia ``m3 n3^2`` on ``M33`` (Pinocchio's
  armature), eq. 4;
* ``R``: Coulomb friction ``f`` on link 1, smoothed as ``f tanh(qd1 / V_COULOMB)`` with
  ``V_COULOMB = 0.01`` m/s (a discontinuous sign cannot be integrated; 0.01 m/s is the paper's
  own velocity scale ``v0`` of eq. 31), viscous ``b2`` on link 2, ``b3 n3^2`` on the knee;
* ``T_e`` (eq. 29) is the treadmill's ground reaction (``exo_plant.models.treadmill``);
* ``u = [F_hip (N), tau_thigh (N m), u3]``: the two upper joints are driven directly; the knee
  is semi-active (``exo_plant.models.knee_drive``): its torque comes from the ultracapacitor
  through the modulation ratio ``r3`` and the back-emf acts as the damping ``a^2/R qd3``.

The integrator state is ``[q (3), qd (3), y, e_mech, e_loss, e_backup]``: ``y`` the capacitor
charge (C), then three energy integrals (J) kept only to check the energy balance: the work the
knee drive does on the link (``int tau_m qd3 dt``), the resistive loss (``int R i^2 dt``) and
the energy drawn from the backup supply. Interpretations, each tested in
``tests/test_model_prosthesis3.py``: ``I2z``, ``I3z`` are about the segment's centre of mass;
``c2`` (Table I's "joint 1 to link 2 CG") is the hip-to-thigh-CG distance and ``c3`` the
knee-to-shank-CG distance, both along the segment.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pinocchio as pin

from exo_core.errors import ParameterError
from exo_core.units import FloatArray
from exo_plant.models.knee_drive import KneeDrive, KneeDriveParams
from exo_plant.models.treadmill import Treadmill, TreadmillParams
from exo_plant.sensors import GroundReaction, KneeEnergy

GRAVITY_M_S2 = 9.81
V_COULOMB_M_S = 0.01  # m/s: smoothing of link 1's Coulomb friction
JOINT_NAMES: tuple[str, ...] = ("hip_vertical", "thigh", "knee")
N_STATE = 10  # q, qd, charge, three energy integrals


@dataclass(frozen=True)
class Prosthesis3Params:
    """Table I of the paper (manipulator part); the treadmill and the knee drive have their own."""

    m1_kg: float = 40.6
    m2_kg: float = 8.57
    m3_kg: float = 2.29
    l2_m: float = 0.425  # thigh length
    l3_m: float = 0.527  # shank length
    c2_m: float = 0.09  # hip to thigh centre of mass
    c3_m: float = 0.32  # knee to shank centre of mass
    i2_kg_m2: float = 0.435  # thigh, about its centre of mass
    i3_kg_m2: float = 0.0618  # shank, about its centre of mass
    coulomb1_n: float = 83.3  # link 1 Coulomb friction
    b2_n_m_s: float = 9.75  # link 2 viscous damping
    treadmill: TreadmillParams = field(default_factory=TreadmillParams)
    drive: KneeDriveParams = field(default_factory=KneeDriveParams)

    def __post_init__(self) -> None:
        for name in ("m1_kg", "m2_kg", "m3_kg", "l2_m", "l3_m", "i2_kg_m2", "i3_kg_m2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, value, "must be finite and > 0")
        for name in ("c2_m", "c3_m", "coulomb1_n", "b2_n_m_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, value, "must be finite and >= 0")

    def scaled(self, mass_scale: float) -> Prosthesis3Params:
        """The same robot with every link mass and inertia multiplied by ``mass_scale``."""
        return replace(
            self,
            m1_kg=self.m1_kg * mass_scale,
            m2_kg=self.m2_kg * mass_scale,
            m3_kg=self.m3_kg * mass_scale,
            i2_kg_m2=self.i2_kg_m2 * mass_scale,
            i3_kg_m2=self.i3_kg_m2 * mass_scale,
        )


def _planar_inertia(mass_kg: float, com_x_m: float, i_kg_m2: float) -> pin.Inertia:
    """A link along its local x axis rotating about y: ``i`` about the CoM on every axis."""
    return pin.Inertia(mass_kg, np.array([com_x_m, 0.0, 0.0]), np.eye(3) * i_kg_m2)


class ClosedForm:
    """``M(q)``, the Coriolis terms and ``g(q)`` of the robot in closed form (scalar math).

    The same rigid body as the Pinocchio model (``tests/test_model_prosthesis3.py`` checks them
    against each other to rounding); the integrator and the impedance law call this form
    because a 3-DOF closed form in plain floats is several times cheaper per call than
    Pinocchio's algorithms through their Python bindings, and the prosthesis runs at 20 kHz.
    With ``P2 = m2 c2 s2 + m3 (l2 s2 + c3 s23)``, ``P3 = m3 c3 s23``, ``h = m3 l2 c3 sin q3``:

        M11 = mt = m1 + m2 + m3
        M12 = m2 c2 cos q2 + m3 (l2 cos q2 + c3 cos(q2 + q3)),   M13 = m3 c3 cos(q2 + q3)
        M22 = I2 + m2 c2^2 + I3 + m3 (l2^2 + c3^2 + 2 l2 c3 cos q3)
        M23 = I3 + m3 (c3^2 + l2 c3 cos q3),                    M33 = I3 + m3 c3^2 + J_rotor
        g = -9.81 [mt, m2 c2 c2 + m3 (l2 c2 + c3 c23), m3 c3 c23]     (z points down)

    and ``C`` from the Christoffel symbols of ``M``, so ``M_dot - 2 C`` is skew-symmetric.
    """

    def __init__(self, p: Prosthesis3Params, rotor_kg_m2: float) -> None:
        self.mt = p.m1_kg + p.m2_kg + p.m3_kg
        self.m2c2 = p.m2_kg * p.c2_m
        self.m3 = p.m3_kg
        self.l2, self.c3 = p.l2_m, p.c3_m
        self.m3l2 = p.m3_kg * p.l2_m
        self.m3c3 = p.m3_kg * p.c3_m
        self.h0 = p.m3_kg * p.l2_m * p.c3_m
        self.m22 = p.i2_kg_m2 + p.m2_kg * p.c2_m**2 + p.i3_kg_m2 + p.m3_kg * (p.l2_m**2 + p.c3_m**2)
        self.m23 = p.i3_kg_m2 + p.m3_kg * p.c3_m**2
        self.m33 = self.m23 + rotor_kg_m2

    def terms(self, q2: Any, q3: Any, lib: Any = math) -> tuple[Any, ...]:
        """``(M12, M13, M22, M23, P2, P3, h, G2, G3)``; ``g = -9.81 [mt, G2, G3]``.

        Floats with ``lib=math``; arrays of configurations with ``lib=numpy``.
        """
        s2, c2 = lib.sin(q2), lib.cos(q2)
        s23, c23 = lib.sin(q2 + q3), lib.cos(q2 + q3)
        cos3 = lib.cos(q3)
        m13 = self.m3c3 * c23
        m12 = self.m2c2 * c2 + self.m3l2 * c2 + m13
        p3 = self.m3c3 * s23
        p2 = self.m2c2 * s2 + self.m3l2 * s2 + p3
        h = self.h0 * lib.sin(q3)
        return (
            m12,
            m13,
            self.m22 + 2.0 * self.h0 * cos3,
            self.m23 + self.h0 * cos3,
            p2,
            p3,
            h,
            m12,
            m13,
        )

    def inverse_dynamics_many(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """``M qdd + C qd + g`` for rows of states (no friction), vectorized."""
        m12, m13, m22, m23, p2, p3, h, g2, g3 = self.terms(q[:, 1], q[:, 2], np)
        d2, d3 = qd[:, 1], qd[:, 2]
        a1, a2, a3 = qdd[:, 0], qdd[:, 1], qdd[:, 2]
        g = GRAVITY_M_S2
        return np.column_stack(
            (
                self.mt * a1
                + m12 * a2
                + m13 * a3
                - p2 * d2 * d2
                - p3 * d3 * (2.0 * d2 + d3)
                - g * self.mt,
                m12 * a1 + m22 * a2 + m23 * a3 - h * (2.0 * d2 * d3 + d3 * d3) - g * g2,
                m13 * a1 + m23 * a2 + self.m33 * a3 + h * d2 * d2 - g * g3,
            )
        )

    def passivity_terms(
        self, q2: float, q3: float, qd: FloatArray, v: FloatArray, a: FloatArray
    ) -> tuple[float, float, float]:
        """``M(q) a + C(q, qd) v + g(q)``, the model part of eq. 9, in floats."""
        return self.passivity_parts(
            q2,
            q3,
            float(qd[1]),
            float(qd[2]),
            float(v[1]),
            float(v[2]),
            float(a[0]),
            float(a[1]),
            float(a[2]),
        )

    def passivity_parts(
        self,
        q2: Any,
        q3: Any,
        d2: Any,
        d3: Any,
        v2: Any,
        v3: Any,
        a1: Any,
        a2: Any,
        a3: Any,
        lib: Any = math,
    ) -> tuple[Any, Any, Any]:
        """``passivity_terms`` by components: floats (``lib=math``) or arrays (``lib=numpy``)."""
        m12, m13, m22, m23, p2, p3, h, g2, g3 = self.terms(q2, q3, lib)
        g = GRAVITY_M_S2
        return (
            self.mt * a1
            + m12 * a2
            + m13 * a3
            - (p2 * d2 + p3 * d3) * v2
            - p3 * (d2 + d3) * v3
            - g * self.mt,
            m12 * a1 + m22 * a2 + m23 * a3 - h * d3 * v2 - h * (d2 + d3) * v3 - g * g2,
            m13 * a1 + m23 * a2 + self.m33 * a3 + h * d2 * v2 - g * g3,
        )

    def mass_matrix(self, q2: float, q3: float) -> FloatArray:
        """``M(q)``."""
        m12, m13, m22, m23, *_ = self.terms(q2, q3)
        return np.array([[self.mt, m12, m13], [m12, m22, m23], [m13, m23, self.m33]])

    def coriolis_matrix(self, q2: float, q3: float, qd: FloatArray) -> FloatArray:
        """``C(q, qd)`` of the Christoffel symbols."""
        *_, p2, p3, h, _, _ = self.terms(q2, q3)
        d1, d2, d3 = float(qd[0]), float(qd[1]), float(qd[2])
        del d1
        return np.array(
            [
                [0.0, -p2 * d2 - p3 * d3, -p3 * (d2 + d3)],
                [0.0, -h * d3, -h * (d2 + d3)],
                [0.0, h * d2, 0.0],
            ]
        )

    def gravity(self, q2: float, q3: float) -> FloatArray:
        """``g(q)`` (left-hand side)."""
        *_, g2, g3 = self.terms(q2, q3)
        return -GRAVITY_M_S2 * np.array([self.mt, g2, g3])

    def acceleration(self, q2: float, q3: float, qd: FloatArray, tau: FloatArray) -> FloatArray:
        """``qdd = M^-1 (tau - C qd - g)``."""
        return np.array(
            self.solve(
                q2, q3, float(qd[1]), float(qd[2]), float(tau[0]), float(tau[1]), float(tau[2])
            )
        )

    def solve(
        self, q2: Any, q3: Any, d2: Any, d3: Any, t1: Any, t2: Any, t3: Any, lib: Any = math
    ) -> tuple[Any, Any, Any]:
        """``qdd`` for joint forces ``t`` by a 3x3 LDL^T solve (``qd1`` plays no part).

        Floats with ``lib=math``; arrays of states with ``lib=numpy``.
        """
        m12, m13, m22, m23, p2, p3, h, g2, g3 = self.terms(q2, q3, lib)
        g = GRAVITY_M_S2
        b1 = t1 + p2 * d2 * d2 + 2.0 * p3 * d2 * d3 + p3 * d3 * d3 + g * self.mt
        b2 = t2 + h * (2.0 * d2 * d3 + d3 * d3) + g * g2
        b3 = t3 - h * d2 * d2 + g * g3
        # LDL^T of the symmetric positive definite M.
        dd1 = self.mt
        l21, l31 = m12 / dd1, m13 / dd1
        dd2 = m22 - l21 * m12
        l32 = (m23 - l31 * m12) / dd2
        dd3 = self.m33 - l31 * m13 - l32 * l32 * dd2
        y2 = b2 - l21 * b1
        y3 = b3 - l31 * b1 - l32 * y2
        x3 = y3 / dd3
        x2 = y2 / dd2 - l32 * x3
        x1 = b1 / dd1 - l21 * x2 - l31 * x3
        return x1, x2, x3


class Prosthesis3Model:
    """Pinocchio model of the test robot with the treadmill and the regenerative knee."""

    name = "prosthesis3"
    joint_names = JOINT_NAMES
    # The plant's effort limit applies to the thigh; the hip force may be 10 times as large in
    # newtons; the knee is limited by |r3| <= 1 in the drive, not by clipping.
    effort_limit_factors = (10.0, 4.0, math.inf)

    def __init__(self, params: Prosthesis3Params | None = None) -> None:
        self.params = p = params if params is not None else Prosthesis3Params()
        self.treadmill = Treadmill(p.treadmill, p.l2_m, p.l3_m)
        self.drive = KneeDrive(p.drive)
        model = pin.Model()
        model.name = "prosthesis3"
        model.gravity = pin.Motion(np.array([0.0, 0.0, -GRAVITY_M_S2, 0.0, 0.0, 0.0]))
        j1 = model.addJoint(
            0,
            pin.JointModelPrismaticUnaligned(np.array([0.0, 0.0, -1.0])),
            pin.SE3.Identity(),
            "q1",
        )
        model.appendBodyToJoint(
            j1, pin.Inertia(p.m1_kg, np.zeros(3), np.zeros((3, 3))), pin.SE3.Identity()
        )
        j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3.Identity(), "q2")
        model.appendBodyToJoint(
            j2, _planar_inertia(p.m2_kg, p.c2_m, p.i2_kg_m2), pin.SE3.Identity()
        )
        knee = pin.SE3(np.eye(3), np.array([p.l2_m, 0.0, 0.0]))
        j3 = model.addJoint(j2, pin.JointModelRY(), knee, "q3")
        model.appendBodyToJoint(
            j3, _planar_inertia(p.m3_kg, p.c3_m, p.i3_kg_m2), pin.SE3.Identity()
        )
        model.armature = np.array([0.0, 0.0, self.drive.reflected_inertia_kg_m2])
        self.pin_model = model
        self._data = model.createData()
        self.closed_form = ClosedForm(p, self.drive.reflected_inertia_kg_m2)
        d = p.drive
        self._damping = np.array([0.0, p.b2_n_m_s, d.b_motor_n_m_s * d.gear_ratio**2])

    @property
    def nq(self) -> int:
        """Three joints."""
        return 3

    def static_foot_depth_m(self) -> float:
        """How deep the foot sinks into the belt to carry the robot's weight, m."""
        p = self.params
        return (p.m1_kg + p.m2_kg + p.m3_kg) * GRAVITY_M_S2 / p.treadmill.stiffness_n_m

    def with_capacitor_voltage(self, volts: float) -> Prosthesis3Model:
        """The same robot with the capacitor charged to ``volts`` at t = 0."""
        drive = replace(self.params.drive, initial_voltage_v=volts)
        return Prosthesis3Model(replace(self.params, drive=drive))

    # -- the rigid body with friction (no ground, no electrics) -------------------------------
    def friction(self, qd: FloatArray) -> FloatArray:
        """``R(qd)`` of eq. 4 without the back-emf term: Coulomb on q1, viscous on q2 and q3."""
        return np.array(self.friction_parts(float(qd[0]), float(qd[1]), float(qd[2])))

    def friction_parts(self, d1: float, d2: float, d3: float) -> tuple[float, float, float]:
        """``friction`` of the velocities ``(d1, d2, d3)``, in floats."""
        return (
            self.params.coulomb1_n * math.tanh(d1 / V_COULOMB_M_S),
            float(self._damping[1]) * d2,
            float(self._damping[2]) * d3,
        )

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """``M(q)`` of eq. 4, with the knee rotor (closed form; equal to Pinocchio's CRBA)."""
        return self.closed_form.mass_matrix(float(q[1]), float(q[2]))

    def coriolis_matrix(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``C(q, qd)`` with ``M_dot - 2 C`` skew-symmetric (what passivity-based control needs)."""
        return self.closed_form.coriolis_matrix(float(q[1]), float(q[2]), qd)

    def gravity(self, q: FloatArray) -> FloatArray:
        """``g(q)`` of eq. 1 (left-hand side)."""
        return self.closed_form.gravity(float(q[1]), float(q[2]))

    def acceleration(
        self, q: FloatArray, qd: FloatArray, u: FloatArray, hip_force_x_n: float = 0.0
    ) -> FloatArray:
        """``qdd`` with ``u`` the generalized forces at the joints (knee: the drive's net torque).

        The ground reaction acts; a fore-aft hip force does not (the hip slides vertically).
        """
        del hip_force_x_n
        t_e = self.treadmill.generalized_force(q, qd)[0]
        return self.closed_form.acceleration(
            float(q[1]), float(q[2]), qd, u - self.friction(qd) - t_e
        )

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """Joint forces for ``qdd`` off the ground, friction included (closed form)."""
        q2, q3 = float(q[1]), float(q[2])
        cf = self.closed_form
        tau: FloatArray = (
            cf.mass_matrix(q2, q3) @ qdd
            + cf.coriolis_matrix(q2, q3, qd) @ qd
            + cf.gravity(q2, q3)
            + self.friction(qd)
        )
        return tau

    def inverse_dynamics_many(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """``inverse_dynamics`` for rows of states at once."""
        p = self.params
        fr = np.column_stack(
            (
                p.coulomb1_n * np.tanh(qd[:, 0] / V_COULOMB_M_S),
                self._damping[1] * qd[:, 1],
                self._damping[2] * qd[:, 2],
            )
        )
        out: FloatArray = self.closed_form.inverse_dynamics_many(q, qd, qdd) + fr
        return out

    def linearize(
        self, q: FloatArray, qd: FloatArray, u: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``A, B`` of the rigid body with ground and friction, by central differences."""
        x0 = np.concatenate((q, qd))
        eps = 1e-6

        def f(x: FloatArray, uu: FloatArray) -> FloatArray:
            return np.concatenate((x[3:], self.acceleration(x[:3], x[3:], uu)))

        a = np.zeros((6, 6))
        for i in range(6):
            dx = np.zeros(6)
            dx[i] = eps
            a[:, i] = (f(x0 + dx, u) - f(x0 - dx, u)) / (2 * eps)
        b = np.zeros((6, 3))
        for i in range(3):
            du = np.zeros(3)
            du[i] = eps
            b[:, i] = (f(x0, u + du) - f(x0, u - du)) / (2 * eps)
        return a, b

    def energy(self, q: FloatArray, qd: FloatArray) -> tuple[float, float]:
        """Kinetic (with the rotor) and potential energy, J; potential zero at the hip origin."""
        # Pinocchio's kinetic energy includes the armature (the rotor's 1/2 m3 n3^2 qd3^2).
        kinetic = pin.computeKineticEnergy(self.pin_model, self._data, q, qd)
        potential = pin.computePotentialEnergy(self.pin_model, self._data, q)
        return float(kinetic), float(potential)

    # -- the plant: rigid body + ground + knee drive + capacitor ------------------------------
    def internal_state(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``[q, qd, y0, 0, 0, 0]`` with the capacitor at its initial charge."""
        return np.concatenate((q, qd, [self.drive.initial_charge_c, 0.0, 0.0, 0.0]))

    def generalized_state(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(q, qd)`` of ``x``."""
        return x[:3].copy(), x[3:6].copy()

    def drive_input(self, u: FloatArray, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The physical input held over one period, and the efforts it realises.

        ``u`` is the commanded ``[F_hip, tau_thigh, u3]``; the knee's ``u3`` (eq. 5) becomes the
        modulation ratio ``r3`` (eq. 6) at the capacitor voltage of ``x``, limited to
        ``|r3| <= 1``. Returns ``([F_hip, tau_thigh, r3, supply_v], [F_hip, tau_thigh, u3_real])``
        with ``supply_v`` the voltage the drive runs on (the capacitor's, or the backup's).
        """
        r3, supply_v, u3 = self.drive.modulation(float(u[2]), float(x[6]))
        return np.array([u[0], u[1], r3, supply_v]), np.array([u[0], u[1], u3])

    compiled_integrators: tuple[str, ...] = ("rk4",)
    """The integrators a plant steps in compiled form (``compiled_step``) rather than by ``rhs``."""

    def compiled_step(
        self, integrator: str
    ) -> Callable[[FloatArray, FloatArray, float, float, int], FloatArray]:
        """``step(x, drive_input, hip_force_x_n, h, steps) -> x``: ``prosthesis3_kernel``'s RK4.

        The same formulas as ``rhs`` in scalars, compiled; equal to RK4 on ``rhs`` to rounding
        (``test_prosthesis3_kernel``).
        """
        from exo_plant.models import prosthesis3_kernel

        if integrator not in self.compiled_integrators:
            raise ParameterError(
                "integrator", integrator, f"prosthesis3 has compiled {self.compiled_integrators}"
            )
        return prosthesis3_kernel.compiled_step(self)

    def rhs(self, u: FloatArray, hip_force_x_n: float) -> Callable[[FloatArray], FloatArray]:
        """``xdot`` with the drive input ``[F_hip, tau_thigh, r3, supply_v]`` held.

        ``supply_v = 0`` runs the knee from the capacitor; ``> 0`` from the backup supply at
        that voltage, with the capacitor bypassed.
        """
        del hip_force_x_n
        solve = self.closed_form.solve
        treadmill, drive = self.treadmill, self.drive
        f_hip, tau_thigh, r3, supply_v = (float(v) for v in u)
        capacitance = drive.params.capacitance_f
        a_t, res = drive.torque_constant, drive.resistance_ohm
        coulomb, b2, b3 = self.params.coulomb1_n, float(self._damping[1]), float(self._damping[2])
        backup = supply_v > 0.0

        def f(x: FloatArray) -> FloatArray:
            q1, q2, q3, d1, d2, d3, charge = x[:7].tolist()
            volts = supply_v if backup else charge / capacitance
            current = (r3 * volts - a_t * d3) / res
            tau_m = a_t * current
            t1, t2, t3 = treadmill.generalized_scalar(q1, q2, q3, d2, d3)
            a1, a2, a3 = solve(
                q2,
                q3,
                d2,
                d3,
                f_hip - coulomb * math.tanh(d1 / V_COULOMB_M_S) - t1,
                tau_thigh - b2 * d2 - t2,
                tau_m - b3 * d3 - t3,
            )
            return np.array(
                (
                    d1,
                    d2,
                    d3,
                    a1,
                    a2,
                    a3,
                    0.0 if backup else -r3 * current,
                    tau_m * d3,
                    res * current * current,
                    r3 * supply_v * current if backup else 0.0,
                )
            )

        return f

    def sensors(self, x: FloatArray) -> tuple[GroundReaction, KneeEnergy]:
        """What the plant measures besides the joints: the belt's force, the knee's energy.

        The ground reaction is the belt's force on the foot (N, x forward, z up); the knee's
        record holds the capacitor (V, C, J) and the energy integrals of the state.
        """
        q, qd = x[:3], x[3:6]
        fx, fz = self.treadmill.ground_reaction(q, qd)
        charge = float(x[6])
        c = self.drive.params.capacitance_f
        return GroundReaction(fx, fz), KneeEnergy(
            capacitor_v=charge / c,
            capacitor_c=charge,
            capacitor_j=0.5 * charge * charge / c,
            e_mech_j=float(x[7]),
            e_loss_j=float(x[8]),
            e_backup_j=float(x[9]),
        )


@dataclass(frozen=True)
class TrackingBudget:
    """What exact tracking of a reference costs the knee's capacitor (``tracking_budget``).

    Attributes:
        knee_work_j: Work of the knee drive on the link, ``int tau3 qd3 dt``, J.
        stance_work_j: The part of it while the belt carries the foot, J.
        swing_work_j: The rest, J.
        copper_loss_j: ``int R i^2 dt`` with the current ``i = tau3 / a`` the torque needs, J.
        capacitor_j: The capacitor's change, ``-(knee_work_j + copper_loss_j)`` (eq. 19), J.
        peak_grf_n: Largest belt force on the foot, N.
    """

    knee_work_j: float
    stance_work_j: float
    swing_work_j: float
    copper_loss_j: float
    capacitor_j: float
    peak_grf_n: float


def tracking_budget(
    model: Prosthesis3Model, reference: Any, t_start_s: float, duration_s: float, n: int = 4001
) -> TrackingBudget:
    """The knee's energy budget if it followed ``reference`` exactly over a time window.

    Inverse dynamics along the reference (``inverse_dynamics_many``, rotor inertia and friction
    included) plus the belt's ``T_e`` at the reference state give the knee torque ``tau3``;
    the drive then needs the current ``tau3 / a`` (``a = alpha n``). It bounds what any
    controller that tracks closely can do: ``capacitor_j < 0`` means no such setting charges
    the capacitor, whatever its gains. Trapezoidal rule on ``n`` samples.

    Args:
        model: The robot (its treadmill and drive).
        reference: Anything with ``sample_many(t)`` returning ``q, qd, qdd`` rows.
        t_start_s: Start of the window, s.
        duration_s: Its length, s.
        n: Samples.
    """
    t = np.linspace(t_start_s, t_start_s + duration_s, n)
    s = reference.sample_many(t)
    tau = model.inverse_dynamics_many(s.q, s.qd, s.qdd)
    _, _, t3, _, fz = model.treadmill.generalized_parts(
        s.q[:, 0], s.q[:, 1], s.q[:, 2], s.qd[:, 1], s.qd[:, 2], np
    )
    knee = tau[:, 2] + t3
    power = knee * s.qd[:, 2]
    loss = model.drive.resistance_ohm * (knee / model.drive.torque_constant) ** 2
    stance = np.asarray(fz) > 0.0
    work = float(np.trapezoid(power, t))
    stance_work = float(np.trapezoid(np.where(stance, power, 0.0), t))
    copper = float(np.trapezoid(loss, t))
    return TrackingBudget(
        knee_work_j=work,
        stance_work_j=stance_work,
        swing_work_j=work - stance_work,
        copper_loss_j=copper,
        capacitor_j=-(work + copper),
        peak_grf_n=float(np.max(fz)),
    )
