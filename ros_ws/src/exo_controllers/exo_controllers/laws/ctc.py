"""Computed torque control, and the feedback-linearized form it shares with ``fl_lqr``.

Hasan & Dhingra (2022) compare their LQR with a computed torque controller (CTC, Table 5). Both
rest on the feedback linearization of eqs 58 and 73: with the joint-space dynamics
``M(q) qdd + h(q, qd) = tau`` (eqs 42-43, ``h = V + G``; the controller's model copy has the
model's own damping but no joint friction ``F``), the torque

    tau = M(q) a + h(q, qd) = ID(q, qd, a),        a = qdd0 + K [e; e_dot],

with ``e = q0 - q`` (eq. 64) turns every joint into the double integrator ``e_ddot = -K [e; e_dot]``
(eqs 59-60 and 68-72 in error coordinates). CTC sets ``K = [diag(kp) diag(kd)]`` by hand, so on
the exact model each joint obeys ``e_ddot + kd e_dot + kp e = 0``; ``fl_lqr`` takes ``K`` from an
LQR design on that double integrator (eqs 74-81).

One inverse-dynamics call (Pinocchio's RNEA) gives ``M(q) a + h(q, qd)`` at once: it is eq. 58's
``g^-1(x) [-f(x) + a]`` exactly, cheaper than forming ``M`` and ``h`` and multiplying.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from exo_controllers.laws.base import TrackingLaw, joint_gains
from exo_core.errors import ParameterError
from exo_core.units import FloatArray
from exo_plant.models.base import Model
from exo_plant.references.base import Reference


def error_double_integrator(n: int) -> tuple[FloatArray, FloatArray]:
    """``(A, B)`` of the linearized error dynamics, ``x = [e, e_dot]`` of ``n`` joints (eq. 60)."""
    eye, zero = np.eye(n), np.zeros((n, n))
    return np.block([[zero, eye], [zero, zero]]), np.vstack((zero, eye))


def sampled_spectral_radius(gain: FloatArray, period_s: float) -> float:
    """Spectral radius of ``x+ = (Ad - Bd K) x``: the error loop under a zero-order hold.

    The plant holds each command over one control period, so the continuous design
    ``e_ddot = -K x`` runs as the sampled double integrator ``Ad = [[I, dt I], [0, I]]``,
    ``Bd = [dt^2/2 I; dt I]``. A radius >= 1 means the loop diverges at that period even on the
    exact model (for one joint, roughly ``kd dt >= 2``), whatever the continuous poles say; it is
    exact to first order in ``dt`` (``M`` and ``h`` also change within the period).
    """
    n = gain.shape[0]
    eye, zero = np.eye(n), np.zeros((n, n))
    ad = np.block([[eye, period_s * eye], [zero, eye]])
    bd = np.vstack((0.5 * period_s**2 * eye, period_s * eye))
    return float(np.abs(np.linalg.eigvals(ad - bd @ gain)).max())


class FeedbackLinearizedLaw(TrackingLaw):
    """``tau = ID(q, qd, qdd0 + K [q0 - q; qd0 - qd])`` for a fixed ``n x 2n`` gain ``K``.

    ``K`` is in acceleration units (1/s^2 on ``e``, 1/s on ``e_dot``): the model's ``M(q)`` scales
    it into torque, so one set of gains suits every joint whatever its inertia.
    """

    def __init__(
        self,
        model: Model,
        reference: Reference,
        gain: FloatArray,
        control_period_s: float | None = None,
    ) -> None:
        super().__init__(model, reference, control_period_s)
        n = model.nq
        if gain.shape != (n, 2 * n) or not np.all(np.isfinite(gain)):
            raise ParameterError("K", gain.tolist(), f"must be a finite {n} x {2 * n} matrix")
        self.gain = gain

    def outer_loop(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """The commanded acceleration ``a = qdd0 + K [e; e_dot]`` (eq. 81's bracket)."""
        q0, qd0, _ = self.reference_at(t_ns)
        n = q.size
        a: FloatArray = (
            self.reference_acc_at(t_ns)
            + self.gain[:, :n] @ (q0 - q)
            + self.gain[:, n:] @ (qd0 - qd)
        )
        return a

    def command(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``M(q) a + h(q, qd)`` in one inverse-dynamics call."""
        return self.model.inverse_dynamics(q, qd, self.outer_loop(t_ns, q, qd))


class ComputedTorqueLaw(FeedbackLinearizedLaw):
    """CTC with per-joint gains ``kp`` (1/s^2) and ``kd`` (1/s), both >= 0.

    Each joint's exact-model error obeys ``e_ddot + kd e_dot + kp e = 0``: natural frequency
    ``sqrt(kp)``, damping ratio ``kd / (2 sqrt(kp))``.
    """

    def __init__(
        self,
        model: Model,
        reference: Reference,
        kp: Sequence[float],
        kd: Sequence[float],
        control_period_s: float | None = None,
    ) -> None:
        n = model.nq
        self.kp = joint_gains("kp", kp, n)
        self.kd = joint_gains("kd", kd, n)
        super().__init__(
            model, reference, np.hstack((np.diag(self.kp), np.diag(self.kd))), control_period_s
        )
