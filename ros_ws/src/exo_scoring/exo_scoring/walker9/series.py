"""The aligned samples of a walker9 run, from a headless ``Trajectory`` or a ``RunData`` (bag)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from exo_core.errors import ScoringError
from exo_core.records import RunData
from exo_core.units import FloatArray
from exo_scoring.walker9.coordinates import (
    COORDINATE_NAMES,
    N_JOINTS,
    NQ,
    OptimalGait,
    checked_array,
    packaged_gait,
)
from exo_scoring.walker9.measures import state_error

if TYPE_CHECKING:
    from exo_core.records import Trajectory


@dataclass(frozen=True)
class Walker9Series:
    """The aligned samples of one walker9 run that the scores need.

    Sample ``k`` is the state at ``t_k``, from which the command of control period ``k`` (from
    ``t_k`` to ``t_{k+1}``) was computed; the torque arrays have one row per period, i.e. one
    fewer than the states.

    Attributes:
        t_s: State sample times, s, shape (n,), non-decreasing, n >= 2.
        q, qd: True coordinates and rates, shape (n, 9) (``COORDINATE_NAMES``).
        q_ref, qd_ref: The optimal gait ``x_o`` at ``t_k``, shape (n, 9).
        torque: The six joint torques applied over each period, N m, shape (n - 1, 6).
        u_ff: The optimal gait's torque ``u_o(t_k)`` of each period, N m, shape (n - 1, 6).

    Raises:
        ScoringError: Shapes disagree, fewer than two samples, or time runs backwards.
    """

    t_s: FloatArray
    q: FloatArray
    qd: FloatArray
    q_ref: FloatArray
    qd_ref: FloatArray
    torque: FloatArray
    u_ff: FloatArray

    def __post_init__(self) -> None:
        t = checked_array("t_s", self.t_s, (None,))
        n = t.shape[0]
        if n < 2:
            raise ScoringError(f"a walker9 run needs at least two samples, got {n}")
        if np.any(np.diff(t) < 0.0):
            raise ScoringError("t_s must be non-decreasing")
        for name in ("q", "qd", "q_ref", "qd_ref"):
            checked_array(name, getattr(self, name), (n, NQ))
        for name in ("torque", "u_ff"):
            checked_array(name, getattr(self, name), (n - 1, N_JOINTS))

    @property
    def error(self) -> FloatArray:
        """``y = x - x_o`` at every sample, (n, 18)."""
        return state_error(self.q, self.qd, self.q_ref, self.qd_ref)


def series_from_trajectory(traj: Trajectory) -> Walker9Series:
    """The series of a headless walker9 run.

    Period ``k``'s torque is ``effort_applied[k + 1]`` (the plant reports the effort held over
    the period ending at each state), its feedforward ``u_ff[k]``.

    Raises:
        ScoringError: The trajectory is not a walker9 run.
    """
    if tuple(traj.joint_names) != COORDINATE_NAMES:
        raise ScoringError(
            f"not a walker9 run: joints {list(traj.joint_names)}, expected {list(COORDINATE_NAMES)}"
        )
    return Walker9Series(
        t_s=np.asarray(traj.t_ns, dtype=np.float64) * 1e-9,
        q=traj.q,
        qd=traj.qd,
        q_ref=traj.q_ref,
        qd_ref=traj.qd_ref,
        torque=traj.effort_applied[1:, 3:],
        u_ff=traj.u_ff[:-1],
    )


def is_walker9_run(run: RunData) -> bool:
    """Whether ``run`` holds every walker9 coordinate (a bag names its model only so)."""
    return set(COORDINATE_NAMES) <= set(run.joint_names)


def series_from_run_data(run: RunData, reference: OptimalGait | None = None) -> Walker9Series:
    """The series of a scored run (a bag, or ``run_data_from_trajectory``).

    ``RunData`` carries no feedforward, so ``u_o(t_k)`` is taken from ``reference`` (default:
    the packaged optimal gait with enough cycles to cover the run, which is the controller's
    feedforward for every ``pd`` run on walker9). Columns are matched by joint name.

    Raises:
        ScoringError: The run lacks a walker9 coordinate.
    """
    index = {name: i for i, name in enumerate(run.joint_names)}
    missing = [name for name in COORDINATE_NAMES if name not in index]
    if missing:
        raise ScoringError(f"not a walker9 run: joints {missing} missing")
    cols = [index[name] for name in COORDINATE_NAMES]
    t = run.t_s
    gait = packaged_gait(float(t[-1])) if reference is None else reference
    return Walker9Series(
        t_s=t,
        q=run.q[:, cols],
        qd=run.qd[:, cols],
        q_ref=run.q_ref[:, cols],
        qd_ref=run.qd_ref[:, cols],
        torque=run.effort[1:, cols[3:]],
        u_ff=np.asarray(gait.feedforward_many(t[:-1]), dtype=np.float64),
    )
