"""``geometry_msgs/WrenchStamped``, ``sensor_msgs/BatteryState`` and ``rosgraph_msgs/Clock`` as CDR.

Why this exists (rclpy does it, slowly): prosthesis3's plant publishes its belt force and its
capacitor every control step (2 kHz in the paper's experiment, 20 kHz in its simulations), and
its impedance controller takes the force every step. rclpy's conversion costs 12 us for the
WrenchStamped and 16 us for the BatteryState, and turning a WrenchStamped back into a Python
message costs 49 us (measured with ``rclpy.serialization`` on 2026-12-23), while the step's
dynamics cost about 76 us. The layout is XCDR1, as in ``exo_core.joint_state_cdr``, whose
helpers this module shares: a 4-byte encapsulation header, each field aligned to its size
counted from the header's end, strings as a uint32 length (NUL included) and the bytes.
``exo_core/test/test_sensor_cdr.py`` checks the bytes against rclpy's serializer.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

from exo_core.joint_state_cdr import HEADER_LE, STAMP, U32, CdrError, cdr_string, pad
from exo_core.units import NS_PER_S

_VEC6 = struct.Struct("<6d")
_BATTERY = struct.Struct("<7f4B")  # voltage .. percentage; status, health, technology, present


_CLOCK = struct.Struct("<4siI")  # the header, then builtin_interfaces/Time: sec, nanosec


def encode_clock(t_ns: int) -> bytes:
    """The CDR bytes of a ``rosgraph_msgs/Clock`` at ``t_ns`` (12 bytes).

    The plant publishes one every control step; rclpy's conversion of the message costs 5.6 us
    of a publish where the bytes cost 2.5 (measured in the rclpy floor's ping-pong, 2026-12-23).
    """
    sec, nanosec = divmod(t_ns, NS_PER_S)
    return _CLOCK.pack(HEADER_LE, sec, nanosec)


class WrenchData(NamedTuple):
    """The fields of one WrenchStamped: stamp, frame, force and torque (N, N m).

    A named tuple, as ``BatteryReading``: prosthesis3's controller decodes one every step.
    """

    t_ns: int
    frame_id: str
    force: tuple[float, float, float]
    torque: tuple[float, float, float]


class WrenchStampedEncoder:
    """Serializes WrenchStampeds of one ``frame_id`` (its bytes are built once)."""

    def __init__(self, frame_id: str) -> None:
        frame, end = cdr_string(frame_id, 8)  # after the stamp's 8 bytes
        self._middle = frame + b"\x00" * pad(end, 8)

    def encode(
        self, t_ns: int, force: tuple[float, float, float], torque: tuple[float, float, float]
    ) -> bytes:
        """The CDR bytes of the message."""
        sec, nanosec = divmod(t_ns, NS_PER_S)
        return b"".join(
            (HEADER_LE, STAMP.pack(sec, nanosec), self._middle, _VEC6.pack(*force, *torque))
        )


def decode_wrench_stamped(data: bytes) -> WrenchData:
    """Parse a little-endian WrenchStamped; ``CdrError`` if the bytes do not fit one."""
    if data[:4] != HEADER_LE:
        raise CdrError("not a little-endian CDR message")
    try:
        sec, nanosec = STAMP.unpack_from(data, 4)
        (n,) = U32.unpack_from(data, 12)
        frame_id = data[16 : 16 + n - 1].decode() if n else ""
        pos = 8 + 4 + n
        pos += pad(pos, 8)
        if n == 0 or 4 + pos + _VEC6.size != len(data):
            raise CdrError(f"not a WrenchStamped: {len(data)} bytes for a frame of {n}")
        values = _VEC6.unpack_from(data, 4 + pos)
    except (struct.error, UnicodeDecodeError) as err:
        raise CdrError(f"not a WrenchStamped: {err}") from None
    return WrenchData(
        sec * NS_PER_S + nanosec, frame_id, (values[0], values[1], values[2]), values[3:6]
    )


class BatteryReading(NamedTuple):
    """What prosthesis3's plant reports of its capacitor (``sensor_msgs/BatteryState`` fields).

    Volts, amperes (negative discharging), ampere-hours, a fraction for ``percentage``;
    ``status`` is a ``POWER_SUPPLY_STATUS_*`` constant. The temperature is not measured; it is
    sent as 0 (the message's own default), not the NaN its definition suggests, since nothing
    of this project publishes a NaN. The cell arrays are empty. A named tuple: the plant makes
    one every step (a frozen dataclass of these seven fields took 2.2 us, ``timeit``).
    """

    voltage: float
    current: float
    charge: float
    capacity: float
    design_capacity: float
    percentage: float
    status: int


class BatteryStateEncoder:
    """Serializes BatteryStates of one ``frame_id``, ``technology``, ``present``, ``location``."""

    def __init__(
        self,
        frame_id: str = "",
        technology: int = 0,
        present: bool = True,
        location: str = "",
        serial_number: str = "",
    ) -> None:
        frame, end = cdr_string(frame_id, 8)
        self._frame = frame + b"\x00" * pad(end, 4)
        self._technology, self._present = technology, int(present)
        end += pad(end, 4) + _BATTERY.size
        cells = b"\x00" * pad(end, 4) + U32.pack(0) + U32.pack(0)
        end += pad(end, 4) + 8
        where, end = cdr_string(location, end)
        serial, end = cdr_string(serial_number, end)
        self._tail = cells + where + serial

    def encode(self, t_ns: int, reading: BatteryReading) -> bytes:
        """The CDR bytes of the message."""
        sec, nanosec = divmod(t_ns, NS_PER_S)
        r = reading
        body = _BATTERY.pack(
            r.voltage,
            0.0,  # temperature: not measured
            r.current,
            r.charge,
            r.capacity,
            r.design_capacity,
            r.percentage,
            r.status,
            0,  # POWER_SUPPLY_HEALTH_UNKNOWN
            self._technology,
            self._present,
        )
        return b"".join((HEADER_LE, STAMP.pack(sec, nanosec), self._frame, body, self._tail))
