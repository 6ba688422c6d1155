"""WrenchStamped and BatteryState CDR against rclpy's own serializer (both directions)."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState

from exo_core.joint_state_cdr import CdrError
from exo_core.sensor_cdr import (
    BatteryReading,
    BatteryStateEncoder,
    WrenchStampedEncoder,
    decode_wrench_stamped,
    encode_clock,
)


def _wrench(t_ns: int, frame: str, values: list[float]) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 10**9)
    msg.header.frame_id = frame
    f, m = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, m.x, m.y, m.z = values
    return msg


@pytest.mark.parametrize("frame", ["treadmill", "", "a", "abc", "abcd", "x" * 300])
def test_a_wrench_is_serialized_as_rclpy_does_and_read_back(frame: str) -> None:
    rng = np.random.default_rng(len(frame))
    for t_ns in (0, 1, 123_456_789_012):
        values = rng.normal(size=6).tolist()
        data = WrenchStampedEncoder(frame).encode(t_ns, tuple(values[:3]), tuple(values[3:]))
        # rclpy's own bytes carry uninitialised padding, so what a subscriber reads is compared
        # (and the length), not the bytes.
        assert deserialize_message(data, WrenchStamped) == _wrench(t_ns, frame, values)
        assert len(data) == len(serialize_message(_wrench(t_ns, frame, values)))
        assert decode_wrench_stamped(data) == decode_wrench_stamped(data)  # no hidden state
        got = decode_wrench_stamped(serialize_message(_wrench(t_ns, frame, values)))
        assert (got.t_ns, got.frame_id) == (t_ns, frame)
        assert list(got.force) + list(got.torque) == values


@pytest.mark.parametrize(
    "junk", [b"", b"\x00\x01\x00\x00", b"\x00\x00\x00\x00" + bytes(72), bytes(range(76))]
)
def test_bytes_that_are_no_wrench_are_a_clear_error(junk: bytes) -> None:
    with pytest.raises(CdrError):
        decode_wrench_stamped(junk)
    good = serialize_message(_wrench(5, "treadmill", [1.0] * 6))
    for cut in range(len(good)):
        with pytest.raises(CdrError):
            decode_wrench_stamped(good[:cut])


@pytest.mark.parametrize(
    ("frame", "location", "serial"), [("", "", ""), ("knee", "belt", "sn-01"), ("ab", "", "x")]
)
def test_a_battery_state_is_serialized_as_rclpy_does(
    frame: str, location: str, serial: str
) -> None:
    reading = BatteryReading(19.5, -0.25, 0.0125, 0.02, 0.02, 0.625, 2)
    enc = BatteryStateEncoder(frame, 0, True, location, serial)
    msg = BatteryState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 3, 500
    msg.header.frame_id, msg.location, msg.serial_number = frame, location, serial
    msg.voltage, msg.current, msg.charge = 19.5, -0.25, 0.0125
    msg.capacity = msg.design_capacity = 0.02
    msg.percentage, msg.power_supply_status, msg.present = 0.625, 2, True
    data = enc.encode(3 * 10**9 + 500, reading)
    back = deserialize_message(data, BatteryState)
    assert len(data) == len(serialize_message(msg))
    for field in ("voltage", "current", "charge", "capacity", "design_capacity", "percentage"):
        assert getattr(back, field) == pytest.approx(getattr(msg, field), rel=1e-7), field
    assert (back.header, back.location, back.serial_number) == (msg.header, location, serial)
    assert (back.power_supply_status, back.present, back.temperature) == (2, True, 0.0)
    assert list(back.cell_voltage) == list(back.cell_temperature) == []


@pytest.mark.parametrize("t_ns", [0, 1, 999_999_999, 1_000_000_000, 123_456_789_012])
def test_a_clock_is_serialized_as_rclpy_does(t_ns: int) -> None:
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(t_ns, 10**9)
    assert encode_clock(t_ns) == serialize_message(msg)  # no padding: the very bytes
    assert deserialize_message(encode_clock(t_ns), Clock) == msg
