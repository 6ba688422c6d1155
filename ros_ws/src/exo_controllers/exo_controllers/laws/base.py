"""What every control law offers, and the reference-tracking part they share."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from exo_core.errors import ParameterError
from exo_core.units import FloatArray
from exo_plant.models.base import Model, actuated_indices
from exo_plant.references.base import Reference
from exo_plant.references.table import ReferenceTable


class ControlLaw(Protocol):
    """``u = law(t, q, qd)`` in the model's generalized coordinates."""

    joint_names: tuple[str, ...]

    def reference_at(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Desired position, velocity and feedforward effort at ``t_ns``."""
        ...

    def command(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """Effort (N m) for the measured state at ``t_ns``."""
        ...


@runtime_checkable
class GroundReactionLaw(ControlLaw, Protocol):
    """A law that feeds back the measured ground reaction (prosthesis3's ``impedance``).

    Whoever runs it (the headless loop, the controller node) hands it the force measured with
    each state before asking for that state's command; the graph subscribes it to
    ``/ground_reaction``. ``isinstance(law, GroundReactionLaw)`` tells the two kinds apart.
    """

    def set_ground_reaction(self, fx_n: float, fz_n: float) -> None:
        """The measured force on the foot (N, x forward, z up) for the next command."""
        ...


@runtime_checkable
class StatefulLaw(ControlLaw, Protocol):
    """A law with memory (PID's integral, the impedance law's compensator).

    ``reset`` forgets it: when the law takes over control, and after it gave a non-finite
    answer, so that no non-finite value stays in it.
    """

    def reset(self) -> None:
        """Forget the memory: the next command starts afresh."""
        ...


@runtime_checkable
class AdvisoryLaw(ControlLaw, Protocol):
    """A law that can say what is doubtful about its settings (accepted, not refused)."""

    def warnings(self) -> list[str]:
        """One line per doubtful setting (the node logs them, ``exo`` prints them)."""
        ...


class TrackingLaw:
    """Reference plus inverse-dynamics feedforward ``u0 = M(q0) qdd0 + h(q0, qd0)``.

    ``u0`` comes from the CONTROLLER's model copy, which may differ from the plant's (mass scale).
    The reference, ``qdd0`` (which the computed-torque family feeds forward through the
    measured-state dynamics) and ``u0`` are an ``exo_plant.references.table.ReferenceTable`` on
    that copy: tabulated at start-up on the grid ``t_k = k * control_period_s`` over the whole
    reference, a stamp off the grid evaluated directly, equal to rounding. The plant publishes
    the same table on its own model as ``/reference``.
    """

    def __init__(
        self, model: Model, reference: Reference, control_period_s: float | None = None
    ) -> None:
        self.model = model
        self.reference = reference
        self.joint_names = model.joint_names
        self.actuated = actuated_indices(model)
        self.command_names = tuple(self.joint_names[i] for i in self.actuated)
        self.table = ReferenceTable(model, reference, control_period_s)

    @property
    def grid_ns(self) -> int:
        """The control grid's period, ns (0: no grid); the table's."""
        return self.table.grid_ns

    @property
    def grid_steps(self) -> int:
        """Rows of the control grid over the reference (0: no grid); the table's."""
        return self.table.grid_steps

    @property
    def reference_table(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(q0, qd0, u0)`` at the control grid's steps, rows per step (the start-up table).

        What the batched engines tabulate from (``exo_sim``); empty without a grid.
        """
        return self.table.rows

    def grid_index(self, t_ns: int) -> int:
        """Row of ``t_ns`` in the tables, or -1 when it is off the grid."""
        return self.table.grid_index(t_ns)

    def reference_at(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Desired ``q0``, ``qd0`` and feedforward ``u0`` at ``t_ns``."""
        return self.table.at(t_ns)

    def reference_acc_at(self, t_ns: int) -> FloatArray:
        """Desired acceleration ``qdd0`` at ``t_ns`` (rad/s^2), from the same table or cache."""
        return self.table.acc_at(t_ns)

    def state_error(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``x - x0(t)`` with ``x = [q, qd]``."""
        q0, qd0, _ = self.reference_at(t_ns)
        return np.concatenate((q - q0, qd - qd0))


def joint_gains(
    name: str, values: Sequence[float], n: int | None, *, positive: bool = False
) -> FloatArray:
    """Per-joint gains as an array, rejecting the wrong length (``n``; None: any) or sign.

    Every entry must be finite and ``>= 0`` (``> 0`` with ``positive``): a negative position or
    velocity gain destabilizes the error dynamics by construction, and a divisor such as a
    boundary layer must not be zero. The configuration (before the model's size is known) and
    the laws share this check, so both name the same parameter with the same rule.
    """
    if n is not None and len(values) != n:
        raise ParameterError(name, list(values), f"must have {n} entries, one per joint")
    for v in values:
        if not (math.isfinite(v) and (v > 0.0 if positive else v >= 0.0)):
            rule = "> 0" if positive else ">= 0"
            raise ParameterError(name, list(values), f"every entry must be finite and {rule}")
    return np.array(values, dtype=float)
