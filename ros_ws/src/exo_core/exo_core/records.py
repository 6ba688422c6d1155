"""The records of a run, shared by their producers and their consumers.

``Trajectory`` is one row per control step of a headless run (the engines make it); ``RunData``
is the aligned series the metrics need, from a trajectory or from a bag (scoring reads it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields

import numpy as np
import numpy.typing as npt

from exo_core.errors import ScoringError
from exo_core.units import FloatArray


@dataclass(frozen=True)
class ProsthesisChannels:
    """prosthesis3's own sensors, one row per control step of its ``Trajectory``.

    The same quantities as the plant's ``GroundReaction``, ``KneeEnergy`` and ``DriveInput``
    (``exo_plant.sensors``) at each state: the belt's force (N, x forward, z up), the knee's
    capacitor (V, C, J) and energy integrals (J), and what the knee drive realised over the
    period that ended there (zero on row 0).
    """

    grf_x_n: FloatArray
    grf_z_n: FloatArray
    capacitor_v: FloatArray
    capacitor_c: FloatArray
    capacitor_j: FloatArray
    e_mech_j: FloatArray
    e_loss_j: FloatArray
    e_backup_j: FloatArray
    r3: FloatArray
    r3_limited: npt.NDArray[np.bool_]
    backup: npt.NDArray[np.bool_]

    @classmethod
    def from_rows(cls, rows: Sequence[Sequence[float]]) -> ProsthesisChannels:
        """The channels of per-step rows, each in the order of the fields."""
        a = np.array(rows, dtype=float).reshape(len(rows), len(fields(cls)))
        c = [np.ascontiguousarray(a[:, i]) for i in range(a.shape[1])]
        return cls(
            grf_x_n=c[0],
            grf_z_n=c[1],
            capacitor_v=c[2],
            capacitor_c=c[3],
            capacitor_j=c[4],
            e_mech_j=c[5],
            e_loss_j=c[6],
            e_backup_j=c[7],
            r3=c[8],
            r3_limited=c[9] != 0.0,
            backup=c[10] != 0.0,
        )


@dataclass(frozen=True)
class Trajectory:
    """One run, one row per control step ``k = 0 .. n`` (the last row has no command)."""

    joint_names: tuple[str, ...]
    t_ns: np.ndarray
    q: FloatArray  # true positions, rad
    q_measured: FloatArray
    qd: FloatArray
    effort_applied: FloatArray  # held over the period ending at t_k
    command: FloatArray  # the law's answer at t_k (NaN on the last row)
    q_ref: FloatArray
    qd_ref: FloatArray
    u_ff: FloatArray
    unanswered: int
    fallen_ns: int | None = None  # sim time of a fall (the run ended there), if any
    # The model's own sensors per row (prosthesis3's belt force and knee); None for the others.
    prosthesis: ProsthesisChannels | None = None
    stats: Mapping[str, int] = field(default_factory=dict)  # the plant's step counts
    # Sim time of the first state past STATE_LIMIT or non-finite: the run ended at the row
    # before it (``exo_plant.plant_core.run_verdict``), if any.
    diverged_ns: int | None = None


@dataclass(frozen=True)
class RunData:
    """The time series of one run that the metrics need, already aligned on common stamps.

    Attributes:
        t_s: Sample times, s, shape (N,), non-decreasing.
        joint_names: Names of the n joints, the column order of the arrays.
        q: True joint positions, rad, shape (N, n).
        qd: True joint velocities, rad/s, shape (N, n).
        effort: Effort the plant applied, N m, shape (N, n).
        q_ref: Reference positions, rad, shape (N, n).
        qd_ref: Reference velocities, rad/s, shape (N, n) (NaN where none was given).
        steps_total: Plant steps in the run.
        steps_late: Steps during which an answer for a step already gone by arrived and was
            dropped (the plant's ``late`` reports, one a step at most): no step runs on a late
            answer, so a step that timed out and whose answer came after it counts once in
            ``steps_unanswered`` and once here, at the step its answer came in.
        steps_unanswered: Steps with no usable command (timeout or rejected).
        time_to_fall_s: When the plant ended the run early (walker9's fall), s; None: it did not.
        notes: What the reader found and how the data was taken (a bag cut off, a topic
            missing, samples dropped), one sentence each, for the user to see with the scores.

    Raises:
        ScoringError: Shapes disagree, there are no samples, or a counter is negative.
    """

    t_s: FloatArray
    joint_names: tuple[str, ...]
    q: FloatArray
    qd: FloatArray
    effort: FloatArray
    q_ref: FloatArray
    qd_ref: FloatArray
    steps_total: int
    steps_late: int
    steps_unanswered: int
    time_to_fall_s: float | None = None
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n_samples = self.t_s.shape[0] if self.t_s.ndim == 1 else -1
        if n_samples < 1:
            raise ScoringError(f"t_s must be a non-empty 1-D array, got shape {self.t_s.shape}")
        expected = (n_samples, len(self.joint_names))
        if not self.joint_names:
            raise ScoringError("a run needs at least one joint")
        for name in ("q", "qd", "effort", "q_ref", "qd_ref"):
            shape = getattr(self, name).shape
            if shape != expected:
                raise ScoringError(f"{name} has shape {shape}, expected {expected}")
        if np.any(np.diff(self.t_s) < 0.0):
            raise ScoringError("t_s must be non-decreasing")
        if min(self.steps_total, self.steps_late, self.steps_unanswered) < 0:
            raise ScoringError("step counters must be non-negative")


def run_data_from_trajectory(traj: Trajectory) -> RunData:
    """The scoring input of a headless run.

    Same fields and conventions as ``run_data_from_bag``: effort held over the period ending at
    each state, reference at each state's stamp.
    """
    return RunData(
        t_s=traj.t_ns * 1e-9,
        joint_names=traj.joint_names,
        q=traj.q,
        qd=traj.qd,
        effort=traj.effort_applied,
        q_ref=traj.q_ref,
        qd_ref=traj.qd_ref,
        steps_total=len(traj.t_ns),
        steps_late=0,
        steps_unanswered=traj.unanswered,
        time_to_fall_s=None if traj.fallen_ns is None else traj.fallen_ns * 1e-9,
    )
