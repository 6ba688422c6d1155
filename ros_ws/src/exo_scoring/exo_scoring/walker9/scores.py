"""The paper's scores of a walker9 run: falls, effort, state errors and Tables 2 and 3."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from exo_core.records import RunData
from exo_scoring.walker9.coordinates import HIP_Y, STATE_NAMES, TORQUE_NAMES, OptimalGait
from exo_scoring.walker9.falls import (
    FALL_HEIGHT_M,
    FALL_N_SD,
    hip_height_sd_m,
    time_to_fall_height,
    time_to_fall_sd,
)
from exo_scoring.walker9.feedback import contribution_shares, feedback_contributions
from exo_scoring.walker9.measures import rms
from exo_scoring.walker9.series import Walker9Series, series_from_run_data, series_from_trajectory
from exo_scoring.walker9.tables import Table2Row, format_table2, table2, table3

if TYPE_CHECKING:
    from exo_core.records import Trajectory


@cache
def _packaged_hip_height_sd_m() -> float:
    """``hip_height_sd_m()`` of the default gait, computed once (14.46 mm)."""
    return hip_height_sd_m()


def _json_float(value: float) -> float | None:
    """NaN and infinities are not JSON; report them as null."""
    return value if math.isfinite(value) else None


@dataclass(frozen=True)
class Walker9Scores:
    """The paper's scores of one run (definitions: ``falls``, ``measures``, ``feedback``).

    Attributes:
        time_to_fall_sd_s: First time hip height left the optimal curve by more than
            ``n_sd * hip_y_sd_m``, s; ``None``: never.
        time_to_fall_height_s: First time the hip was below ``fall_height_m``, s; ``None``: never.
        hip_y_sd_m: The SD of the fall rule, m.
        n_sd: How many SDs make a fall.
        fall_height_m: The height rule's threshold, m.
        peak_hip_y_deviation_sd: ``max_t |y_hip - y_hip,o| / hip_y_sd_m`` over the run.
        duration_s: Last sample time minus first, s.
        rms_total_torque_nm: Sum over the six joints of the RMS applied torque, N m.
        rms_feedback_torque_nm: The same for ``u - u_o``, N m.
        rms_total_torque_per_joint_nm: The six RMS values summed above (``TORQUE_NAMES``).
        rms_feedback_torque_per_joint_nm: Likewise for the feedback torque.
        rms_state_error: 18 RMS errors (``STATE_NAMES``; m, rad, m/s, rad/s).
        contributions_nm: ``C_kj``, 6 rows (joints) of 18 (states), N m; ``None`` without a gain.
        contribution_shares: 18 shares summing to 1; ``None`` without a gain.
    """

    time_to_fall_sd_s: float | None
    time_to_fall_height_s: float | None
    hip_y_sd_m: float
    n_sd: float
    fall_height_m: float
    peak_hip_y_deviation_sd: float
    duration_s: float
    rms_total_torque_nm: float
    rms_feedback_torque_nm: float
    rms_total_torque_per_joint_nm: tuple[float, ...]
    rms_feedback_torque_per_joint_nm: tuple[float, ...]
    rms_state_error: tuple[float, ...]
    contributions_nm: tuple[tuple[float, ...], ...] | None = None
    contribution_shares: tuple[float, ...] | None = None

    def table2(self) -> tuple[Table2Row, ...] | None:
        """The paper's Table 2 for this run, or ``None`` without a gain."""
        if self.contributions_nm is None:
            return None
        return table2(np.array(self.rms_state_error), np.array(self.contributions_nm))

    def to_dict(self) -> dict[str, object]:
        """Plain JSON-ready data, units in the keys, NaN as ``None``."""
        rows = self.table2()
        return {
            "time_to_fall_sd_s": self.time_to_fall_sd_s,
            "time_to_fall_height_s": self.time_to_fall_height_s,
            "hip_y_sd_m": self.hip_y_sd_m,
            "n_sd": self.n_sd,
            "fall_height_m": self.fall_height_m,
            "peak_hip_y_deviation_sd": _json_float(self.peak_hip_y_deviation_sd),
            "duration_s": self.duration_s,
            "rms_total_torque_nm": _json_float(self.rms_total_torque_nm),
            "rms_feedback_torque_nm": _json_float(self.rms_feedback_torque_nm),
            "rms_total_torque_per_joint_nm": dict(
                zip(TORQUE_NAMES, map(_json_float, self.rms_total_torque_per_joint_nm), strict=True)
            ),
            "rms_feedback_torque_per_joint_nm": dict(
                zip(
                    TORQUE_NAMES,
                    map(_json_float, self.rms_feedback_torque_per_joint_nm),
                    strict=True,
                )
            ),
            "rms_state_error": dict(
                zip(STATE_NAMES, map(_json_float, self.rms_state_error), strict=True)
            ),
            "contributions_nm": None
            if self.contributions_nm is None
            else {
                joint: dict(zip(STATE_NAMES, map(_json_float, row), strict=True))
                for joint, row in zip(TORQUE_NAMES, self.contributions_nm, strict=True)
            },
            "contribution_shares": None
            if self.contribution_shares is None
            else dict(zip(STATE_NAMES, map(_json_float, self.contribution_shares), strict=True)),
            "table2": None
            if rows is None
            else [
                {
                    "state": row.state,
                    "unit": row.unit,
                    "rms_error": _json_float(row.rms_error),
                    "rms_hip_torque_nm": _json_float(row.rms_hip_torque_nm),
                    "rms_knee_torque_nm": _json_float(row.rms_knee_torque_nm),
                    "rms_ankle_torque_nm": _json_float(row.rms_ankle_torque_nm),
                    "percent": _json_float(row.percent),
                }
                for row in rows
            ],
        }

    def format_table(self) -> str:
        """The scores as text: fall times, effort, then Tables 2 and 3 when there is a gain."""

        def when(t: float | None) -> str:
            return "none" if t is None else f"{t:.4g} s"

        lines = [
            f"time to fall, hip height off the optimal by > {self.n_sd:g} SD "
            f"({self.n_sd * self.hip_y_sd_m:.4g} m): {when(self.time_to_fall_sd_s)} "
            f"(peak deviation {self.peak_hip_y_deviation_sd:.3g} SD)",
            f"time to fall, hip below {self.fall_height_m:g} m: {when(self.time_to_fall_height_s)}",
            f"RMS torque summed over the six joints [N m]: total {self.rms_total_torque_nm:.4g}, "
            f"feedback {self.rms_feedback_torque_nm:.4g} (over {self.duration_s:.4g} s)",
        ]
        rows = self.table2()
        if rows is None:
            lines.append("RMS state errors (m, rad, m/s, rad/s):")
            lines += [
                f"  {name}: {value:.3e}"
                for name, value in zip(STATE_NAMES, self.rms_state_error, strict=True)
            ]
        else:
            lines += ["", format_table2(rows, table3(rows))]
        return "\n".join(lines)


