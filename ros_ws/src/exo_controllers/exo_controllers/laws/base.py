"""What every control law offers, and the reference-tracking part they share."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from exo_core.config import MAX_STEPS
from exo_core.errors import ParameterError
from exo_core.units import NS_PER_S, FloatArray
from exo_plant.models.base import Model, actuated_indices
from exo_plant.references.base import Reference, ReferenceSample


class ControlLaw(Protocol):
    """``u = law(t, q, qd)`` in the model's generalized coordinates."""

    joint_names: tuple[str, ...]

    def reference_at(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Desired position, velocity and feedforward effort at ``t_ns``."""
        ...

    def command(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """Effort (N m) for the measured state at ``t_ns``."""
        ...


MAX_TABLE_STEPS = MAX_STEPS
"""Control steps a law tabulates its reference on at most: a run's own bound
(``exo_core.config.MAX_STEPS``; about 1 GB for leg7; prosthesis3's 30 s at 20 kHz is
600 000). A period or a span past it is refused, not allocated."""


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
    With ``control_period_s`` the reference (``q0``, ``qd0`` and the acceleration ``qdd0``, which
    the computed-torque family feeds forward through the measured-state dynamics) and ``u0`` are
    tabulated at start-up on the grid ``t_k = k * period`` over the whole reference (one vectorized
    evaluation), so a step costs a table look-up; a stamp off the grid is evaluated directly (and
    cached), with the same result to rounding.
    """

    def __init__(
        self, model: Model, reference: Reference, control_period_s: float | None = None
    ) -> None:
        self.model = model
        self.reference = reference
        self.joint_names = model.joint_names
        self.actuated = actuated_indices(model)
        self.command_names = tuple(self.joint_names[i] for i in self.actuated)
        # Off-grid stamps: (q0, qd0, qdd0, u0).
        self._cache: dict[int, tuple[FloatArray, FloatArray, FloatArray, FloatArray]] = {}
        self.grid_ns = 0
        self.grid_steps = 0
        if control_period_s is not None:
            if not control_period_s > 0.0:
                raise ParameterError("control_period_s", control_period_s, "must be > 0")
            self.grid_ns = round(control_period_s * NS_PER_S)
            self.grid_steps = int(reference.duration_s * NS_PER_S // self.grid_ns) + 1
            if self.grid_steps > MAX_TABLE_STEPS:
                raise ParameterError(
                    "control_period_s",
                    control_period_s,
                    f"tabulates the {reference.duration_s:g} s reference in {self.grid_steps} "
                    f"steps; at most {MAX_TABLE_STEPS} (a longer period or fewer phases)",
                )
            t = np.arange(self.grid_steps, dtype=np.float64) * (self.grid_ns / NS_PER_S)
            s = reference.sample_many(t)
            self._table = (s.q, s.qd, self._feedforward_many(t, s))
            self._acc_table = s.qdd

    @property
    def reference_table(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(q0, qd0, u0)`` at the control grid's steps, rows per step (the start-up table).

        What the batched engines tabulate from (``exo_sim``); empty without a grid.
        """
        if not self.grid_steps:
            n = self.model.nq
            empty = np.zeros((0, n))
            return empty, empty, np.zeros((0, len(self.actuated)))
        return self._table

    def _feedforward_many(self, t_s: FloatArray, s: ReferenceSample) -> FloatArray:
        """``u0`` at each time.

        The reference's own inputs where it has them (an underactuated gait), else inverse
        dynamics of the controller's model copy.
        """
        own = getattr(self.reference, "feedforward_many", None)
        if own is not None:
            return np.asarray(own(t_s))
        many = getattr(self.model, "inverse_dynamics_many", None)
        if many is not None:
            return np.asarray(many(s.q, s.qd, s.qdd))
        if len(self.actuated) != self.model.nq:
            raise ParameterError(
                "model", self.model.name, "is underactuated and its reference has no inputs"
            )
        return np.array(
            [
                self.model.inverse_dynamics(q, qd, qdd)
                for q, qd, qdd in zip(s.q, s.qd, s.qdd, strict=True)
            ]
        )

    def grid_index(self, t_ns: int) -> int:
        """Row of ``t_ns`` in the tables, or -1 when it is off the grid."""
        if self.grid_ns:
            k, r = divmod(t_ns, self.grid_ns)
            if r == 0 and 0 <= k < self.grid_steps:
                return k
        return -1

    def _off_grid(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(q0, qd0, qdd0, u0)`` evaluated directly at ``t_ns``, cached."""
        hit = self._cache.get(t_ns)
        if hit is None:
            t = t_ns / NS_PER_S
            s = self.reference.sample(t)
            many = ReferenceSample(s.q[np.newaxis], s.qd[np.newaxis], s.qdd[np.newaxis])
            hit = (s.q, s.qd, s.qdd, self._feedforward_many(np.array([t]), many)[0])
            if len(self._cache) < 100_000:
                self._cache[t_ns] = hit
        return hit

    def reference_at(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Desired ``q0``, ``qd0`` and feedforward ``u0`` at ``t_ns``."""
        k = self.grid_index(t_ns)
        if k >= 0:
            q, qd, u0 = self._table
            return q[k], qd[k], u0[k]
        q0, qd0, _, u0 = self._off_grid(t_ns)
        return q0, qd0, u0

    def reference_acc_at(self, t_ns: int) -> FloatArray:
        """Desired acceleration ``qdd0`` at ``t_ns`` (rad/s^2), from the same table or cache."""
        k = self.grid_index(t_ns)
        if k >= 0:
            acc: FloatArray = self._acc_table[k]
            return acc
        return self._off_grid(t_ns)[2]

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
