"""Able-bodied walking for the prosthesis test robot, from Winter's normal walking data.

The paper used a subject recorded at the Cleveland VAMC, which is not available; Winter's
normal gait (``exo_plant.references.winter``) stands in, time-scaled to the paper's gait
frequency ``w_n = 5.46`` rad/s (stride ``2 pi / 5.46 = 1.1508`` s against Winter's 1.1396 s).
The robot's leg is the right leg; the stride starts at its heel strike. Derivation:

* thigh ``q2 = pi/2 - hip_flexion_r`` (hip flexion swings the knee forward, to ``q2 < pi/2``);
* knee ``q3 = -knee_angle_r`` (Winter's knee angle is negative in flexion; ours positive);
* hip ``q1``: from the stance-leg geometry and Winter's vertical ground reaction (``grf``,
  the default). Each leg's vertical extent with the robot's thigh and shank,
  ``L(t) = l2 sin q2 + l3 sin(q2 + q3)``, is computed for both of Winter's legs, less the depth
  at which the belt would carry that leg's share of the weight, ``d(t) = G(t) m g / delta``
  with ``G`` Winter's vertical GRF in body weights (12 harmonics: 0.017 BW from the data). The
  hip rides on the leg that reaches lowest, ``q1 = S_z - max(L_r - d_r, L_l - d_l)``: the
  loaded foot sinks to ``d``, so the belt's force follows Winter's double hump (peak 1.1 times
  the robot's 505 N) instead of a flat load. The paper's Fig. 5(b) reports a GRF "similar to
  able-bodied in shape and magnitude"; the flat load is the older choice (``weight``:
  ``q1 = H - max(L_r, L_l)``, ``H = S_z + m g / delta``, a constant 13.6 mm, 505 N). The shape
  decides the knee's energy. Over the 10 s walk, a knee that tracks exactly does +176.9 J of
  work on the flat load (+240.8 J in stance, -63.9 J in swing) and pays 161.4 J of copper
  loss: -338.3 J at the capacitor. On Winter's load it does +37.4 J (+109.5 J in stance) and
  pays 47.2 J: -84.6 J, where the paper's P1 loses 37.75 J (``tracking_budget`` of
  ``exo_plant.models.prosthesis3``; the simulated P1 gives -336.1 and -84.3 J; tested). The robot's
  belt force follows Winter's within 0.01 BW from heel strike to 36 % of the stride; from
  there the swinging leg, reaching forward, reaches lower, and the robot's foot unloads by
  50 % (Winter's: 64 %). Winter's second hump is the ankle's push-off, which a point foot at the
  end of the shank cannot make (the paper: "there is no ankle push-off in our simulated
  prosthesis"). The max is smoothed as ``s log(exp(x_r/s) + exp(x_l/s))``
  with ``s = 5`` mm (it exceeds the max by at most ``s log 2 = 3.5`` mm where the legs swap),
  so ``q1`` is smooth and its derivatives are exact.

Every signal is a periodic Fourier series, so the reference is smooth and periodic; it runs for
``walk_s`` seconds (the paper simulates 10 s) times the number of phases, with no jump.
"""

from __future__ import annotations

import math

import numpy as np

from exo_core.errors import ParameterError
from exo_core.units import FloatArray
from exo_plant.references.base import ReferenceSample
from exo_plant.references.winter import DEFAULT_HARMONICS, STRIDE_S, load_winter

GAIT_FREQUENCY_RAD_S = 5.46
DEFAULT_STRIDE_S = 2.0 * math.pi / GAIT_FREQUENCY_RAD_S
WALK_S = 10.0
SMOOTH_MAX_M = 0.005
_SIGNALS = ("hip_flexion_r_mean", "knee_angle_r_mean", "hip_flexion_l_mean", "knee_angle_l_mean")
_GRF_SIGNALS = ("GRF_y_r_mean", "GRF_y_l_mean")
GRF_HARMONICS = 12
HIP_MODES = ("grf", "weight")


