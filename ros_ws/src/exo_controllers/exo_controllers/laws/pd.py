"""Joint-space PD with inverse-dynamics feedforward: ``u = u0 + Kp (q0 - q) + Kd (qd0 - qd)``."""

from __future__ import annotations

from collections.abc import Sequence

from exo_controllers.laws.base import TrackingLaw, joint_gains
from exo_plant.models.base import FloatArray, Model
from exo_plant.references.base import Reference


class PdLaw(TrackingLaw):
    """Per-joint PD gains ``kp`` (N m/rad) and ``kd`` (N m s/rad), both >= 0."""

    def __init__(
        self,
        model: Model,
        reference: Reference,
        kp: Sequence[float],
        kd: Sequence[float],
        control_period_s: float | None = None,
    ) -> None:
        super().__init__(model, reference, control_period_s)
        self.kp = joint_gains("kp", kp, model.nq)
        self.kd = joint_gains("kd", kd, model.nq)

    def command(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """PD on the tracking error plus feedforward."""
        q0, qd0, u0 = self.reference_at(t_ns)
        return u0 + self.kp * (q0 - q) + self.kd * (qd0 - qd)
