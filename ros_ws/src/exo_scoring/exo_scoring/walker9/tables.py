"""The paper's Tables 2 and 3 of a walker9 run, and their text."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import ArrayLike

from exo_core.errors import ScoringError
from exo_scoring.walker9.coordinates import N_JOINTS, N_STATES, checked_array

# Table 2 rows: the paper's label, the unit of the state, the states it gathers (right and left).
_TABLE2_STATES: Final = (
    ("HIP-X Pos", "m", (0,)),
    ("HIP-Y Pos", "m", (1,)),
    ("TORSO Ang Pos", "rad", (2,)),
    ("HIP Ang Pos", "rad", (3, 6)),
    ("KNE Ang Pos", "rad", (4, 7)),
    ("ANK Ang Pos", "rad", (5, 8)),
    ("HIP-X Vel", "m/s", (9,)),
    ("HIP-Y Vel", "m/s", (10,)),
    ("TORSO Ang Vel", "rad/s", (11,)),
    ("HIP Ang Vel", "rad/s", (12, 15)),
    ("KNE Ang Vel", "rad/s", (13, 16)),
    ("ANK Ang Vel", "rad/s", (14, 17)),
)
_TABLE2_JOINTS: Final = ((0, 3), (1, 4), (2, 5))  # hip, knee, ankle torque: right, left
# Table 3 groups, as indices of the Table 2 rows.
_TABLE3_GROUPS: Final = (
    ("Leg-joint angles", (3, 4, 5, 9, 10, 11)),
    ("Hip position", (0, 1, 6, 7)),
    ("Global torso angle", (2, 8)),
)


@dataclass(frozen=True)
class Table2Row:
    """One row of the paper's Table 2 (right and left merged; see ``table2``).

    Attributes:
        state: The paper's label, e.g. ``HIP Ang Pos``.
        unit: Unit of the state and of ``rms_error``.
        rms_error: RMS state error (mean of the right and left values).
        rms_hip_torque_nm, rms_knee_torque_nm, rms_ankle_torque_nm: RMS torque this state
            produces at that joint, N m.
        percent: Its share of all feedback torques, %.
    """

    state: str
    unit: str
    rms_error: float
    rms_hip_torque_nm: float
    rms_knee_torque_nm: float
    rms_ankle_torque_nm: float
    percent: float


@dataclass(frozen=True)
class Table3Row:
    """One row of the paper's Table 3: a group of Table 2 rows, torques and percents summed."""

    group: str
    rms_hip_torque_nm: float
    rms_knee_torque_nm: float
    rms_ankle_torque_nm: float
    percent: float


def table2(rms_state_error: ArrayLike, contributions: ArrayLike) -> tuple[Table2Row, ...]:
    """Table 2 of the paper from the 18 RMS errors and the (6, 18) contributions ``C_kj``.

    Twelve rows (hip x, hip y, trunk, hip, knee, ankle; positions then velocities). The paper
    gives "the average (across right and left sides) RMS value of the respective joint feedback
    torque". Here a joint-angle row gathers both legs' states: its hip column is
    ``sum_{j in {right, left}} mean_{k in {hip_r, hip_l}} C_kj`` (for the hip x, hip y and trunk
    rows the sum has one term). Summing over the two states (not averaging) keeps every entry of
    ``C`` counted once, so the percent column, ``100 x row sum / sum of all rows``, is exactly
    the shares of ``contribution_shares`` added over right and left, and sums to 100. The error
    column is the mean of the right and left RMS errors.

    Args:
        rms_state_error: 18 RMS errors in ``STATE_NAMES`` order.
        contributions: ``C``, (6, 18), N m.

    Raises:
        ScoringError: Wrong shapes.
    """
    err = checked_array("rms_state_error", rms_state_error, (N_STATES,))
    c = checked_array("contributions", contributions, (N_JOINTS, N_STATES))
    cells = np.array(
        [
            [sum(float(np.mean(c[list(joints), j])) for j in states) for joints in _TABLE2_JOINTS]
            for _, _, states in _TABLE2_STATES
        ]
    )
    total = float(np.sum(cells))
    percent = 100.0 * np.sum(cells, axis=1) / total if total > 0.0 else np.full(len(cells), np.nan)
    return tuple(
        Table2Row(
            state=label,
            unit=unit,
            rms_error=float(np.mean(err[list(states)])),
            rms_hip_torque_nm=float(cells[i, 0]),
            rms_knee_torque_nm=float(cells[i, 1]),
            rms_ankle_torque_nm=float(cells[i, 2]),
            percent=float(percent[i]),
        )
        for i, (label, unit, states) in enumerate(_TABLE2_STATES)
    )


def table3(rows: Sequence[Table2Row]) -> tuple[Table3Row, ...]:
    """Table 3 of the paper: leg-joint angles, hip position and torso rows of Table 2 summed.

    Raises:
        ScoringError: ``rows`` is not the twelve rows of ``table2``.
    """
    if [row.state for row in rows] != [label for label, _, _ in _TABLE2_STATES]:
        raise ScoringError("table3 needs the twelve rows of table2, in order")
    return tuple(
        Table3Row(
            group=group,
            rms_hip_torque_nm=sum(rows[i].rms_hip_torque_nm for i in members),
            rms_knee_torque_nm=sum(rows[i].rms_knee_torque_nm for i in members),
            rms_ankle_torque_nm=sum(rows[i].rms_ankle_torque_nm for i in members),
            percent=sum(rows[i].percent for i in members),
        )
        for group, members in _TABLE3_GROUPS
    )


def _aligned(cells: list[list[str]]) -> list[str]:
    """Rows of cells as lines: first column left, the others right aligned, a rule below."""
    widths = [max(len(row[i]) for row in cells) for i in range(len(cells[0]))]

    def line(row: list[str]) -> str:
        rest = (cell.rjust(width) for cell, width in zip(row[1:], widths[1:], strict=True))
        return "  ".join([row[0].ljust(widths[0]), *rest]).rstrip()

    return [line(cells[0]), "  ".join("-" * w for w in widths), *(line(r) for r in cells[1:])]


def format_table2(rows: Sequence[Table2Row], groups: Sequence[Table3Row] = ()) -> str:
    """Table 2 as aligned text, in the paper's columns; Table 3's groups below when given."""
    head = [
        "State feedback",
        "RMS state error",
        "RMS hip torque [N m]",
        "RMS knee torque [N m]",
        "RMS ankle torque [N m]",
        "% all torque",
    ]
    cells = [head] + [
        [
            f"{row.state} ({row.unit})",
            f"{row.rms_error:.2e}",
            f"{row.rms_hip_torque_nm:.2f}",
            f"{row.rms_knee_torque_nm:.2f}",
            f"{row.rms_ankle_torque_nm:.2f}",
            f"{row.percent:.2f}",
        ]
        for row in rows
    ]
    lines = _aligned(cells)
    if groups:
        group_cells = [["State feedback (group)", *head[2:]]] + [
            [
                g.group,
                f"{g.rms_hip_torque_nm:.2f}",
                f"{g.rms_knee_torque_nm:.2f}",
                f"{g.rms_ankle_torque_nm:.2f}",
                f"{g.percent:.2f}",
            ]
            for g in groups
        ]
        lines += ["", *_aligned(group_cells)]
    return "\n".join(lines)
