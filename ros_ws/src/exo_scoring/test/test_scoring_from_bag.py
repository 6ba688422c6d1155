"""RunData extracted from a bag: topic roles, stamp matching, joint order, step counters."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "61")

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from exo_bag.writer import BagWriter
from exo_core.errors import BagError
from exo_scoring.from_bag import run_data_from_bag
from exo_scoring.metrics import score

STEP_NS = 10_000_000  # 100 Hz
JOINT_STATE = "sensor_msgs/msg/JointState"


def _state(
    k: int, names: list[str], position: list[float], velocity: list[float], effort: list[float]
) -> bytes:
    msg = JointState(name=names, position=position, velocity=velocity, effort=effort)
    msg.header.stamp.sec = (k * STEP_NS) // 1_000_000_000
    msg.header.stamp.nanosec = (k * STEP_NS) % 1_000_000_000
    return serialize_message(msg)


def _diag(k: int, reasons: list[str], name: str = "plant/command") -> bytes:
    msg = DiagnosticArray()
    msg.header.stamp.nanosec = k * STEP_NS
    msg.status = [
        DiagnosticStatus(
            level=DiagnosticStatus.WARN,
            name=name,
            values=[KeyValue(key="step", value=str(k)), KeyValue(key="reason", value=r)],
        )
        for r in reasons
    ]
    return serialize_message(msg)


def _write(path: Path, *, truth: bool = True, reference: bool = True) -> None:
    with BagWriter(path, {}) as bag:
        for topic in ("/joint_states", "/ground_truth/joint_states", "/reference"):
            bag.add_topic(topic, JOINT_STATE)
        bag.add_topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")
        for k in range(10):
            t = k * STEP_NS
            # Measured state: noisy position, the applied effort.
            bag.write(
                "/joint_states",
                _state(k, ["hip", "knee"], [k + 0.5, -k - 0.5], [9.0, 9.0], [2.0 * k, -1.0]),
                t,
            )
            if truth:
                bag.write(
                    "/ground_truth/joint_states",
                    _state(k, ["hip", "knee"], [float(k), -float(k)], [1.0, -1.0], []),
                    t,
                )
            # The reference lists the joints in the other order and starts two steps late.
            if reference and k >= 2:
                bag.write(
                    "/reference",
                    _state(k, ["knee", "hip"], [-k + 0.1, k + 0.2], [-1.0, 1.0], [0.0, 0.0]),
                    t,
                )
        bag.write("/diagnostics", _diag(3, ["late"]), 3 * STEP_NS)
        bag.write("/diagnostics", _diag(5, ["timeout", "nan"]), 5 * STEP_NS)
        bag.write("/diagnostics", _diag(6, ["stale", "unknown_joint", "joint_count"]), 6 * STEP_NS)
        bag.write("/diagnostics", _diag(7, ["late"], name="controller/health"), 7 * STEP_NS)
        bag.write("/diagnostics", _diag(8, ["ok"]), 8 * STEP_NS)


def test_run_data_from_bag(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    _write(path)
    run = run_data_from_bag(path)
    ks = np.arange(2, 10)
    assert run.joint_names == ("hip", "knee")
    np.testing.assert_allclose(run.t_s, ks * STEP_NS * 1e-9)
    np.testing.assert_allclose(run.q, np.column_stack([ks, -ks]))  # the truth, not the noise
    np.testing.assert_allclose(run.qd, np.tile([1.0, -1.0], (8, 1)))
    np.testing.assert_allclose(run.effort, np.column_stack([2.0 * ks, -np.ones(8)]))
    np.testing.assert_allclose(run.q_ref, np.column_stack([ks + 0.2, -ks + 0.1]))
    np.testing.assert_allclose(run.qd_ref, np.tile([1.0, -1.0], (8, 1)))
    assert run.steps_total == 10
    assert run.steps_late == 1
    assert run.steps_unanswered == 4  # "stale": a message that was no answer, no step lost


def test_without_ground_truth_uses_joint_states(tmp_path: Path) -> None:
    path = tmp_path / "no_truth.mcap"
    _write(path, truth=False)
    run = run_data_from_bag(path)
    ks = np.arange(2, 10)
    np.testing.assert_allclose(run.q, np.column_stack([ks + 0.5, -ks - 0.5]))
    np.testing.assert_allclose(run.qd, np.full((8, 2), 9.0))


def test_without_reference_tracking_is_undefined_but_effort_counts(tmp_path: Path) -> None:
    path = tmp_path / "no_ref.mcap"
    _write(path, reference=False)
    run = run_data_from_bag(path)
    assert run.t_s.shape == (10,)
    assert np.isnan(run.q_ref).all()
    assert np.isnan(run.qd_ref).all()
    np.testing.assert_allclose(run.effort[:, 0], 2.0 * np.arange(10))
    table = score(run)
    assert table.to_dict()["joints"]["hip"]["rms_error_rad"] is None  # type: ignore[index]
    assert table.joints[0].peak_power_w == pytest.approx(18.0)  # |18 N m * 1 rad/s|
    assert (run.steps_late, run.steps_unanswered) == (1, 4)


def test_no_common_stamp_is_a_bag_error(tmp_path: Path) -> None:
    path = tmp_path / "disjoint.mcap"
    with BagWriter(path, {}) as bag:
        bag.add_topic("/joint_states", JOINT_STATE)
        bag.add_topic("/reference", JOINT_STATE)
        bag.write("/joint_states", _state(1, ["hip"], [0.0], [0.0], [0.0]), STEP_NS)
        bag.write("/reference", _state(2, ["hip"], [0.0], [0.0], [0.0]), 2 * STEP_NS)
    with pytest.raises(BagError, match="no header stamp is common"):
        run_data_from_bag(path)


def test_without_joint_states_is_a_bag_error(tmp_path: Path) -> None:
    path = tmp_path / "only_ref.mcap"
    with BagWriter(path, {}) as bag:
        bag.add_topic("/reference", JOINT_STATE)
        bag.write("/reference", _state(2, ["hip"], [0.0], [0.0], [0.0]), 2 * STEP_NS)
    with pytest.raises(BagError, match="no /joint_states"):
        run_data_from_bag(path)


def test_unreadable_bag_is_a_bag_error(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="does not exist"):
        run_data_from_bag(tmp_path / "missing.mcap")


def test_joint_missing_from_reference_is_a_bag_error(tmp_path: Path) -> None:
    path = tmp_path / "bad_joints.mcap"
    with BagWriter(path, {}) as bag:
        bag.add_topic("/joint_states", JOINT_STATE)
        bag.add_topic("/reference", JOINT_STATE)
        bag.write("/joint_states", _state(1, ["hip", "knee"], [0, 0], [0, 0], [0, 0]), STEP_NS)
        bag.write("/reference", _state(1, ["hip"], [0.0], [0.0], [0.0]), STEP_NS)
    with pytest.raises(BagError, match="lacks joints"):
        run_data_from_bag(path)
