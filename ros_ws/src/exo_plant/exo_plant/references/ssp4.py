"""Single-support-phase reference for ``ssp4`` from Winter's normal walking data.

Derivation (the paper used LifeMOD trajectories, which are not available):

* The single support phase is right-leg stance with the left leg swinging, from left toe-off to
  left heel strike, located where Winter's left vertical ground reaction force crosses
  ``GRF_THRESHOLD_BW`` (1 % of body weight): about 13.4 % to 48.3 % of the stride (0.40 s).
* The trunk is taken upright, so hip flexion equals the absolute thigh angle.
* Stance leg (knee locked in the model): ``phi`` is the direction of the ankle-to-hip line of
  Winter's stance leg, ``phi = atan2(S, C)`` with ``S = l_s sin(a_s) + l_t sin(a_t)``,
  ``C = l_s cos(a_s) + l_t cos(a_t)``, ``a_t`` = right hip flexion, ``a_s = a_t + knee_r``.
* Swing leg: ``theta1`` = left hip flexion, ``theta2 = theta1 + knee_l`` (knee flexion is
  negative in the data), ``thetaA = theta2 + pi/2 + ankle_l`` (dorsiflexion positive).
* Smoothness: each Winter signal is a periodic Fourier series over the stride
  (``exo_plant.references.winter``); ``phi`` and its derivatives follow by the chain rule, so the
  reference is C-infinity within a phase.
* Several phases: by Winter's left-right symmetry every single support phase has the same
  trajectory in the model's stance/swing coordinates; phase ``p`` covers
  ``[p T, (p + 1) T)``. The double support between phases is skipped as in the paper
  ("the model instantly starts another SSP"), so the plant re-seats its state at each boundary.
"""

from __future__ import annotations

import math

import numpy as np

from exo_core.errors import ParameterError
from exo_core.units import FloatArray
from exo_plant.models.ssp4 import Ssp4Params
from exo_plant.references.base import ReferenceSample
from exo_plant.references.winter import DEFAULT_HARMONICS, STRIDE_S, load_winter

GRF_THRESHOLD_BW = 0.01
_SIGNALS = (
    "hip_flexion_r_mean",
    "knee_angle_r_mean",
    "hip_flexion_l_mean",
    "knee_angle_l_mean",
    "ankle_angle_l_mean",
)


class Ssp4Reference:
    """Desired ``[phi, theta1, theta2, thetaA]`` over ``n_phases`` single support phases."""

    def __init__(
        self,
        params: Ssp4Params | None = None,
        n_phases: int = 1,
        harmonics: int = DEFAULT_HARMONICS,
    ) -> None:
        if n_phases < 1:
            raise ParameterError("phases", n_phases, "must be >= 1")
        if not 1 <= harmonics <= 24:
            raise ParameterError("harmonics", harmonics, "must be in [1, 24] for 50 data nodes")
        p = params if params is not None else Ssp4Params()
        gait = load_winter()
        self.toe_off_pct = gait.crossing_pct("GRF_y_l_mean", GRF_THRESHOLD_BW, rising=False)
        self.heel_strike_pct = gait.crossing_pct("GRF_y_l_mean", GRF_THRESHOLD_BW, rising=True)
        self._t0_s = self.toe_off_pct / 100.0 * STRIDE_S
        self._phase_s = (self.heel_strike_pct - self.toe_off_pct) / 100.0 * STRIDE_S
        self._n_phases = n_phases
        self._series = gait.series(_SIGNALS, harmonics)
        self._l = np.array([[p.l_shank_m], [p.l_thigh_m]])

    @property
    def duration_s(self) -> float:
        """All phases, s."""
        return self._phase_s * self._n_phases

    @property
    def phase_duration_s(self) -> float:
        """One single support phase, s."""
        return self._phase_s

    def phase_jump(self) -> tuple[FloatArray, FloatArray]:
        """Start of a phase minus its end (all phases are alike): the skipped double support."""
        ends = self._local(np.array([0.0, self._phase_s]))
        return ends.q[0] - ends.q[1], ends.qd[0] - ends.qd[1]

    def sample(self, t_s: float) -> ReferenceSample:
        """The reference at ``t_s``; beyond the last phase it holds the last phase's end."""
        many = self.sample_many(np.array([t_s]))
        return ReferenceSample(many.q[0], many.qd[0], many.qdd[0])

    def sample_many(self, t_s: FloatArray) -> ReferenceSample:
        """The reference at every time of ``t_s``; arrays of shape ``(len(t_s), 4)``."""
        t = np.asarray(t_s, dtype=float)
        phase = np.clip(np.floor(t / self._phase_s), 0, self._n_phases - 1)
        return self._local(np.clip(t - phase * self._phase_s, 0.0, self._phase_s))

    def _local(self, tau: FloatArray) -> ReferenceSample:
        """The reference at times ``tau`` into a phase."""
        y, yd, ydd = self._series.evaluate(self._t0_s + tau)
        hip_r, knee_r, hip_l, knee_l, ankle_l = y.T
        # Stance-leg segment angles (shank, thigh) and their rates.
        phi, phid, phidd = _line_angle(
            self._l,
            np.stack((hip_r + knee_r, hip_r)),
            np.stack((yd[:, 0] + yd[:, 1], yd[:, 0])),
            np.stack((ydd[:, 0] + ydd[:, 1], ydd[:, 0])),
        )
        th2 = hip_l + knee_l
        q = np.column_stack((phi, hip_l, th2, th2 + math.pi / 2 + ankle_l))
        qd = np.column_stack((phid, yd[:, 2], yd[:, 2] + yd[:, 3], yd[:, 2:5].sum(axis=1)))
        qdd = np.column_stack((phidd, ydd[:, 2], ydd[:, 2] + ydd[:, 3], ydd[:, 2:5].sum(axis=1)))
        return ReferenceSample(q, qd, qdd)


def _line_angle(
    lengths: FloatArray, ang: FloatArray, angd: FloatArray, angdd: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``atan2(S, C)`` of a two-segment leg and its first two time derivatives.

    ``lengths`` is ``(2, 1)``; the angle arrays are ``(2, N)`` (one row per segment).
    """
    s, c = np.sin(ang), np.cos(ang)
    big_s, big_c = (lengths * s).sum(axis=0), (lengths * c).sum(axis=0)
    sd = (lengths * c * angd).sum(axis=0)
    cd = -(lengths * s * angd).sum(axis=0)
    sdd = (lengths * (-s * angd**2 + c * angdd)).sum(axis=0)
    cdd = (lengths * (-c * angd**2 - s * angdd)).sum(axis=0)
    den = big_s**2 + big_c**2
    num = big_c * sd - big_s * cd
    dnum = big_c * sdd - big_s * cdd
    dden = 2.0 * (big_s * sd + big_c * cd)
    return np.arctan2(big_s, big_c), num / den, (dnum * den - num * dden) / den**2
