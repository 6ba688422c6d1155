"""The decision variables of the impedance search and their decoding (Khademi et al. 2018).

Table III's bounds, searched in log10 space because they span three to four decades: a uniform
draw in log space gives each decade the same chance, and NSBBO's uniform mutation redraws in the
same space:

* ``kind = "constant"``: ``[log10 I, log10 b, log10 k, log10 Lambda_IC, log10 K_IC]``, 5 values;
* ``kind = "spline"`` (section VII-B): ``l`` knots each of I, b and k, then Lambda_IC and K_IC,
  ``3 l + 2`` values (the paper's l = 10: 32). The law draws a periodic cubic spline through the
  knots, equally spaced over the stride (``exo_controllers.laws.impedance.PeriodicProfile``).

Between its knots that spline overshoots: with knots drawn over four decades it dips below zero
for nearly every draw (measured: 0.05 % of uniform log draws of 10 stiffness knots keep k > 0),
and a negative inertia makes eq. 17's ``F_r = 1/I`` meaningless. The decoding therefore shrinks
each profile's knots towards their geometric mean, ``k_j' = exp(mu + s (ln k_j - mu))``, with
the largest ``s`` in [0, 1] (bisection) for which the spline stays inside Table III's domain at
every instant (its extrema found exactly from the roots of its derivative). ``s = 1`` (no change)
whenever the spline already stays inside. The decoded knots are what is simulated, reported and
written to the parameter file, so the file reproduces the scores exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from exo_controllers.laws.impedance import SEARCH_DOMAIN, ImpedanceParams
from exo_core.errors import ParameterError
from exo_core.units import FloatArray

KINDS = ("constant", "spline")
PROFILES = ("inertia", "damping", "stiffness")  # I (kg m^2), b (N m s), k (N m)
GAINS = ("lam_ic", "k_ic")  # Lambda_IC (1/s), K_IC (N m s)
KNOTS = 10  # section VII-B, l
_BISECTIONS = 40  # of the shrink factor s: resolution 2^-40


def n_variables(kind: str, knots: int = KNOTS) -> int:
    """5 for ``constant``, ``3 knots + 2`` for ``spline``."""
    return len(PROFILES) * (1 if kind == "constant" else knots) + len(GAINS)


def variable_names(kind: str, knots: int = KNOTS) -> tuple[str, ...]:
    """``log10 inertia``, ... or ``log10 inertia[0]`` .. per knot, in the order of ``x``."""
    per = 1 if kind == "constant" else knots
    names = [f"log10 {p}" if per == 1 else f"log10 {p}[{j}]" for p in PROFILES for j in range(per)]
    return (*names, *(f"log10 {g}" for g in GAINS))


def variable_bounds(kind: str, knots: int = KNOTS) -> tuple[FloatArray, FloatArray]:
    """Table III's domain in log10, one entry per variable: ``(xl, xu)``."""
    per = 1 if kind == "constant" else knots
    names = [p for p in PROFILES for _ in range(per)] + list(GAINS)
    low = np.log10([SEARCH_DOMAIN[n][0] for n in names])
    high = np.log10([SEARCH_DOMAIN[n][1] for n in names])
    return low, high


