"""Design of experiments and response surfaces (pure numpy).

``box_behnken``: the three-level design of Box & Behnken (1960) built from factor pairs: for every
pair of factors the four corners ``(+-1, +-1)`` with all other factors at their centre, plus
centre points. For 3-5 factors this is the classical design; for more factors the classical
tables use balanced incomplete blocks of 3-4 factors (170 runs for 10) which we do not
reproduce; the pairs construction (4 * C(k, 2) runs: 180 for 10) has the same three levels, no
corner of the cube, and more than enough runs for the 66 terms of a full quadratic in 10
factors. Nothing in scipy or numpy builds these designs.

``QuadraticSurface``: the full second-order model (constant, linear, squares, interactions) by
least squares, with R^2 and adjusted R^2 as the paper reports them.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from exo_core.errors import ParameterError

FloatArray = NDArray[np.float64]


def box_behnken(k: int, center_points: int = 6) -> FloatArray:
    """Coded design (levels -1, 0, +1), shape ``(4 C(k,2) + center_points, k)``."""
    if k < 3:
        raise ParameterError("factors", k, "a Box-Behnken design needs >= 3 factors")
    if center_points < 1:
        raise ParameterError("center_points", center_points, "must be >= 1")
    runs = []
    for i, j in itertools.combinations(range(k), 2):
        for a, b in itertools.product((-1.0, 1.0), repeat=2):
            row = np.zeros(k)
            row[i], row[j] = a, b
            runs.append(row)
    runs += [np.zeros(k)] * center_points
    return np.array(runs)


def decode(coded: FloatArray, low: FloatArray, high: FloatArray) -> FloatArray:
    """Map coded levels -1 / 0 / +1 to ``low`` / centre / ``high`` per factor."""
    centre, half = 0.5 * (low + high), 0.5 * (high - low)
    return np.asarray(centre + coded * half)


def _features(x: FloatArray) -> FloatArray:
    x = np.atleast_2d(x)
    k = x.shape[1]
    cols = [np.ones(len(x)), *x.T]
    cols += [x[:, i] * x[:, j] for i, j in itertools.combinations_with_replacement(range(k), 2)]
    return np.column_stack(cols)


@dataclass(frozen=True)
class QuadraticSurface:
    """``y = b0 + sum b_i x_i + sum_{i <= j} b_ij x_i x_j`` fitted by least squares."""

    coefficients: FloatArray
    r2: float
    adjusted_r2: float

    @staticmethod
    def fit(x: FloatArray, y: FloatArray) -> QuadraticSurface:
        """Fit to rows ``x`` (N, k) and responses ``y`` (N,)."""
        features = _features(x)
        n, p = features.shape
        if n <= p:
            raise ParameterError("runs", n, f"a full quadratic in {x.shape[1]} factors needs > {p}")
        coefficients, *_ = np.linalg.lstsq(features, y, rcond=None)
        residual = y - features @ coefficients
        total = float(((y - y.mean()) ** 2).sum())
        r2 = 1.0 - float((residual**2).sum()) / total if total > 0.0 else 1.0
        adjusted = 1.0 - (1.0 - r2) * (n - 1) / (n - p)
        return QuadraticSurface(coefficients, r2, adjusted)

    def predict(self, x: FloatArray) -> FloatArray:
        """The surface at rows ``x``."""
        return np.asarray(_features(x) @ self.coefficients)
