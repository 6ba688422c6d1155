"""Fixed-step integration of ``xdot = f(x)`` with the input held over the step.

``INTEGRATORS`` names the schemes a plant may use (``PlantConfig.integrator``): ``rk4``, the
reference (``rk4_step``; for every model), and ``rosenbrock``, a two-stage Rosenbrock-W step
for stiff contact, compiled, which only walker9 has (``exo_plant.models.walker9_kernel``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the command line reads the names without numpy
    from exo_core.units import FloatArray

INTEGRATORS = ("rk4", "rosenbrock")
# The models each non-reference scheme is written for.
INTEGRATOR_MODELS = {"rosenbrock": ("walker9",)}


def rk4_step(f: Callable[[FloatArray], FloatArray], x: FloatArray, h_s: float) -> FloatArray:
    """One classical Runge-Kutta step (local error O(h^5)); six vector operations besides ``f``."""
    half = 0.5 * h_s
    k1 = f(x)
    k2 = f(x + half * k1)
    k3 = f(x + half * k2)
    k4 = f(x + h_s * k3)
    return x + (h_s / 6.0) * (k1 + k4 + 2.0 * (k2 + k3))