def score_series(
    series: Walker9Series,
    gain: ArrayLike | None = None,
    hip_y_sd_m: float | None = None,
    n_sd: float = FALL_N_SD,
    fall_height_m: float = FALL_HEIGHT_M,
) -> Walker9Scores:
    """The scores of aligned walker9 samples.

    Args:
        series: The run.
        gain: ``K`` of ``v = -K y`` for the contributions: (6, 18), or (n - 1, 6, 18) one per
            control period (the state at its start); ``None``: no contributions. For ``pd``
            use ``pd_gain_matrix``. The contributions use the TRUE state error; a law fed noisy
            measurements produced its torque from those instead.
        hip_y_sd_m: The fall rule's SD, m (default: ``hip_height_sd_m()`` of the packaged gait).
        n_sd: SDs that make a fall (the paper: 20).
        fall_height_m: The height rule, m (default 0.75; the plant's end of run is 0.6).

    Returns:
        The scores.

    Raises:
        ScoringError: A bad gain shape or SD.
    """
    sd = _packaged_hip_height_sd_m() if hip_y_sd_m is None else hip_y_sd_m
    t = series.t_s
    hip, hip_ref = series.q[:, HIP_Y], series.q_ref[:, HIP_Y]
    fall_sd = time_to_fall_sd(t, hip, hip_ref, sd, n_sd)
    fall_height = time_to_fall_height(t, hip, fall_height_m)
    deviation = np.abs(hip - hip_ref) / sd
    peak = float(np.max(deviation)) if np.any(np.isfinite(deviation)) else math.nan
    total = rms(series.torque)
    feedback = rms(series.torque - series.u_ff)
    error = series.error
    contributions = shares = None
    if gain is not None:
        c = feedback_contributions(gain, error[:-1])  # the states the commands came from
        contributions = tuple(tuple(float(v) for v in row) for row in c)
        shares = tuple(float(v) for v in contribution_shares(c))
    return Walker9Scores(
        time_to_fall_sd_s=fall_sd,
        time_to_fall_height_s=fall_height,
        hip_y_sd_m=float(sd),
        n_sd=float(n_sd),
        fall_height_m=float(fall_height_m),
        peak_hip_y_deviation_sd=peak,
        duration_s=float(t[-1] - t[0]),
        rms_total_torque_nm=float(np.sum(total)),
        rms_feedback_torque_nm=float(np.sum(feedback)),
        rms_total_torque_per_joint_nm=tuple(float(v) for v in total),
        rms_feedback_torque_per_joint_nm=tuple(float(v) for v in feedback),
        rms_state_error=tuple(float(v) for v in rms(error)),
        contributions_nm=contributions,
        contribution_shares=shares,
    )


def score_walker9(
    run: Trajectory | RunData,
    gain: ArrayLike | None = None,
    *,
    hip_y_sd_m: float | None = None,
    reference: OptimalGait | None = None,
) -> Walker9Scores:
    """The paper's scores of a headless ``Trajectory`` or a ``RunData`` (bag) of walker9.

    Both give the same scores for the same run (``RunData``'s feedforward is recomputed from
    ``reference``; a ``Trajectory`` carries its own).

    Args:
        run: The run.
        gain: ``K`` for the contributions (see ``score_series``); ``None``: none.
        hip_y_sd_m: The fall rule's SD, m (default: from ``reference``).
        reference: The optimal gait (default: the packaged one).

    Raises:
        ScoringError: Not a walker9 run, or a bad gain.
    """
    if isinstance(run, RunData):
        series = series_from_run_data(run, reference)
    else:
        series = series_from_trajectory(run)
    sd = hip_y_sd_m
    if sd is None and reference is not None:
        sd = hip_height_sd_m(reference)
    return score_series(series, gain, sd)
