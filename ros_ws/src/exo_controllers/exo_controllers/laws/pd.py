"""Joint-space PD with inverse-dynamics feedforward: ``u = u0 + Kp (q0 - q) + Kd (qd0 - qd)``."""

from __future__ import annotations

from collections.abc import Sequence

from exo_controllers.laws.base import TrackingLaw, joint_gains
from exo_core.units import FloatArray
from exo_plant.models.base import Model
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
        self.kp = joint_gains("kp", kp, len(self.actuated))
        self.kd = joint_gains("kd", kd, len(self.actuated))
        self._act = None if len(self.actuated) == model.nq else list(self.actuated)

    def command(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """PD on the tracking error plus feedforward."""
        q0, qd0, u0 = self.reference_at(t_ns)
        if self._act is None:
            return u0 + self.kp * (q0 - q) + self.kd * (qd0 - qd)
        act = self._act  # only the actuated coordinates are fed back
        return u0 + self.kp * (q0[act] - q[act]) + self.kd * (qd0[act] - qd[act])
