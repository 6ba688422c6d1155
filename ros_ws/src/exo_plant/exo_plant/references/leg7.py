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


PAPER_LOAD_RESOURCE = "data/leg7_paper_load.yaml"


class FourierMovement(RepeatedMovement):
    """A periodic movement of the seven joints: offsets plus harmonics of one period.

    ``q_j(t) = offsets_j + sum_k (C_jk cos(k w t) + S_jk sin(k w t))``, ``w = 2 pi / period_s``,
    ``coefficients[j, k - 1] = (C_jk, S_jk)``, rad. Its derivatives are exact, and it repeats
    without a jump; the plant starts on it (at ``t = 0``, in motion). ``validate``: refuse a
    movement that leaves Kurz's ranges of motion (checked on 400 samples of a period).
    """

    def __init__(
        self,
        period_s: float,
        offsets_rad: Sequence[float] | FloatArray,
        coefficients_rad: FloatArray,
        n_phases: int = 1,
        validate: bool = True,
    ) -> None:
        c = np.asarray(coefficients_rad, dtype=float)
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ParameterError("period_s", period_s, "must be > 0")
        if len(offsets_rad) != 7 or c.ndim != 3 or c.shape[0] != 7 or c.shape[2] != 2:
            raise ParameterError("coefficients", c.shape, "needs 7 offsets and (7, K, 2)")
        if n_phases < 1:
            raise ParameterError("phases", n_phases, "must be >= 1")
        self.period_s = float(period_s)
        self.offsets = np.asarray(offsets_rad, dtype=float)
        self.coefficients = c
        self._period = self.period_s
        self._n = n_phases
        self._nq = 7
        if validate:
            self.check_limits()

    def check_limits(self) -> None:
        """``ParameterError`` naming the first joint that leaves its range of motion."""
        q = self.sample_many(np.linspace(0.0, self.period_s, 400, endpoint=False)).q
        lo, hi = np.radians(np.array(JOINT_LIMITS_DEG)).T
        for j in range(7):
            if q[:, j].min() < lo[j] - 1e-12 or q[:, j].max() > hi[j] + 1e-12:
                raise ParameterError(
                    "gait",
                    "paper_load",
                    f"joint {j + 1} leaves its range [{math.degrees(lo[j]):g}, "
                    f"{math.degrees(hi[j]):g}] deg",
                )

    def sample_many(self, t_s: FloatArray) -> ReferenceSample:
        """Rows of ``q, qd, qdd`` (held at the end outside ``[0, duration]``)."""
        t = np.clip(np.asarray(t_s, dtype=float), 0.0, self.duration_s)[:, np.newaxis]
        w = 2.0 * math.pi / self.period_s
        q = np.tile(self.offsets, (t.shape[0], 1))
        qd = np.zeros_like(q)
        qdd = np.zeros_like(q)
        for k in range(self.coefficients.shape[1]):
            kw = (k + 1) * w
            cos, sin = np.cos(kw * t), np.sin(kw * t)
            a, b = self.coefficients[:, k, 0], self.coefficients[:, k, 1]
            q += a * cos + b * sin
            qd += kw * (b * cos - a * sin)
            qdd -= kw * kw * (a * cos + b * sin)
        return ReferenceSample(q, qd, qdd)


def paper_load(n_phases: int = 1) -> FourierMovement:
    """The packaged ``paper_load`` movement (``PAPER_LOAD_RESOURCE``), repeated ``n_phases``."""
    from importlib import resources

    import yaml

    doc = yaml.safe_load(resources.files("exo_plant").joinpath(PAPER_LOAD_RESOURCE).read_text())
    return FourierMovement(
        float(doc["period_s"]),
        doc["offsets_rad"],
        np.array(doc["harmonics_rad"], dtype=float),
        n_phases,
    )
