"""Fixed-step integration of ``xdot = f(x)`` with the input held over the step."""

from __future__ import annotations

from collections.abc import Callable

from exo_core.units import FloatArray


def rk4_step(f: Callable[[FloatArray], FloatArray], x: FloatArray, h_s: float) -> FloatArray:
    """One classical Runge-Kutta step (local error O(h^5)); six vector operations besides ``f``."""
    half = 0.5 * h_s
    k1 = f(x)
    k2 = f(x + half * k1)
    k3 = f(x + half * k2)
    k4 = f(x + h_s * k3)
    return x + (h_s / 6.0) * (k1 + k4 + 2.0 * (k2 + k3))
