"""Joint friction: Stribeck + Coulomb + viscous, smooth in velocity (Hasan & Dhingra, eqs 44-46).

    T(w) = sqrt(2 e) (T_brk - T_c) exp(-(w / w_St)^2) (w / w_St)
           + T_c tanh(w / w_Coul) + f w,          w_St = sqrt(2) w_brk,  w_Coul = w_brk / 10

``T`` is the friction torque (N m) that OPPOSES a joint turning at ``w`` (rad/s): a plant applies
``-T(w)``. The Stribeck term peaks where ``w = w_brk`` with the value ``T_brk - T_c`` exactly, so
``T(w_brk) = T_brk + f w_brk`` up to ``1 - tanh(10)`` (4e-9 relative); far from zero ``T``
approaches ``T_c sign(w) + f w``. The model is odd and smooth (no sign function), which keeps
fixed-step integration well-posed through zero velocity.

The paper's parameters (used by the 7-DOF leg): ``f = 0.1`` N m s/rad, ``T_c = 0.1`` and
``T_brk = 0.15`` of each joint's peak torque, ``w_brk = 0.01`` rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from exo_core.errors import ParameterError
from exo_core.units import FloatArray

_SQRT_2E = math.sqrt(2.0 * math.e)


@dataclass(frozen=True)
class StribeckFriction:
    """Per-joint friction parameters; each field is one value per joint (or one for all)."""

    coulomb_n_m: FloatArray
    breakaway_n_m: FloatArray
    viscous_n_m_s: FloatArray
    breakaway_velocity_rad_s: FloatArray

    def __post_init__(self) -> None:
        for name in ("coulomb_n_m", "breakaway_n_m", "viscous_n_m_s", "breakaway_velocity_rad_s"):
            value = np.asarray(getattr(self, name), dtype=float)
            if not np.all(np.isfinite(value)) or np.any(value < 0.0):
                raise ParameterError(name, value.tolist(), "must be finite and >= 0")
            object.__setattr__(self, name, value)
        if np.any(self.breakaway_velocity_rad_s <= 0.0):
            raise ParameterError(
                "breakaway_velocity_rad_s", self.breakaway_velocity_rad_s.tolist(), "must be > 0"
            )
        if np.any(self.breakaway_n_m < self.coulomb_n_m):
            raise ParameterError(
                "breakaway_n_m", self.breakaway_n_m.tolist(), "must be >= coulomb_n_m"
            )

    @classmethod
    def from_peak_torques(
        cls,
        peak_n_m: FloatArray,
        viscous_n_m_s: float = 0.1,
        coulomb_fraction: float = 0.1,
        breakaway_fraction: float = 0.15,
        breakaway_velocity_rad_s: float = 0.01,
    ) -> StribeckFriction:
        """The paper's parameterization: Coulomb and breakaway torques as fractions of the peaks."""
        peak = np.abs(np.asarray(peak_n_m, dtype=float))
        n = peak.size
        return cls(
            coulomb_fraction * peak,
            breakaway_fraction * peak,
            np.full(n, viscous_n_m_s),
            np.full(n, breakaway_velocity_rad_s),
        )

    def torque(self, w_rad_s: FloatArray) -> FloatArray:
        """Friction torque opposing the motion at joint velocities ``w_rad_s`` (eq. 44)."""
        w_st = math.sqrt(2.0) * self.breakaway_velocity_rad_s  # eq. 45
        w_coul = self.breakaway_velocity_rad_s / 10.0  # eq. 46
        x = np.asarray(w_rad_s, dtype=float) / w_st
        stribeck = _SQRT_2E * (self.breakaway_n_m - self.coulomb_n_m) * np.exp(-(x * x)) * x
        return np.asarray(
            stribeck + self.coulomb_n_m * np.tanh(w_rad_s / w_coul) + self.viscous_n_m_s * w_rad_s
        )
