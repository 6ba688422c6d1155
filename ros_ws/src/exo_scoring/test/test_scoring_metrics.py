"""Scoring metrics against hand-computed cases."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from exo_core.errors import ScoringError
from exo_core.records import RunData
from exo_scoring.metrics import score


def _run(
    t: list[float],
    q: list[list[float]],
    q_ref: list[list[float]],
    effort: list[list[float]],
    qd: list[list[float]],
    names: tuple[str, ...] = ("hip",),
    steps: tuple[int, int, int] = (0, 0, 0),
) -> RunData:
    def arr(rows: list[list[float]]) -> np.ndarray:
        return np.asarray(rows, dtype=np.float64)

    return RunData(
        t_s=np.asarray(t, dtype=np.float64),
        joint_names=names,
        q=arr(q),
        qd=arr(qd),
        effort=arr(effort),
        q_ref=arr(q_ref),
        qd_ref=np.zeros_like(arr(q)),
        steps_total=steps[0],
        steps_late=steps[1],
        steps_unanswered=steps[2],
    )


def test_single_joint_by_hand() -> None:
    # e = q - q_ref = [0.1, 0.1, -0.1]; range(q_ref) = 2; |P| = |tau * qd| = [1, 2, 3].
    run = _run(
        t=[0.0, 1.0, 2.0],
        q=[[0.1], [1.1], [1.9]],
        q_ref=[[0.0], [1.0], [2.0]],
        effort=[[1.0], [-2.0], [3.0]],
        qd=[[1.0], [1.0], [1.0]],
        steps=(3, 1, 0),
    )
    table = score(run)
    (hip,) = table.joints
    assert hip.name == "hip"
    assert hip.rms_error_rad == pytest.approx(0.1)
    assert hip.nrmse_percent == pytest.approx(5.0)  # 100 * 0.1 / 2
    assert hip.max_abs_error_deg == pytest.approx(0.1 * 180.0 / math.pi)
    assert hip.peak_torque_nm == pytest.approx(3.0)
    assert hip.peak_power_w == pytest.approx(3.0)
    assert hip.work_j == pytest.approx(4.0)  # (1 + 2) / 2 + (2 + 3) / 2
    assert table.overall.combined_peak_power_w == pytest.approx(3.0)
    assert table.overall.total_work_j == pytest.approx(4.0)
    assert (table.overall.steps_total, table.overall.steps_late) == (3, 1)
    assert table.overall.steps_unanswered == 0


def test_combined_peak_power_is_peak_of_the_sum() -> None:
    # |P_hip| = [1, 2, 3], |P_knee| = [3, 2, 0]: sums [4, 4, 3] -> 4, not 3 + 3.
    run = _run(
        t=[0.0, 1.0, 2.0],
        q=[[0.0, 0.0]] * 3,
        q_ref=[[0.0, 1.0], [1.0, 0.0], [2.0, 1.0]],
        effort=[[1.0, 3.0], [2.0, -2.0], [-3.0, 5.0]],
        qd=[[1.0, -1.0], [1.0, 1.0], [-1.0, 0.0]],
        names=("hip", "knee"),
    )
    table = score(run)
    hip, knee = table.joints
    assert hip.peak_power_w == pytest.approx(3.0)
    assert knee.peak_power_w == pytest.approx(3.0)
    assert knee.peak_torque_nm == pytest.approx(5.0)  # torque at zero speed does no work
    assert knee.work_j == pytest.approx(3.5)  # (3 + 2) / 2 + (2 + 0) / 2
    assert table.overall.combined_peak_power_w == pytest.approx(4.0)
    assert table.overall.total_work_j == pytest.approx(7.5)


def test_negative_work_counts_as_effort() -> None:
    # Braking (tau * qd < 0) adds to the absolute work instead of cancelling.
    run = _run(
        t=[0.0, 1.0],
        q=[[0.0], [0.0]],
        q_ref=[[0.0], [1.0]],
        effort=[[2.0], [-2.0]],
        qd=[[1.0], [1.0]],
    )
    assert score(run).joints[0].work_j == pytest.approx(2.0)


def test_uneven_time_steps_trapezoid() -> None:
    run = _run(
        t=[0.0, 0.5, 2.0],
        q=[[0.0]] * 3,
        q_ref=[[0.0], [1.0], [0.0]],
        effort=[[2.0]] * 3,
        qd=[[1.0]] * 3,
    )
    assert score(run).joints[0].work_j == pytest.approx(4.0)  # 2 W for 2 s


def test_constant_reference_normalizes_by_its_rms() -> None:
    run = _run(
        t=[0.0, 1.0, 2.0],
        q=[[0.6], [0.4], [0.5]],
        q_ref=[[0.5]] * 3,
        effort=[[0.0]] * 3,
        qd=[[0.0]] * 3,
    )
    rms = math.sqrt(0.02 / 3)
    assert score(run).joints[0].nrmse_percent == pytest.approx(100.0 * rms / 0.5)


def test_zero_reference_has_undefined_nrmse_and_json_null() -> None:
    run = _run(
        t=[0.0, 1.0],
        q=[[0.1], [-0.1]],
        q_ref=[[0.0], [0.0]],
        effort=[[1.0], [1.0]],
        qd=[[0.0], [0.0]],
    )
    table = score(run)
    assert math.isnan(table.joints[0].nrmse_percent)
    as_dict = table.to_dict()
    assert as_dict["joints"]["hip"]["nrmse_percent"] is None  # type: ignore[index]
    assert as_dict["joints"]["hip"]["rms_error_rad"] == pytest.approx(0.1)  # type: ignore[index]
    json.dumps(as_dict, allow_nan=False)


def test_single_sample_has_no_work() -> None:
    run = _run(t=[3.0], q=[[0.0]], q_ref=[[0.0]], effort=[[5.0]], qd=[[2.0]])
    table = score(run)
    assert table.joints[0].work_j == 0.0
    assert table.joints[0].peak_power_w == pytest.approx(10.0)


def test_to_dict_and_table() -> None:
    run = _run(
        t=[0.0, 1.0, 2.0],
        q=[[0.1, 0.0], [1.1, 0.0], [1.9, 0.0]],
        q_ref=[[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]],
        effort=[[1.0, 0.0], [-2.0, 0.0], [3.0, 0.0]],
        qd=[[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]],
        names=("hip_right", "knee_right"),
        steps=(3, 1, 2),
    )
    table = score(run)
    as_dict = table.to_dict()
    assert list(as_dict["joints"]) == ["hip_right", "knee_right"]  # type: ignore[call-overload]
    assert as_dict["overall"] == {
        "combined_peak_power_w": pytest.approx(3.0),
        "total_work_j": pytest.approx(4.0),
        "steps_total": 3,
        "steps_late": 1,
        "steps_unanswered": 2,
        "time_to_fall_s": None,
    }
    assert json.loads(json.dumps(as_dict)) == as_dict
    text = table.format_table()
    lines = text.splitlines()
    for header in ("RMS err [rad]", "NRMSE [%]", "max |err| [deg]", "peak |tau| [N m]", "[W]"):
        assert header in lines[0]
    assert lines[2].startswith("hip_right ")
    assert lines[3].startswith("knee_right")
    # Right-aligned columns: the rows end where the header ends.
    assert len(lines[0]) == len(lines[2]) == len(lines[3])
    assert "5" in lines[2].split()[2]  # NRMSE 5 %
    assert "steps: 3 total, 2 unanswered, 1 with a late answer dropped" in text


@pytest.mark.parametrize(
    "change",
    [
        {"t_s": np.zeros(0)},
        {"q": np.zeros((3, 2))},
        {"effort": np.zeros(3)},
        {"joint_names": ()},
        {"t_s": np.array([0.0, 2.0, 1.0])},
        {"steps_late": -1},
    ],
)
def test_inconsistent_run_data_is_rejected(change: dict[str, object]) -> None:
    fields = {
        "t_s": np.array([0.0, 1.0, 2.0]),
        "joint_names": ("hip",),
        "q": np.zeros((3, 1)),
        "qd": np.zeros((3, 1)),
        "effort": np.zeros((3, 1)),
        "q_ref": np.zeros((3, 1)),
        "qd_ref": np.zeros((3, 1)),
        "steps_total": 3,
        "steps_late": 0,
        "steps_unanswered": 0,
    }
    fields.update(change)
    with pytest.raises(ScoringError):
        RunData(**fields)  # type: ignore[arg-type]
