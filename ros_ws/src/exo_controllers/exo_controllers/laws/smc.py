"""Sliding mode control with a boundary layer (the SMC of Hasan & Dhingra 2022, Table 5).

The paper only cites its SMC (Hasan and Dhingra, 2021); this is the standard boundary-layer form
(Slotine and Li, ch. 7) on the paper's error ``e = q0 - q`` (eq. 64), per joint:

    s   = e_dot + Lambda e
    tau = M(q) (qdd0 + Lambda e_dot) + h(q, qd) + K sat(s / phi)

On the exact model this gives ``M(q) s_dot = -K sat(s / phi)``: outside the layer
``|s| > phi`` the surface is reached at a rate set by ``K`` (N m), against any torque error
smaller than ``K`` (mass mismatch, the friction the model copy lacks); inside it the switching is
replaced by the linear ``K s / phi`` so the torque does not chatter, at the price of a tracking
error of order ``phi / Lambda``; on the surface ``e`` decays as ``exp(-Lambda t)``.
``M(q) (qdd0 + Lambda e_dot) + h`` is one inverse-dynamics call.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from exo_controllers.laws.base import TrackingLaw, joint_gains
from exo_core.units import FloatArray
from exo_plant.models.base import Model
from exo_plant.references.base import Reference


def sat(x: FloatArray) -> FloatArray:
    """``x`` clipped to ``[-1, 1]``: linear inside the boundary layer, the sign outside."""
    return np.clip(x, -1.0, 1.0)


class SlidingModeLaw(TrackingLaw):
    """The boundary-layer law; every parameter has one entry per joint.

    ``lam`` is Lambda (1/s, > 0), ``k_smc`` is K (N m, >= 0), ``boundary_layer`` is phi (rad/s,
    the units of ``s``, > 0).
    """

    def __init__(
        self,
        model: Model,
        reference: Reference,
        lam: Sequence[float],
        k_smc: Sequence[float],
        boundary_layer: Sequence[float],
        control_period_s: float | None = None,
    ) -> None:
        super().__init__(model, reference, control_period_s)
        n = model.nq
        self.lam = joint_gains("lam", lam, n, positive=True)
        self.k_smc = joint_gains("k_smc", k_smc, n)
        self.boundary_layer = joint_gains("boundary_layer", boundary_layer, n, positive=True)

    def sliding_variable(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``s = e_dot + Lambda e``, rad/s."""
        q0, qd0, _ = self.reference_at(t_ns)
        s: FloatArray = (qd0 - qd) + self.lam * (q0 - q)
        return s

    def command(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """Equivalent control through inverse dynamics plus the saturated switching term."""
        _, qd0, _ = self.reference_at(t_ns)
        a = self.reference_acc_at(t_ns) + self.lam * (qd0 - qd)
        s = self.sliding_variable(t_ns, q, qd)
        switching = self.k_smc * sat(s / self.boundary_layer)
        return self.model.inverse_dynamics(q, qd, a) + switching
