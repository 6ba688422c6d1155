"""What every control law offers, and the reference-tracking part they share."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from exo_plant.models.base import FloatArray, Model
from exo_plant.references.base import Reference
from exo_plant.scenario import NS_PER_S


class ControlLaw(Protocol):
    """``u = law(t, q, qd)`` in the model's generalized coordinates."""

    joint_names: tuple[str, ...]

    def reference_at(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Desired position, velocity and feedforward effort at ``t_ns``."""
        ...

    def command(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """Effort (N m) for the measured state at ``t_ns``."""
        ...


class TrackingLaw:
    """Reference plus inverse-dynamics feedforward ``u0 = M(q0) qdd0 + h(q0, qd0)``.

    ``u0`` comes from the CONTROLLER's model copy, which may differ from the plant's (mass scale).
    Samples are cached by integer sim time, so a lockstep run evaluates each reference point once.
    """

    def __init__(self, model: Model, reference: Reference) -> None:
        self.model = model
        self.reference = reference
        self.joint_names = model.joint_names
        self._cache: dict[int, tuple[FloatArray, FloatArray, FloatArray]] = {}

    def reference_at(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Desired ``q0``, ``qd0`` and feedforward ``u0`` at ``t_ns``."""
        hit = self._cache.get(t_ns)
        if hit is None:
            s = self.reference.sample(t_ns / NS_PER_S)
            hit = (s.q, s.qd, self.model.inverse_dynamics(s.q, s.qd, s.qdd))
            if len(self._cache) < 1_000_000:
                self._cache[t_ns] = hit
        return hit

    def state_error(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``x - x0(t)`` with ``x = [q, qd]``."""
        q0, qd0, _ = self.reference_at(t_ns)
        return np.concatenate((q - q0, qd - qd0))
