"""LQR with feedback linearization (Hasan & Dhingra 2022, eqs 58-81).

Sign convention: the tracking error is ``e = theta_d - theta`` (eq. 64, desired minus measured),
``x~ = [e, e_dot]`` (eq. 67). The torque of eq. 73,
``tau = g^-1(x) [-f(x) - u + theta_dd_d]`` with ``g^-1 = M`` and ``-g^-1 f = V + G`` (eqs 56-57),
turns the error dynamics into the double integrator ``x~_dot = A x~ + B u`` of eq. 60 for every
joint. The LQR input minimizing ``J = int x~^T Q x~ + u^T R u dt`` (eq. 76) is ``u = -K x~``
(eq. 79), ``K = R^-1 B^T S`` with ``S`` from the algebraic Riccati equation (eqs 74-75), so

    tau = M(q) (theta_dd_d + K x~) + V + G                                     (eq. 81)

which is ``ComputedTorqueLaw``'s structure with ``K`` designed instead of set by hand. The
controller's model copy has no friction ``F``, so the friction of eq. 70 is left to the feedback.
For diagonal ``Q = diag(q_pos, q_vel)`` and ``R = diag(r)`` each joint decouples with
``kp = sqrt(q_pos / r)`` and ``kd = sqrt(q_vel / r + 2 kp)`` (closed poles
``s^2 + kd s + kp = 0``).

Eq. 77 as printed lists 13 entries for the 14 x 14 ``Q`` (six 1000s, then 100 and six 10s) and
six for the 7 x 7 ``R`` (0.25e-5). ``R`` evidently lost its last entry; ``Q`` is read the same
way, order kept and the missing last entry a 10: ``PAPER_Q_DIAG`` below. The paper simulated in
continuous time: at ``kp = 20000``, ``kd = 2010`` those weights put the fast closed-loop pole at
-2000 rad/s, and under a 1 ms zero-order hold ``kd dt = 2.01`` makes the sampled loop diverge
(``sampled_spectral_radius`` = 1.010); the configured defaults therefore keep the paper's
``Q`` and raise ``R`` (``exo_controllers.settings.FL_LQR_DEFAULTS``).
"""

from __future__ import annotations

from exo_controllers.laws.ctc import FeedbackLinearizedLaw, error_double_integrator
from exo_controllers.laws.lqr import lqr_gain, validate_weights
from exo_core.units import FloatArray
from exo_plant.models.base import Model
from exo_plant.references.base import Reference

# Eq. 77 for the 7-joint leg: position errors, then velocity errors; R per joint.
PAPER_Q_DIAG: tuple[float, ...] = (1000.0,) * 6 + (100.0,) + (10.0,) * 7
PAPER_R_DIAG: tuple[float, ...] = (0.25e-5,) * 7


class FeedbackLinearizedLqr(FeedbackLinearizedLaw):
    """The paper's controller; ``q_weight`` is 2n x 2n on ``[e, e_dot]``, ``r_weight`` n x n."""

    def __init__(
        self,
        model: Model,
        reference: Reference,
        q_weight: FloatArray,
        r_weight: FloatArray,
        control_period_s: float | None = None,
    ) -> None:
        validate_weights(q_weight, r_weight, model.nq)
        self.q_weight, self.r_weight = q_weight, r_weight
        a, b = error_double_integrator(model.nq)
        super().__init__(model, reference, lqr_gain(a, b, q_weight, r_weight), control_period_s)