def profile_range(knots: Sequence[float] | FloatArray) -> tuple[float, float]:
    """Least and greatest value over the stride of the law's periodic spline through ``knots``.

    The spline is ``PeriodicProfile``'s (equally spaced knots, periodic cubic); its shape does not
    depend on the stride's length, so it is built on unit spacing. The extrema are exact: the
    knots and the spline at the roots of its derivative. One knot: that constant.

    With unit spacing the knots' second derivatives ``m`` solve the cyclic system
    ``m[i-1] + 4 m[i] + m[i+1] = 6 (y[i-1] - 2 y[i] + y[i+1])``, whose inverse depends on the
    number of knots alone (cached), and on piece ``i`` the slope is the quadratic
    ``(m[i+1] - m[i]) / 2 t^2 + m[i] t + y[i+1] - y[i] - m[i] / 3 - m[i+1] / 6`` in ``t`` in
    [0, 1] (compiled: ``prosthesis_kernel.periodic_spline_range``). The same spline as scipy's
    periodic ``CubicSpline`` (tested) at a small fraction of its cost, which matters because the
    spline repair calls this 40 times per parameter of every candidate, in the tuner's main
    process.
    """
    y = np.asarray(knots, dtype=float)
    n = len(y)
    if n == 1:
        return float(y[0]), float(y[0])
    if n < 3:
        t = np.arange(n + 1, dtype=float)
        spline = CubicSpline(t, np.append(y, y[0]), bc_type="periodic")
        roots = np.asarray(spline.derivative().roots(extrapolate=False), dtype=float)
        values = np.concatenate((y, spline(roots[np.isfinite(roots)])))
        return float(values.min()), float(values.max())
    from exo_sim.prosthesis_kernel import periodic_spline_range

    least, most = periodic_spline_range(y, _cyclic_inverse(n))
    return float(least), float(most)


@lru_cache(maxsize=16)
def _cyclic_inverse(n: int) -> FloatArray:
    """Inverse of the cyclic matrix with 4 on the diagonal and 1 beside it (``profile_range``)."""
    c = 4.0 * np.eye(n) + np.roll(np.eye(n), 1, axis=1) + np.roll(np.eye(n), -1, axis=1)
    inverse: FloatArray = np.linalg.inv(c)
    return inverse


def fit_profile_to_domain(knots: ArrayLike, low: float, high: float) -> tuple[float, ...]:
    """Knots whose spline stays within ``[low, high]`` at every instant (module docstring).

    Each knot is first clipped into ``[low, high]``; then, if the spline still leaves the domain
    between knots, the knots shrink towards their geometric mean by the largest factor
    ``s`` in [0, 1] (bisection, ``_BISECTIONS`` steps) that keeps it inside. ``s = 0`` is the
    constant ``exp(mean ln k)``, always inside.

    Args:
        knots: Knot values (physical units), one or more.
        low: Lower bound of the domain, > 0.
        high: Upper bound, > ``low``.

    Returns:
        The knots to simulate, as many as given.
    """
    k = np.clip(np.asarray(knots, dtype=float), low, high)

    def inside(values: FloatArray) -> bool:
        least, most = profile_range(values)
        return low <= least and most <= high

    if inside(k):
        return tuple(float(v) for v in k)
    log_k = np.log(k)
    mu = float(log_k.mean())
    spread = log_k - mu
    good, bad = 0.0, 1.0  # inside at s = good, outside at s = bad
    for _ in range(_BISECTIONS):
        mid = 0.5 * (good + bad)
        if inside(np.exp(mu + mid * spread)):
            good = mid
        else:
            bad = mid
    return tuple(float(v) for v in np.clip(np.exp(mu + good * spread), low, high))


def decode(x: ArrayLike, kind: str, knots: int = KNOTS) -> ImpedanceParams:
    """The impedance parameters of one decision vector (log10 values, Table III's domain).

    Args:
        x: ``n_variables(kind, knots)`` values in log10 space (the order of ``variable_names``).
        kind: ``"constant"`` or ``"spline"``.
        knots: Knots per profile (``spline``).

    Returns:
        Parameters within Table III; spline profiles shrunk to stay inside it between knots.

    Raises:
        ParameterError: ``x`` has the wrong length or is not finite.
    """
    v = np.asarray(x, dtype=float)
    n = n_variables(kind, knots)
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ParameterError("x", v.tolist(), f"need {n} finite log10 values for kind {kind!r}")
    per = 1 if kind == "constant" else knots
    values: dict[str, Any] = {}
    for i, name in enumerate(PROFILES):
        low, high = SEARCH_DOMAIN[name]
        values[name] = fit_profile_to_domain(10.0 ** v[i * per : (i + 1) * per], low, high)
    for j, name in enumerate(GAINS):
        low, high = SEARCH_DOMAIN[name]
        values[name] = float(np.clip(10.0 ** v[len(PROFILES) * per + j], low, high))
    return ImpedanceParams(**values)
