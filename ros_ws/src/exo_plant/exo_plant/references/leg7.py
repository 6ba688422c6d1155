"""Reference for ``leg7``: simultaneous smooth movements of all seven joints (Hasan & Dhingra).

The paper drives every joint at once through part of Kurz's range of motion (Table 2) but gives
the trajectories only as figures. Here each joint follows a raised cosine out and back,

    q_j(t) = A_j (1 - cos(2 pi t / T)) / 2,      0 <= t <= T,

starting and ending at rest in the straight-leg posture ``q = 0``, reaching ``A_j`` at ``T / 2``.
It is C-infinity, its derivatives are exact, and every sample lies between 0 and ``A_j``, so a
reference is inside the joint limits exactly when each amplitude is. Defaults (deg): hip
adduction -20 (abduction), hip flexion 60, hip internal rotation 20, knee -60 (flexion), knee
internal rotation 5, ankle dorsiflexion 15, ankle inversion 15, over ``T = 2`` s.

Signs follow the model's modified-DH axes (see ``exo_plant.models.leg7``): hip q1 > 0 adducts,
q2 > 0 flexes, q3 > 0 rotates internally; knee q4 > 0 extends (flexion is negative), q5 > 0
rotates internally; ankle q6 > 0 dorsiflexes, q7 > 0 inverts. Kurz's limits in these signs are
``JOINT_LIMITS_DEG``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from exo_core.errors import ParameterError
from exo_core.units import FloatArray
from exo_plant.references.base import ReferenceSample, RepeatedMovement

# Kurz (2015) ranges of motion (paper Table 2) in the model's signs, deg: (min, max).
JOINT_LIMITS_DEG: tuple[tuple[float, float], ...] = (
    (-50.0, 30.0),  # hip: abduction 50, adduction 30
    (-130.0, 130.0),  # hip: extension 130 (as printed), flexion 130
    (-45.0, 40.0),  # hip: external 45, internal 40
    (-130.0, 15.0),  # knee: flexion 130, extension 15
    (0.0, 10.0),  # knee: external 0, internal 10
    (-45.0, 20.0),  # ankle: plantarflexion 45, dorsiflexion 20
    (-20.0, 30.0),  # ankle: eversion 20, inversion 30
)
DEFAULT_AMPLITUDES_DEG: tuple[float, ...] = (-20.0, 60.0, 20.0, -60.0, 5.0, 15.0, 15.0)
DEFAULT_PERIOD_S = 2.0


class Leg7Reference(RepeatedMovement):
    """One out-and-back movement of every joint; ``phases`` repeats it."""

    def __init__(
        self,
        amplitudes_deg: Sequence[float] = DEFAULT_AMPLITUDES_DEG,
        period_s: float = DEFAULT_PERIOD_S,
        n_phases: int = 1,
    ) -> None:
        if len(amplitudes_deg) != 7:
            raise ParameterError("amplitudes_deg", list(amplitudes_deg), "needs 7 values")
        for j, (a, (lo, hi)) in enumerate(zip(amplitudes_deg, JOINT_LIMITS_DEG, strict=True)):
            if not (math.isfinite(a) and lo <= a <= hi):
                raise ParameterError(
                    "amplitudes_deg",
                    list(amplitudes_deg),
                    f"joint {j + 1} amplitude {a} deg is outside its range [{lo}, {hi}] deg",
                )
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ParameterError("period_s", period_s, "must be > 0")
        if n_phases < 1:
            raise ParameterError("phases", n_phases, "must be >= 1")
        self._a = np.radians(np.asarray(amplitudes_deg, dtype=float))
        self._period = period_s
        self._n = n_phases
        self._nq = 7

    def sample_many(self, t_s: FloatArray) -> ReferenceSample:
        """Rows of ``q, qd, qdd`` at every time (held at rest outside ``[0, duration]``)."""
        t = np.clip(np.asarray(t_s, dtype=float), 0.0, self.duration_s)[:, np.newaxis]
        w = 2.0 * math.pi / self._period
        half = 0.5 * self._a
        c, s = np.cos(w * t), np.sin(w * t)
        return ReferenceSample(half * (1.0 - c), half * w * s, half * w * w * c)
