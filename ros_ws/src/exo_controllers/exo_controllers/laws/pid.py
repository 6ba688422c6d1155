"""Joint-space PID, the linear baseline of Hasan & Dhingra (2022, Table 5).

Per joint, with the paper's error ``e = q0 - q`` (eq. 64):

    u = Kp e + Ki integral(e dt) + Kd e_dot        (+ u0 with ``feedforward``)

Feedforward: the paper describes its PID only as one of the "linear" schemes it compares with
the feedback-linearized LQR and the nonlinear CTC and SMC (abstract, introduction; the details
are in Hasan and Dhingra, 2021), and credits feedback linearization, not PID, with compensating
gravity and Coriolis forces (before eq. 63). Its PID needed by far the largest torques and energy
(Table 5). So the default is a pure PID with no model terms, the integral carrying gravity; with
``feedforward`` the reference's inverse dynamics ``u0 = M(q0) qdd0 + h(q0, qd0)`` is added (PD
plus integral, as ``PdLaw``).

The integral is the trapezoid rule over the sim-time step between successive calls,
``I_k = I_(k-1) + (t_k - t_(k-1)) (e_k + e_(k-1)) / 2``, so an uneven or off-grid call sequence
integrates what it saw; it is state, but deterministic: the same calls give the same answers.
The first call starts from ``I = 0``, and so does a call stamped earlier than the last one (a
restarted simulation); a repeated stamp adds nothing. ``integral_limit`` clamps each joint's
integral to ``[-limit, limit]`` (rad s) after every update: anti-windup while the effort
saturates.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from exo_controllers.laws.base import TrackingLaw, joint_gains
from exo_core.errors import ParameterError
from exo_core.units import NS_PER_S, FloatArray
from exo_plant.models.base import Model
from exo_plant.references.base import Reference


class PidLaw(TrackingLaw):
    """Per-joint gains ``kp`` (N m/rad), ``ki`` (N m/(rad s)), ``kd`` (N m s/rad), all >= 0."""

    def __init__(
        self,
        model: Model,
        reference: Reference,
        kp: Sequence[float],
        ki: Sequence[float],
        kd: Sequence[float],
        integral_limit: float = math.inf,
        feedforward: bool = False,
        control_period_s: float | None = None,
    ) -> None:
        super().__init__(model, reference, control_period_s)
        n = model.nq
        self.kp = joint_gains("kp", kp, n)
        self.ki = joint_gains("ki", ki, n)
        self.kd = joint_gains("kd", kd, n)
        if not integral_limit > 0.0:  # NaN fails too
            raise ParameterError("integral_limit", integral_limit, "must be > 0 (inf: no clamp)")
        self.integral_limit = integral_limit
        self.feedforward = feedforward
        self.reset()

    def reset(self) -> None:
        """Forget the integral and the last call: the next call starts from ``I = 0``."""
        self.integral = np.zeros(self.model.nq)  # rad s
        self._last: tuple[int, FloatArray] | None = None

    def reference_at(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Desired ``q0``, ``qd0`` and the feedforward actually applied (zero without it)."""
        q0, qd0, u0 = super().reference_at(t_ns)
        return q0, qd0, (u0 if self.feedforward else np.zeros_like(u0))

    def command(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """PID on the tracking error; updates the integral with this call's step."""
        q0, qd0, u0 = self.reference_at(t_ns)
        e = q0 - q
        if not (np.isfinite(e).all() and np.isfinite(qd).all()):
            # The integral never takes a non-finite value (the answer is, and is refused).
            nan: FloatArray = np.full_like(e, np.nan)
            return nan
        if self._last is None or t_ns < self._last[0]:
            self.integral = np.zeros_like(e)
        else:
            t_last, e_last = self._last
            self.integral = self.integral + 0.5 * (t_ns - t_last) / NS_PER_S * (e + e_last)
            if math.isfinite(self.integral_limit):
                self.integral = np.clip(self.integral, -self.integral_limit, self.integral_limit)
        self._last = (t_ns, e)
        u: FloatArray = u0 + self.kp * e + self.ki * self.integral + self.kd * (qd0 - qd)
        return u
