"""The scoring's CDR fast path for WrenchStamped and BatteryState agrees with rclpy."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import serialize_message
from sensor_msgs.msg import BatteryState

from exo_core.joint_state_cdr import CdrError
from exo_core.stamped_cdr import decode_battery, decode_wrench_force


@pytest.mark.parametrize("frame", ["", "a", "treadmill", "abcdefg"])
def test_against_rclpy(frame: str) -> None:
    w = WrenchStamped()
    w.header.stamp.sec, w.header.stamp.nanosec = 3, 450_000
    w.header.frame_id = frame
    w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = 1.5, -2.25, 1234.125
    assert decode_wrench_force(serialize_message(w)) == (3_000_450_000, 1.5, -2.25, 1234.125)
    b = BatteryState()
    b.header.stamp.sec, b.header.stamp.nanosec = 7, 5
    b.header.frame_id = frame
    b.voltage, b.current, b.charge, b.temperature = 19.75, -0.5, 2.75, 30.0
    assert decode_battery(serialize_message(b)) == (7_000_000_005, 19.75, -0.5, 2.75)


def test_garbage_is_refused() -> None:
    with pytest.raises(CdrError):
        decode_battery(b"\x01\x02")
    with pytest.raises(CdrError):
        decode_wrench_force(b"\x00\x01\x00\x00" + b"\x00" * 12)
