"""Winter's normal walking data (1.325 m/s, stride 1.1396 s), smoothed by periodic Fourier series.

Source: ``shared/data/winter_normal_50nodes.csv`` (BioMAC-Sim-Toolbox ``Winter_normal.mat``),
copied into this package as ``data/winter_normal_50nodes.csv``. Angles are rad with hip + =
flexion, knee + = hyperextension (so flexion is negative), ankle + = dorsiflexion; ground
reaction forces are in body weights. The 50 nodes cover 0-98 % of the stride; the signals are
periodic, so each is fitted by least squares with a truncated Fourier series, which gives
velocities and accelerations analytically.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import cache
from importlib import resources

import numpy as np

from exo_core.units import FloatArray

STRIDE_S = 1.1396
SPEED_M_S = 1.325
DEFAULT_HARMONICS = 8


@dataclass(frozen=True)
class FourierSeries:
    """``y(t) = a0 + sum_k a_k cos(k w t) + b_k sin(k w t)`` for several signals at once.

    ``coeffs`` has shape ``(1 + 2 H, n_signals)``: the constant, then cosines, then sines.
    """

    period_s: float
    coeffs: FloatArray

    @property
    def harmonics(self) -> int:
        """Number of harmonics H."""
        return int(self.coeffs.shape[0] - 1) // 2

    @staticmethod
    def fit(t_s: FloatArray, y: FloatArray, period_s: float, harmonics: int) -> FourierSeries:
        """Least-squares fit of ``y`` (shape ``(N, n)``) sampled at ``t_s``."""
        basis = _basis(np.asarray(t_s, dtype=float), period_s, harmonics)[0]
        coeffs, *_ = np.linalg.lstsq(basis, np.asarray(y, dtype=float), rcond=None)
        return FourierSeries(period_s, coeffs)

    def evaluate(self, t_s: float | FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Values, first and second time derivatives.

        Shape ``(n,)`` for a scalar time, ``(N, n)`` for ``N`` times.
        """
        t = np.asarray(t_s, dtype=float)
        b0, b1, b2 = _basis(np.atleast_1d(t), self.period_s, self.harmonics)
        y, yd, ydd = b0 @ self.coeffs, b1 @ self.coeffs, b2 @ self.coeffs
        if t.ndim == 0:
            return y[0], yd[0], ydd[0]
        return y, yd, ydd


def _basis(
    t_s: FloatArray, period_s: float, harmonics: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    w = 2.0 * math.pi / period_s
    k = np.arange(1, harmonics + 1)
    arg = np.outer(t_s, k * w)
    c, s = np.cos(arg), np.sin(arg)
    one, zero = np.ones((len(t_s), 1)), np.zeros((len(t_s), 1))
    kw = k * w
    b0 = np.hstack([one, c, s])
    b1 = np.hstack([zero, -s * kw, c * kw])
    b2 = np.hstack([zero, -c * kw**2, -s * kw**2])
    return b0, b1, b2


@dataclass(frozen=True)
class WinterGait:
    """Winter's mean joint angles and vertical ground reaction, per side, over one stride."""

    pct: FloatArray  # % of the gait cycle at each node
    columns: dict[str, FloatArray]

    @property
    def t_s(self) -> FloatArray:
        """Node times within the stride, s."""
        return self.pct / 100.0 * STRIDE_S

    def series(self, names: tuple[str, ...], harmonics: int = DEFAULT_HARMONICS) -> FourierSeries:
        """Periodic Fourier fit of the named mean columns (e.g. ``hip_flexion_l_mean``)."""
        y = np.column_stack([self.columns[n] for n in names])
        return FourierSeries.fit(self.t_s, y, STRIDE_S, harmonics)

    def crossing_pct(self, column: str, threshold: float, rising: bool) -> float:
        """First % of the cycle where ``column`` crosses ``threshold`` (linear interpolation)."""
        y = self.columns[column]
        pct = np.append(self.pct, 100.0)
        y = np.append(y, y[0])
        for i in range(len(y) - 1):
            a, b = y[i] - threshold, y[i + 1] - threshold
            if (rising and a < 0.0 <= b) or (not rising and a >= 0.0 > b):
                return float(pct[i] + (pct[i + 1] - pct[i]) * a / (a - b))
        raise ValueError(f"{column} never crosses {threshold}")


@cache
def load_winter() -> WinterGait:
    """Read the packaged CSV (cached: the data never change)."""
    text = resources.files("exo_plant").joinpath("data/winter_normal_50nodes.csv").read_text()
    rows = [r for r in csv.reader(line for line in text.splitlines() if not line.startswith("#"))]
    header, body = rows[0], rows[1:]
    data = np.array([[float(v) for v in r] for r in body])
    cols = {name: data[:, i] for i, name in enumerate(header)}
    return WinterGait(pct=cols.pop("pct_gait_cycle"), columns=cols)
