"""Penalty terms of the prosthesis impedance tuning (Khademi et al. 2018, section V-B).

The paper folds its two kinds of infeasibility into the objectives instead of handing them to
the optimizer as constraints:

* eq. 23, the capacitor-voltage penalty ``phi = 1000 |min(V_th, min_{j,t} V_Cj(t)) - V_th|`` (V),
  added to the tracking objective f1;
* eqs 25-27, the static penalty method (Simon 2013, ch. 19) for the joint-limit constraints
  ``q_j(t) >= rho_j`` (knee hyperextension): a violation magnitude
  ``G_j = max(0, rho_j - min_t q_j(t))^beta`` (eq. 26), a weight ``gamma_j`` that steps up with G
  through the thresholds T and weights R (eq. 27), and the extra objective
  ``f3 = sum_j gamma_j G_j`` (eq. 25). The functions here are for one joint; sum over joints.

Angles are rad (the knee angle is flexion-positive, so hyperextension is negative), and T is in
the units of G, rad^beta. That the paper used rad is checked by its own numbers: Table V's
W = (0, 1, 0) point has 6.23 deg of hyperextension against rho = -2.3 deg, so
G = (3.93 deg in rad)^1.5 = 0.0180, which lies in (T1, T2], gamma = R2 = 3 and f3 = 0.0539; the
table lists 0.0541 (tested).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np

from exo_core.errors import ParameterError

BETA: Final = 1.5  # eq. 33, exponent of the violation magnitude
WEIGHTS: Final = (1.0, 3.0, 10.0, 20.0, 50.0, 100.0)  # eq. 33, R_1 .. R_p (p = 6)
THRESHOLDS: Final = (0.01, 0.02, 0.04, 0.06, 0.09)  # eq. 33, T_1 .. T_{p-1}, rad^beta
RHO_KNEE_RAD: Final = math.radians(-2.3)  # section VI-C, knee hyperextension limit
VOLTAGE_PENALTY_SCALE: Final = 1000.0  # eq. 23, 1 / V


def voltage_penalty(v_min: float, v_th: float) -> float:
    """Eq. 23: ``1000 |min(V_th, v_min) - V_th|``, zero while the capacitor stays above V_th.

    Args:
        v_min: Lowest capacitor voltage over the run and the semi-active joints, V.
        v_th: Minimum acceptable voltage V_th, V.

    Returns:
        The penalty phi added to f1 (the paper's "implicit scaling" makes 1 V cost 1000 rad).

    Raises:
        ParameterError: ``v_min`` or ``v_th`` is not finite.
    """
    _require_finite("v_min", v_min)
    _require_finite("v_th", v_th)
    return VOLTAGE_PENALTY_SCALE * abs(min(v_th, v_min) - v_th)


def constraint_violation(q_min: float, rho: float, beta: float = BETA) -> float:
    """Eq. 26: ``G = max(0, -q_min + rho)^beta`` for the constraint ``q(t) >= rho``.

    Args:
        q_min: Lowest joint displacement over the run, ``min_t q(t)``, rad.
        rho: The limit rho (e.g. ``RHO_KNEE_RAD``), rad.
        beta: Positive exponent (eq. 33: 1.5).

    Returns:
        The violation magnitude G, rad^beta; 0 when the constraint holds.

    Raises:
        ParameterError: ``q_min`` or ``rho`` is not finite, or ``beta`` is not positive.
    """
    _require_finite("q_min", q_min)
    _require_finite("rho", rho)
    if not (math.isfinite(beta) and beta > 0.0):
        raise ParameterError("beta", beta, "must be a finite number > 0")
    return float(max(0.0, rho - q_min) ** beta)


def penalty_weight(
    G: float, thresholds: Sequence[float] = THRESHOLDS, weights: Sequence[float] = WEIGHTS
) -> float:
    """Eq. 27: the static-penalty weight gamma of a violation magnitude G.

    ``gamma = 0`` for ``G = 0``, ``R_1`` for ``G`` in ``(0, T_1]``, ``R_k`` for ``G`` in
    ``(T_{k-1}, T_k]`` and ``R_p`` above ``T_{p-1}``: the intervals are closed on the right, as
    printed.

    Args:
        G: Violation magnitude from eq. 26, >= 0.
        thresholds: ``T_1 < ... < T_{p-1}``, all > 0 (eq. 33 by default).
        weights: ``R_1 .. R_p``, one more than the thresholds, each >= 0 (eq. 33 by default).

    Returns:
        gamma.

    Raises:
        ParameterError: ``G`` is negative or NaN; the thresholds are not positive and strictly
            increasing; the weights are not one more than the thresholds or are negative.
    """
    if math.isnan(G) or G < 0.0:
        raise ParameterError("G", G, "a violation magnitude must be >= 0")
    t = _check_levels(thresholds, weights)
    if G == 0.0:
        return 0.0
    level = int(np.searchsorted(t, G, side="left"))  # thresholds strictly below G
    return float(weights[level])


def static_penalty(
    q_min: float,
    rho: float,
    beta: float = BETA,
    thresholds: Sequence[float] = THRESHOLDS,
    weights: Sequence[float] = WEIGHTS,
) -> float:
    """Eq. 25 for one joint: ``gamma(G) * G`` with G from eq. 26 and gamma from eq. 27.

    Args:
        q_min: Lowest joint displacement over the run, rad.
        rho: The limit of ``q(t) >= rho``, rad.
        beta: Exponent of eq. 26.
        thresholds: T of eq. 27, rad^beta.
        weights: R of eq. 27.

    Returns:
        This joint's term of f3 (the paper's "constraint violation" column of Tables V, VI).

    Raises:
        ParameterError: As ``constraint_violation`` and ``penalty_weight``.
    """
    g = constraint_violation(q_min, rho, beta)
    return penalty_weight(g, thresholds, weights) * g


@dataclass(frozen=True)
class StaticPenalty:
    """The parameters of eqs 26-27 as one validated value; defaults are eq. 33.

    Attributes:
        beta: Exponent of the violation magnitude.
        thresholds: ``T_1 .. T_{p-1}``, rad^beta, strictly increasing, > 0.
        weights: ``R_1 .. R_p``, >= 0.
    """

    beta: float = BETA
    thresholds: tuple[float, ...] = THRESHOLDS
    weights: tuple[float, ...] = WEIGHTS

    def __post_init__(self) -> None:
        if not (math.isfinite(self.beta) and self.beta > 0.0):
            raise ParameterError("beta", self.beta, "must be a finite number > 0")
        _check_levels(self.thresholds, self.weights)

    def f3(self, q_min: float, rho: float) -> float:
        """Eq. 25 for one joint with these parameters (see ``static_penalty``)."""
        return static_penalty(q_min, rho, self.beta, self.thresholds, self.weights)


def _check_levels(thresholds: Sequence[float], weights: Sequence[float]) -> np.ndarray:
    t = np.asarray(thresholds, dtype=float)
    r = np.asarray(weights, dtype=float)
    if t.ndim != 1 or not np.all(np.isfinite(t)) or np.any(t <= 0.0) or np.any(np.diff(t) <= 0.0):
        raise ParameterError(
            "thresholds", tuple(thresholds), "must be finite, > 0 and strictly increasing"
        )
    if r.ndim != 1 or len(r) != len(t) + 1 or not np.all(np.isfinite(r)) or np.any(r < 0.0):
        raise ParameterError(
            "weights", tuple(weights), f"need len(thresholds) + 1 = {len(t) + 1} finite values >= 0"
        )
    return t


def _require_finite(name: str, value: float) -> None:
    if not math.isfinite(value):
        raise ParameterError(name, value, "must be finite")