class Prosthesis3Reference:
    """Desired ``[q1 (m, down), q2 (rad), q3 (rad)]`` for ``n_phases`` walks of ``walk_s``."""

    def __init__(
        self,
        l2_m: float,
        l3_m: float,
        stride_s: float = DEFAULT_STRIDE_S,
        n_phases: int = 1,
        walk_s: float = WALK_S,
        hip_height_m: float | None = None,
        standoff_m: float | None = None,
        depth_per_bw_m: float = 0.0,
        hip_mode: str = "weight",
    ) -> None:
        """Tabulate Winter's signals for the robot's leg (the derivation is the module's).

        Args:
            l2_m: Thigh length, m.
            l3_m: Shank length, m.
            stride_s: Stride (gait cycle) duration, s.
            n_phases: Consecutive walks of ``walk_s``.
            walk_s: Duration of one walk, s.
            hip_height_m: ``weight`` mode: the hip origin's height above the loaded foot
                (default ``l2 + l3``).
            standoff_m: ``grf`` mode: the belt's standoff ``S_z``, m (required).
            depth_per_bw_m: ``grf`` mode: the belt's depth under one body weight, m.
            hip_mode: ``grf`` (the loaded foot sinks as Winter's GRF says) or ``weight``.

        Raises:
            ParameterError: A value out of its range.
        """
        if hip_mode not in HIP_MODES:
            raise ParameterError("hip_mode", hip_mode, f"must be one of {', '.join(HIP_MODES)}")
        if hip_mode == "grf" and (standoff_m is None or not depth_per_bw_m >= 0.0):
            raise ParameterError(
                "depth_per_bw_m", depth_per_bw_m, "grf mode needs the standoff and a depth >= 0"
            )
        if n_phases < 1:
            raise ParameterError("phases", n_phases, "must be >= 1")
        if not (math.isfinite(stride_s) and 0.5 <= stride_s <= 3.0):
            raise ParameterError("stride_s", stride_s, "must be within [0.5, 3] s")
        self.stride_s = stride_s
        self._l2, self._l3 = l2_m, l3_m
        self._series = load_winter().series(_SIGNALS, DEFAULT_HARMONICS)
        self._grf = load_winter().series(_GRF_SIGNALS, GRF_HARMONICS)
        self.hip_mode = hip_mode
        self._standoff = standoff_m
        self._depth_per_bw = depth_per_bw_m
        self._scale = STRIDE_S / stride_s  # Winter time per our time
        self._n = n_phases
        self._walk_s = walk_s
        # Hip origin above the belt when the stance leg carries the load: q1 = this - h(t).
        self._hip_height = l2_m + l3_m if hip_height_m is None else hip_height_m

    @property
    def duration_s(self) -> float:
        """All phases, s."""
        return self._walk_s * self._n

    @property
    def phase_duration_s(self) -> float:
        """One walk, s."""
        return self._walk_s

    def phase_jump(self) -> tuple[FloatArray, FloatArray]:
        """The gait is periodic and continuous: no jump."""
        return np.zeros(3), np.zeros(3)

    def sample(self, t_s: float) -> ReferenceSample:
        """The reference at ``t_s``."""
        s = self.sample_many(np.array([t_s]))
        return ReferenceSample(s.q[0], s.qd[0], s.qdd[0])

    def sample_many(self, t_s: FloatArray) -> ReferenceSample:
        """Rows of ``q, qd, qdd`` at every time (clamped into ``[0, duration_s]``)."""
        t = np.clip(np.asarray(t_s, dtype=float), 0.0, self.duration_s)
        tw = (t * self._scale) % STRIDE_S
        y, yd, ydd = self._series.evaluate(tw)
        yd, ydd = yd * self._scale, ydd * self._scale**2
        # Both legs in the robot's coordinates: thigh angle and knee angle.
        th = math.pi / 2 - y[:, [0, 2]]
        thd, thdd = -yd[:, [0, 2]], -ydd[:, [0, 2]]
        kn, knd, kndd = -y[:, [1, 3]], -yd[:, [1, 3]], -ydd[:, [1, 3]]
        ext, extd, extdd = self._extent(th, thd, thdd, kn, knd, kndd)
        top = self._hip_height
        if self.hip_mode == "grf":
            g, gd, gdd = self._grf.evaluate(tw)
            c = self._depth_per_bw
            ext = ext - c * g
            extd = extd - c * gd * self._scale
            extdd = extdd - c * gdd * self._scale**2
            top = self._standoff  # type: ignore[assignment]
        h, hd, hdd = _smooth_max(ext, extd, extdd, SMOOTH_MAX_M)
        q = np.column_stack((top - h, th[:, 0], kn[:, 0]))
        qd = np.column_stack((-hd, thd[:, 0], knd[:, 0]))
        qdd = np.column_stack((-hdd, thdd[:, 0], kndd[:, 0]))
        return ReferenceSample(q, qd, qdd)

    def _extent(
        self,
        th: FloatArray,
        thd: FloatArray,
        thdd: FloatArray,
        kn: FloatArray,
        knd: FloatArray,
        kndd: FloatArray,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Vertical extent ``l2 sin th + l3 sin(th + kn)`` of each leg and its derivatives."""
        l2, l3 = self._l2, self._l3
        sh, shd, shdd = th + kn, thd + knd, thdd + kndd
        ext = l2 * np.sin(th) + l3 * np.sin(sh)
        extd = l2 * np.cos(th) * thd + l3 * np.cos(sh) * shd
        extdd = l2 * (np.cos(th) * thdd - np.sin(th) * thd**2) + l3 * (
            np.cos(sh) * shdd - np.sin(sh) * shd**2
        )
        return ext, extd, extdd


def _smooth_max(
    x: FloatArray, xd: FloatArray, xdd: FloatArray, scale: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Row-wise ``s log sum exp(x / s)`` and its first two time derivatives."""
    top = x.max(axis=1, keepdims=True)
    e = np.exp((x - top) / scale)
    w = e / e.sum(axis=1, keepdims=True)
    h = top[:, 0] + scale * np.log(e.sum(axis=1))
    hd = (w * xd).sum(axis=1)
    hdd = (w * xdd).sum(axis=1) + ((w * xd**2).sum(axis=1) - hd**2) / scale
    return h, hd, hdd
