"""The 4-DOF single-support-phase gait model of Gupta et al. (``gupta_lqr_weights_nsga2_ssp4``).

Generalized coordinates (the paper's, eqs 1-11), all ABSOLUTE segment angles in the sagittal
plane, rad, counter-clockwise positive about +z, with x forward (walking direction) and y up:

* ``phi``     stance-leg angle: the stance leg (ankle to hip, knee locked) is the vector
  ``[0, L]`` rotated by ``phi``, so ``phi > 0`` leans the hip BEHIND the stance ankle (eq. 8).
* ``theta1``  swing-thigh angle: the thigh vector ``[0, -l_thigh]`` rotated by ``theta1``, so
  ``theta1 > 0`` swings the knee forward (hip flexion with an upright trunk) (eq. 9).
* ``theta2``  swing-shank angle, same convention as the thigh (eq. 10).
* ``thetaA``  swing-foot angle: the foot vector is ``[0, -l_foot]`` rotated by ``thetaA``, so a foot
  at right angles to a vertical shank has ``thetaA = pi/2`` (eq. 11's matrix is a rotation by
  ``thetaA - theta2 - pi/2`` relative to the shank).

Inputs ``u`` are the generalized forces conjugate to these coordinates (eq. 13), N m; the model is
fully actuated as in the paper (``B = [0; H^-1]``, eq. 16). Damping is the paper's linear form
``R_i = -c_i qdot_i`` on the generalized coordinates (eq. 13).

Choices where the paper is silent (each tested in ``exo_plant/test/test_model_ssp4.py``):

* Masses and lengths are Table I ("Casey"); the stance leg carries shank and thigh at their
  midpoints (eqs 2-3) and the upper body (43 kg) as a POINT MASS at the hip (eq. 4 places its
  centre of mass there; no inertia is given). The stance foot (eq. 1) sits at the fixed origin and
  stores no energy, so it is left out.
* Segment inertias about the centre of mass are uniform slender rods, ``m l^2 / 12`` (the paper
  gives none).
* Damping coefficients are not given; ``c_i = 0.5`` N m s/rad on every coordinate by default.
* The fore-aft hip force ``f_hip`` (N, world x) acts at the hip, the top of the stance leg, and
  enters as ``J_hip(q)^T [f_hip, 0]``.

Implementation: Pinocchio holds the chain with RELATIVE revolute joints (stance ankle, hip, knee,
ankle). Relative and absolute coordinates are related by the constant map
``q_rel = D q + [0, 0, 0, -pi/2]``; with ``D`` lower bidiagonal, ``M = D^T M_rel D`` and
``u_rel = D^-T u``, so the paper's coordinates cost two small matrix products per call.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields, replace

import numpy as np
import pinocchio as pin

from exo_core.errors import ParameterError
from exo_core.units import FloatArray

GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class Ssp4Params:
    """Physical parameters of the SSP model: Table I of the paper, SI units."""

    m_thigh_kg: float = 10.5
    m_shank_kg: float = 2.8
    m_foot_kg: float = 1.0
    m_upper_body_kg: float = 43.0
    l_thigh_m: float = 0.45
    l_shank_m: float = 0.45
    l_foot_m: float = 0.15
    damping_n_m_s: tuple[float, float, float, float] = (0.5, 0.5, 0.5, 0.5)
    gravity_m_s2: float = GRAVITY_M_S2

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "damping_n_m_s":
                if len(value) != 4 or any(not math.isfinite(c) or c < 0.0 for c in value):
                    raise ParameterError(f.name, value, "must be 4 finite values >= 0")
            elif f.name == "gravity_m_s2":
                if not math.isfinite(value) or value < 0.0:
                    raise ParameterError(f.name, value, "must be finite and >= 0")
            elif not (math.isfinite(value) and value > 0.0):
                raise ParameterError(f.name, value, "must be finite and > 0")

    def scaled(self, mass_scale: float) -> Ssp4Params:
        """A copy with every mass multiplied by ``mass_scale`` (controller model mismatch)."""
        return replace(
            self,
            m_thigh_kg=self.m_thigh_kg * mass_scale,
            m_shank_kg=self.m_shank_kg * mass_scale,
            m_foot_kg=self.m_foot_kg * mass_scale,
            m_upper_body_kg=self.m_upper_body_kg * mass_scale,
        )


def _rod(mass: float, com: tuple[float, float], length: float) -> pin.Inertia:
    """Planar segment inertia: mass at ``com`` (joint frame), uniform rod about z."""
    izz = mass * length**2 / 12.0
    return pin.Inertia(mass, np.array([com[0], com[1], 0.0]), np.diag([izz, izz, izz]))


def _translation(x: float, y: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, 0.0]))


class Ssp4Model:
    """The paper's model in its own (absolute) coordinates; see the module docstring."""

    name = "ssp4"
    joint_names: tuple[str, ...] = (
        "phi_stance_leg",
        "theta1_swing_thigh",
        "theta2_swing_shank",
        "thetaA_swing_foot",
    )

    def __init__(self, params: Ssp4Params | None = None) -> None:
        self.params = p = params if params is not None else Ssp4Params()
        model = pin.Model()
        model.name = "ssp4"
        model.gravity = pin.Motion(np.array([0.0, -p.gravity_m_s2, 0.0, 0.0, 0.0, 0.0]))
        leg = p.l_shank_m + p.l_thigh_m
        j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "stance_ankle")
        model.appendBodyToJoint(
            j, _rod(p.m_shank_kg, (0.0, p.l_shank_m / 2), p.l_shank_m), pin.SE3.Identity()
        )
        thigh_com = (0.0, p.l_shank_m + p.l_thigh_m / 2)
        model.appendBodyToJoint(j, _rod(p.m_thigh_kg, thigh_com, p.l_thigh_m), pin.SE3.Identity())
        upper = pin.Inertia(p.m_upper_body_kg, np.array([0.0, leg, 0.0]), np.zeros((3, 3)))
        model.appendBodyToJoint(j, upper, pin.SE3.Identity())
        self._hip_frame = model.addFrame(
            pin.Frame("hip", j, 0, _translation(0.0, leg), pin.FrameType.OP_FRAME)
        )
        j = model.addJoint(j, pin.JointModelRZ(), _translation(0.0, leg), "swing_hip")
        model.appendBodyToJoint(
            j, _rod(p.m_thigh_kg, (0.0, -p.l_thigh_m / 2), p.l_thigh_m), pin.SE3.Identity()
        )
        j = model.addJoint(j, pin.JointModelRZ(), _translation(0.0, -p.l_thigh_m), "swing_knee")
        model.appendBodyToJoint(
            j, _rod(p.m_shank_kg, (0.0, -p.l_shank_m / 2), p.l_shank_m), pin.SE3.Identity()
        )
        j = model.addJoint(j, pin.JointModelRZ(), _translation(0.0, -p.l_shank_m), "swing_ankle")
        # Eq. 7: the foot's centre of mass is [l3/2, 0] in the foot frame.
        model.appendBodyToJoint(
            j, _rod(p.m_foot_kg, (p.l_foot_m / 2, 0.0), p.l_foot_m), pin.SE3.Identity()
        )
        self.pin_model = model
        self._data = model.createData()
        self._leg_m = leg
        # q_rel = D q + offset; D^-1 is lower-triangular ones, D^-T upper-triangular ones.
        self._d = np.eye(4) - np.eye(4, k=-1)
        self._d_inv = np.tril(np.ones((4, 4)))
        self._d_inv_t = np.ascontiguousarray(self._d_inv.T)
        self._offset = np.array([0.0, 0.0, 0.0, -math.pi / 2])
        self._c = np.array(p.damping_n_m_s, dtype=float)
        self._damping_rel = self._d_inv_t @ np.diag(self._c) @ self._d_inv

    @property
    def nq(self) -> int:
        """Four generalized coordinates."""
        return 4

    @property
    def total_mass_kg(self) -> float:
        """Mass of every moving body (the stance foot is not modelled)."""
        return float(sum(inertia.mass for inertia in self.pin_model.inertias))

    def to_pinocchio(self, q: FloatArray, qd: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Relative joint angles and rates of the Pinocchio chain."""
        return self._d @ q + self._offset, self._d @ qd

    def acceleration(
        self, q: FloatArray, qd: FloatArray, u: FloatArray, hip_force_x_n: float = 0.0
    ) -> FloatArray:
        """Forward dynamics by Pinocchio's ABA in relative coordinates, mapped back."""
        gen = u - self._c * qd
        if hip_force_x_n != 0.0:
            gen = gen + self.hip_generalized_force(q, hip_force_x_n)
        ddq_rel = pin.aba(
            self.pin_model,
            self._data,
            self._d @ q + self._offset,
            self._d @ qd,
            self._d_inv_t @ gen,
        )
        return np.asarray(self._d_inv @ ddq_rel)

    def internal_state(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """Integrator state ``[q_rel, qd_rel]`` of the Pinocchio chain."""
        return np.concatenate((self._d @ q + self._offset, self._d @ qd))

    def generalized_state(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The paper's ``(q, qd)`` of an integrator state."""
        return self._d_inv @ (x[:4] - self._offset), self._d_inv @ x[4:]

    def rhs(self, u: FloatArray, hip_force_x_n: float) -> Callable[[FloatArray], FloatArray]:
        """The hot path: ``xdot`` in relative coordinates, one ABA call and three small products.

        ``tau_rel = D^-T (u - c qd + J^T f) = D^-T u - (D^-T C D^-1) qd_rel + e_1 (-L cos(phi) f)``,
        since ``D^-T e_1 = e_1`` and ``phi`` is the first relative angle.
        """
        tau_u = self._d_inv_t @ u
        damping = self._damping_rel
        model, data = self.pin_model, self._data
        aba = pin.aba
        if hip_force_x_n == 0.0:

            def f(x: FloatArray) -> FloatArray:
                v = x[4:]
                return np.concatenate((v, aba(model, data, x[:4], v, tau_u - damping @ v)))

            return f
        gain = -self._leg_m * hip_force_x_n

        def f_hip(x: FloatArray) -> FloatArray:
            v = x[4:]
            tau = tau_u - damping @ v
            tau[0] += gain * math.cos(float(x[0]))
            return np.concatenate((v, aba(model, data, x[:4], v, tau)))

        return f_hip

    compiled_integrators: tuple[str, ...] = ("rk4",)
    """The integrators a plant steps in compiled form (``compiled_step``) rather than by ``rhs``."""

    def compiled_step(
        self, integrator: str
    ) -> Callable[[FloatArray, FloatArray, float, float, int], FloatArray]:
        """``step(x, u, hip_force_x_n, h, steps) -> x``: ``ssp4_kernel``'s compiled RK4.

        The closed form of ``ssp4_batch`` in the plant's coordinates, equal to RK4 on ``rhs``
        (Pinocchio) to round-off (``test_ssp4_kernel``).
        """
        from functools import partial

        from exo_plant.models import ssp4_kernel

        if integrator not in self.compiled_integrators:
            raise ParameterError(
                "integrator", integrator, f"ssp4 has compiled {self.compiled_integrators}"
            )
        return partial(ssp4_kernel.step, ssp4_kernel.kernel_tables(self.params))

    def hip_generalized_force(self, q: FloatArray, hip_force_x_n: float) -> FloatArray:
        """``J_hip^T [f, 0]``: only ``phi`` moves the hip, ``x_hip = -L sin(phi)``."""
        out = np.zeros(4)
        out[0] = -self._leg_m * math.cos(float(q[0])) * hip_force_x_n
        return out

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """RNEA in relative coordinates: ``u = D^T tau_rel + c qd``."""
        tau_rel = pin.rnea(
            self.pin_model, self._data, self._d @ q + self._offset, self._d @ qd, self._d @ qdd
        )
        return np.asarray(self._d.T @ tau_rel + self._c * qd)

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """``H(q) = D^T M_rel D`` (eq. 14), symmetric positive definite."""
        m_rel = pin.crba(self.pin_model, self._data, self._d @ q + self._offset)
        m_rel = np.triu(m_rel) + np.triu(m_rel, 1).T
        return np.asarray(self._d.T @ m_rel @ self._d)

    def linearize(
        self, q: FloatArray, qd: FloatArray, u: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``A, B`` of eq. 16 from Pinocchio's analytical ABA derivatives (no hip force).

        With ``qdd = D^-1 f(D q + o, D qd, D^-T (u - c qd))``:
        ``dqdd/dq = D^-1 f_q D``, ``dqdd/dqd = D^-1 (f_v D - f_tau D^-T diag(c))``,
        ``dqdd/du = D^-1 f_tau D^-T``.
        """
        q_rel, qd_rel = self.to_pinocchio(q, qd)
        tau_rel = self._d_inv_t @ (u - self._c * qd)
        f_q, f_v, f_tau = pin.computeABADerivatives(
            self.pin_model, self._data, q_rel, qd_rel, tau_rel
        )
        f_tau = np.triu(f_tau) + np.triu(f_tau, 1).T
        b_acc = self._d_inv @ f_tau @ self._d_inv_t
        a_q = self._d_inv @ f_q @ self._d
        a_v = self._d_inv @ f_v @ self._d - b_acc * self._c[np.newaxis, :]
        n = 4
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:, :n] = a_q
        a[n:, n:] = a_v
        b = np.zeros((2 * n, n))
        b[n:, :] = b_acc
        return a, b

    def energy(self, q: FloatArray, qd: FloatArray) -> tuple[float, float]:
        """Kinetic and potential energy (J); potential zero with every mass at ground height."""
        q_rel, qd_rel = self.to_pinocchio(q, qd)
        kinetic = pin.computeKineticEnergy(self.pin_model, self._data, q_rel, qd_rel)
        potential = pin.computePotentialEnergy(self.pin_model, self._data, q_rel)
        return float(kinetic), float(potential)

    def hip_position(self, q: FloatArray) -> tuple[float, float]:
        """Hip (top of the stance leg) in the ground frame, m."""
        return -self._leg_m * math.sin(float(q[0])), self._leg_m * math.cos(float(q[0]))
