"""The interface every dynamics model offers to the plant core, the controllers and the tuner."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from exo_core.units import FloatArray


class Model(Protocol):
    """A fully actuated rigid-body model ``M(q) qdd + h(q, qd) = u + J_hip(q)^T f_hip``.

    Coordinates ``q`` are the model's generalized coordinates (each model documents them);
    ``u`` are the generalized forces conjugate to ``q`` (N m for angles).
    """

    name: str
    joint_names: tuple[str, ...]

    @property
    def nq(self) -> int:
        """Number of generalized coordinates (= velocities = inputs)."""
        ...

    def acceleration(
        self, q: FloatArray, qd: FloatArray, u: FloatArray, hip_force_x_n: float = 0.0
    ) -> FloatArray:
        """Forward dynamics: ``qdd`` for state ``(q, qd)``, input ``u`` and a fore-aft hip force."""
        ...

    def internal_state(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """The integrator's state for ``(q, qd)``; a model may integrate in other coordinates."""
        ...

    def generalized_state(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(q, qd)`` of an integrator state."""
        ...

    def rhs(self, u: FloatArray, hip_force_x_n: float) -> Callable[[FloatArray], FloatArray]:
        """``xdot = f(x)`` in integrator coordinates with ``u`` and the hip force held constant."""
        ...

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """The input ``u`` that produces ``qdd`` at ``(q, qd)`` with no hip force."""
        ...

    def linearize(
        self, q: FloatArray, qd: FloatArray, u: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Continuous-time ``(A, B)`` of ``xdot = f(x, u)``, ``x = [q, qd]``, about a point."""
        ...

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """Joint-space inertia matrix in the model's coordinates."""
        ...

    def energy(self, q: FloatArray, qd: FloatArray) -> tuple[float, float]:
        """Kinetic and potential energy (J); potential is zero at the model's origin height."""
        ...


def actuated_indices(model: Model) -> tuple[int, ...]:
    """Coordinates the inputs act on, in input order (all of them for a fully actuated model)."""
    return tuple(getattr(model, "actuated", range(model.nq)))


def default_substeps(model: Model, integrator: str = "rk4") -> int:
    """Integrator steps per control period a model needs at 1 kHz (stiff contact needs more).

    RK4's is the model's ``default_substeps``; another integrator's is the model's
    ``default_substeps_<integrator>`` (walker9's ``rosenbrock``: 2), else 1.
    """
    if integrator != "rk4":
        return int(getattr(model, f"default_substeps_{integrator}", 1))
    return int(getattr(model, "default_substeps", 1))


def default_integrator(model: Model) -> str:
    """The integrator a plant of ``model`` uses when its scenario names none.

    ``rk4`` unless the model has a faster one at least as accurate: walker9's ``rosenbrock``.
    """
    return str(getattr(model, "default_integrator", "rk4"))
