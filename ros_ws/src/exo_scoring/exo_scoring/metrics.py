"""Tracking and effort metrics of one exoskeleton run (pure numpy; no ROS, no bag access).

For each joint j, with tracking error e = q - q_ref and mechanical power P = tau * qd:

* RMS error, rad: ``sqrt(mean(e**2))``.
* Normalized RMS error, %: ``100 * RMS(e) / (max(q_ref) - min(q_ref))``, i.e. normalized by the
  range of the reference over the run, so joints with large and small excursions compare on one
  scale. A constant reference has no range; RMS(q_ref) is used instead, and when that is zero
  too the value is undefined (NaN, ``None`` in ``to_dict``).
* Max absolute error, deg: ``max |e|``.
* Peak torque, N m: ``max |tau|``.
* Peak power, W: ``max |tau * qd|``.
* Absolute mechanical work, J: ``integral |tau * qd| dt`` by the trapezoidal rule, positive and
  negative work both counted as effort spent.

Overall: combined peak power ``max_t sum_j |P_j(t)|`` (W), total absolute work (the sum of the
joints' works, J), and the step counters of the run (total, answered late, unanswered).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np

from exo_core.records import RunData
from exo_core.units import FloatArray, json_float

_JOINT_COLUMNS: Final = (
    ("joint", ""),
    ("RMS err [rad]", "rms_error_rad"),
    ("NRMSE [%]", "nrmse_percent"),
    ("max |err| [deg]", "max_abs_error_deg"),
    ("peak |tau| [N m]", "peak_torque_nm"),
    ("peak |P| [W]", "peak_power_w"),
    ("work [J]", "work_j"),
)


@dataclass(frozen=True)
class JointScore:
    """Metrics of one joint (see the module docstring for definitions and units)."""

    name: str
    rms_error_rad: float
    nrmse_percent: float
    max_abs_error_deg: float
    peak_torque_nm: float
    peak_power_w: float
    work_j: float


@dataclass(frozen=True)
class OverallScore:
    """Metrics of the whole run."""

    combined_peak_power_w: float
    total_work_j: float
    steps_total: int
    steps_late: int
    steps_unanswered: int
    time_to_fall_s: float | None = None


@dataclass(frozen=True)
class ScoreTable:
    """Per-joint and overall metrics of a run."""

    joints: tuple[JointScore, ...]
    overall: OverallScore

    def to_dict(self) -> dict[str, object]:
        """Plain JSON-ready data: joints keyed by name, units in the keys, NaN as None."""
        joints: dict[str, object] = {}
        for joint in self.joints:
            joints[joint.name] = {
                key: json_float(getattr(joint, key)) for _, key in _JOINT_COLUMNS[1:]
            }
        overall = self.overall
        return {
            "joints": joints,
            "overall": {
                "combined_peak_power_w": json_float(overall.combined_peak_power_w),
                "total_work_j": json_float(overall.total_work_j),
                "steps_total": overall.steps_total,
                "steps_late": overall.steps_late,
                "steps_unanswered": overall.steps_unanswered,
                "time_to_fall_s": overall.time_to_fall_s,
            },
        }

    def format_table(self) -> str:
        """An aligned text table, one row per joint, then the overall figures."""
        rows = [[title for title, _ in _JOINT_COLUMNS]]
        for joint in self.joints:
            rows.append(
                [joint.name] + [f"{getattr(joint, key):.4g}" for _, key in _JOINT_COLUMNS[1:]]
            )
        widths = [max(len(row[i]) for row in rows) for i in range(len(_JOINT_COLUMNS))]

        def line(cells: list[str]) -> str:
            first = cells[0].ljust(widths[0])
            rest = (cell.rjust(width) for cell, width in zip(cells[1:], widths[1:], strict=True))
            return "  ".join([first, *rest]).rstrip()

        lines = [line(rows[0]), "  ".join("-" * width for width in widths)]
        lines += [line(row) for row in rows[1:]]
        overall = self.overall
        lines += [
            "",
            f"combined peak power [W]: {overall.combined_peak_power_w:.4g}",
            f"total absolute work [J]: {overall.total_work_j:.4g}",
            # steps_late counts the steps during which an answer for a past step came and was
            # dropped (a timed-out step's own answer, or a stray): no step ran on a late answer.
            (
                f"steps: {overall.steps_total} total, {overall.steps_unanswered} unanswered, "
                f"{overall.steps_late} with a late answer dropped"
            ),
        ]
        if overall.time_to_fall_s is not None:
            lines.append(
                f"run ended at t = {overall.time_to_fall_s:.4g} s "
                "(fell: hip below the plant's fall height)"
            )
        return "\n".join(lines)


def _trapezoid(values: FloatArray, t_s: FloatArray) -> FloatArray:
    """Trapezoidal integral over time (axis 0); a single sample integrates to zero."""
    if values.shape[0] < 2:
        return np.zeros(values.shape[1:], dtype=np.float64)
    return np.asarray(np.trapezoid(values, t_s, axis=0), dtype=np.float64)


def score(run: RunData) -> ScoreTable:
    """Compute the metrics of a run (definitions in the module docstring).

    Args:
        run: The aligned time series.

    Returns:
        The per-joint and overall metrics.
    """
    error = run.q - run.q_ref
    rms = np.sqrt(np.mean(error**2, axis=0))
    ref_range = np.max(run.q_ref, axis=0) - np.min(run.q_ref, axis=0)
    ref_rms = np.sqrt(np.mean(run.q_ref**2, axis=0))
    scale = np.where(ref_range > 0.0, ref_range, ref_rms)
    nrmse = np.full(rms.shape, np.nan)
    defined = scale > 0.0
    nrmse[defined] = 100.0 * rms[defined] / scale[defined]
    max_err_deg = np.degrees(np.max(np.abs(error), axis=0))
    peak_torque = np.max(np.abs(run.effort), axis=0)
    power = np.abs(run.effort * run.qd)
    peak_power = np.max(power, axis=0)
    work = _trapezoid(power, run.t_s)
    joints = tuple(
        JointScore(
            name=name,
            rms_error_rad=float(rms[j]),
            nrmse_percent=float(nrmse[j]),
            max_abs_error_deg=float(max_err_deg[j]),
            peak_torque_nm=float(peak_torque[j]),
            peak_power_w=float(peak_power[j]),
            work_j=float(work[j]),
        )
        for j, name in enumerate(run.joint_names)
    )
    overall = OverallScore(
        combined_peak_power_w=float(np.max(np.sum(power, axis=1))),
        total_work_j=float(np.sum(work)),
        steps_total=run.steps_total,
        steps_late=run.steps_late,
        steps_unanswered=run.steps_unanswered,
        time_to_fall_s=run.time_to_fall_s,
    )
    return ScoreTable(joints, overall)
