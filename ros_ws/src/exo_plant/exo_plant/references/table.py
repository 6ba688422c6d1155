"""A reference and its nominal effort on a model, tabulated on the control grid.

One definition of what is tracked: the plant publishes it on ``/reference`` before each state
(the topic any controller can track without importing this project), and every law that
tracks a reference holds one (``exo_controllers.laws.base.TrackingLaw``), on its own model copy.

The nominal effort is ``u0 = M(q0) qdd0 + h(q0, qd0)`` (inverse dynamics of the model the
table is built on), or the reference's own inputs where it has them (walker9's gait, which is
underactuated). With a control period the reference (``q0``, ``qd0``, ``qdd0``) and ``u0`` are
tabulated once on ``t_k = k * period`` over the whole reference (one vectorized evaluation), so
a step costs a look-up: ``Reference.sample`` alone takes 40-180 us a call, measured. A time off
the grid is evaluated directly (and cached), equal to rounding.
"""

from __future__ import annotations

import numpy as np

from exo_core.config import MAX_STEPS
from exo_core.errors import ParameterError
from exo_core.units import NS_PER_S, FloatArray
from exo_plant.models.base import Model, actuated_indices
from exo_plant.references.base import Reference, ReferenceSample


def nominal_effort_many(
    model: Model, reference: Reference, t_s: FloatArray, s: ReferenceSample
) -> FloatArray:
    """``u0`` on the actuated coordinates at each time of ``t_s`` (``s``: the samples there).

    The reference's own inputs where it has them (an underactuated gait), else inverse dynamics
    of ``model``.
    """
    own = getattr(reference, "feedforward_many", None)
    if own is not None:
        return np.asarray(own(t_s))
    many = getattr(model, "inverse_dynamics_many", None)
    if many is not None:
        return np.asarray(many(s.q, s.qd, s.qdd))
    if len(actuated_indices(model)) != model.nq:
        raise ParameterError(
            "model", model.name, "is underactuated and its reference has no inputs"
        )
    return np.array(
        [model.inverse_dynamics(q, qd, qdd) for q, qd, qdd in zip(s.q, s.qd, s.qdd, strict=True)]
    )


class ReferenceTable:
    """``q0``, ``qd0``, ``qdd0`` and ``u0`` of a reference on a model, looked up by sim time.

    Args:
        model: the model whose inverse dynamics give ``u0``.
        reference: the reference, on that model's coordinates.
        control_period_s: the grid to tabulate on; None: every time is evaluated directly.

    Raises:
        ParameterError: the grid is not positive, or has more than ``MAX_STEPS`` steps over the
            reference (under ``control_period_s``).
    """

    def __init__(
        self, model: Model, reference: Reference, control_period_s: float | None = None
    ) -> None:
        self.model = model
        self.reference = reference
        self.actuated = actuated_indices(model)
        # Off-grid stamps: (q0, qd0, qdd0, u0).
        self._cache: dict[int, tuple[FloatArray, FloatArray, FloatArray, FloatArray]] = {}
        self._end: tuple[FloatArray, FloatArray, FloatArray, FloatArray] | None = None  # past it
        self.grid_ns = 0
        self.grid_steps = 0
        if control_period_s is None:
            return
        if not control_period_s > 0.0:
            raise ParameterError("control_period_s", control_period_s, "must be > 0")
        self.grid_ns = round(control_period_s * NS_PER_S)
        self.grid_steps = int(reference.duration_s * NS_PER_S // self.grid_ns) + 1
        if self.grid_steps > MAX_STEPS:
            raise ParameterError(
                "control_period_s",
                control_period_s,
                f"tabulates the {reference.duration_s:g} s reference in {self.grid_steps} "
                f"steps; at most {MAX_STEPS} (a longer period or fewer phases)",
            )
        t = np.arange(self.grid_steps, dtype=np.float64) * (self.grid_ns / NS_PER_S)
        s = reference.sample_many(t)
        self._table = (s.q, s.qd, nominal_effort_many(model, reference, t, s))
        self._acc_table = s.qdd

    @property
    def rows(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(q0, qd0, u0)`` at the grid's steps, rows per step; empty without a grid."""
        if not self.grid_steps:
            empty = np.zeros((0, self.model.nq))
            return empty, empty, np.zeros((0, len(self.actuated)))
        return self._table

    def grid_index(self, t_ns: int) -> int:
        """Row of ``t_ns`` in the tables, or -1 when it is off the grid."""
        if self.grid_ns:
            k, r = divmod(t_ns, self.grid_ns)
            if r == 0 and 0 <= k < self.grid_steps:
                return k
        return -1

    def _off_grid(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(q0, qd0, qdd0, u0)`` evaluated directly at ``t_ns``, cached.

        Past the reference's end every time gives the end's values (``Reference.sample``
        clamps into its span; ssp4's clamps the phase's local time, which a time within
        rounding of the end can miss by an ulp, so they are evaluated well past it), so they
        are made once. A run that goes on past the end (the plant warns of it) then looks them
        up instead of evaluating the reference, which took 190 us a call, three calls a step on
        ssp4 (its graph step 3.5x longer).
        """
        t = t_ns / NS_PER_S
        end = self.reference.duration_s
        if t > end:
            if self._end is None:  # evaluated well past the end, where every clamp has acted
                self._end = self._evaluate(2.0 * end + 1.0)
            return self._end
        hit = self._cache.get(t_ns)
        if hit is None:
            hit = self._evaluate(t)
            if len(self._cache) < 100_000:
                self._cache[t_ns] = hit
        return hit

    def _evaluate(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        s = self.reference.sample(t)
        many = ReferenceSample(s.q[np.newaxis], s.qd[np.newaxis], s.qdd[np.newaxis])
        u0 = nominal_effort_many(self.model, self.reference, np.array([t]), many)[0]
        return s.q, s.qd, s.qdd, u0

    def at(self, t_ns: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``q0``, ``qd0`` and ``u0`` at ``t_ns``."""
        k = self.grid_index(t_ns)
        if k >= 0:
            q, qd, u0 = self._table
            return q[k], qd[k], u0[k]
        q0, qd0, _, u0 = self._off_grid(t_ns)
        return q0, qd0, u0

    def acc_at(self, t_ns: int) -> FloatArray:
        """``qdd0`` at ``t_ns`` (rad/s^2), from the same table or cache."""
        k = self.grid_index(t_ns)
        if k >= 0:
            acc: FloatArray = self._acc_table[k]
            return acc
        return self._off_grid(t_ns)[2]
