"""The few fields of ``WrenchStamped`` and ``BatteryState`` that scoring reads, straight from CDR.

Why this exists (as ``joint_state_cdr``): a 10 s prosthesis run at 20 kHz records 200 000 of each,
and the general decoder (``mcap_ros2``) takes tens of microseconds a message. Both messages start
with a ``std_msgs/Header`` (stamp, then ``frame_id`` as a uint32 length and its bytes with NUL);
what follows is aligned to its size counted from the end of the 4-byte encapsulation header.
``exo_core/test/test_stamped_cdr.py`` checks both against rclpy's serializer.
"""

from __future__ import annotations

import struct

from exo_core.joint_state_cdr import CdrError
from exo_core.units import NS_PER_S


def _after_header(data: bytes) -> tuple[str, int, int]:
    """``(endianness, t_ns, offset)`` of the first field after the header (from the body)."""
    if len(data) < 16 or data[0] != 0 or data[1] not in (0, 1):
        raise CdrError("not a CDR-encapsulated message")
    end = "<" if data[1] == 1 else ">"
    sec, nanosec = struct.unpack_from(end + "iI", data, 4)
    (n,) = struct.unpack_from(end + "I", data, 12)
    return end, sec * NS_PER_S + nanosec, 8 + 4 + n


def decode_wrench_force(data: bytes) -> tuple[int, float, float, float]:
    """``(t_ns, fx, fy, fz)`` of a ``geometry_msgs/WrenchStamped``."""
    end, t_ns, pos = _after_header(data)
    pos += (-pos) % 8
    try:
        fx, fy, fz = struct.unpack_from(end + "3d", data, 4 + pos)
    except struct.error as err:
        raise CdrError(f"truncated WrenchStamped: {err}") from None
    return t_ns, fx, fy, fz


def decode_battery(data: bytes) -> tuple[int, float, float, float]:
    """``(t_ns, voltage V, current A, charge Ah)`` of a ``sensor_msgs/BatteryState``."""
    end, t_ns, pos = _after_header(data)
    pos += (-pos) % 4
    try:
        voltage, _temperature, current, charge = struct.unpack_from(end + "4f", data, 4 + pos)
    except struct.error as err:
        raise CdrError(f"truncated BatteryState: {err}") from None
    return t_ns, voltage, current, charge
