"""``exo_bag.cdr_check`` against rclpy: the walk says "decodes" only where rclpy decodes.

Every recorded type, filled (strings, sequences, nested messages), whole, cut at every length,
and with each of its bytes replaced by 0xff: wherever the walk answers True, rclpy's
``deserialize_message`` must take the bytes; and whole messages must be answered True (else the
walk saves nothing).
"""

from __future__ import annotations

import importlib

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, JointState
from std_msgs.msg import ColorRGBA, Header, String
from visualization_msgs.msg import Marker, MarkerArray, UVCoordinate

from exo_bag.cdr_check import layout_check
from exo_bag.nodes.recorder_node import DEFAULT_TYPES


def _marker(i: int) -> Marker:
    m = Marker(header=Header(stamp=Time(sec=1, nanosec=i), frame_id="world"), ns=f"seg{i}", id=i)
    m.points = [Point(x=float(k), y=0.5, z=-1.0) for k in range(i)]
    m.colors = [ColorRGBA(r=0.1, g=0.2, b=0.3, a=1.0) for _ in range(i)]
    m.text = "é" * i  # multi-byte UTF-8
    m.uv_coordinates = [UVCoordinate(u=0.5, v=0.25)] * (i % 2)
    m.texture.data = bytes(range(i * 3))
    m.mesh_file.filename = "mesh.dae" if i else ""
    m.frame_locked = bool(i % 2)
    return m


FILLED = {
    "rosgraph_msgs/msg/Clock": Clock(clock=Time(sec=3, nanosec=7)),
    "sensor_msgs/msg/JointState": JointState(
        header=Header(frame_id="lqr"),
        name=["hip", "knee", "ankle"],
        position=[0.1, 0.2, 0.3],
        velocity=[1.0, 2.0, 3.0],
        effort=[],
    ),
    "geometry_msgs/msg/WrenchStamped": WrenchStamped(header=Header(frame_id="treadmill")),
    "diagnostic_msgs/msg/DiagnosticArray": DiagnosticArray(
        status=[
            DiagnosticStatus(
                level=DiagnosticStatus.WARN,
                name="plant/command",
                message="late",
                values=[KeyValue(key="reason", value="late"), KeyValue(key="n", value="")],
            ),
            DiagnosticStatus(name="x"),
        ]
    ),
    "std_msgs/msg/String": String(data="hip"),
    "sensor_msgs/msg/BatteryState": BatteryState(
        voltage=12.0, cell_voltage=[3.0, 3.1], location="knee", serial_number="cap"
    ),
    "visualization_msgs/msg/MarkerArray": MarkerArray(markers=[_marker(i) for i in range(4)]),
}


def _class(type_name: str) -> type:
    package, _, name = type_name.partition("/msg/")
    return getattr(importlib.import_module(f"{package}.msg"), name)  # type: ignore[no-any-return]


def _rclpy_takes(data: bytes, cls: type) -> bool:
    try:
        deserialize_message(data, cls)
    except Exception:
        return False
    return True


@pytest.mark.parametrize("type_name", sorted(set(DEFAULT_TYPES)))
def test_the_walk_says_decodes_only_where_rclpy_decodes(type_name: str) -> None:
    cls = _class(type_name)
    check = layout_check(cls)
    assert check is not None
    data = serialize_message(FILLED[type_name])
    assert check(data) is True
    variants = [data[:cut] for cut in range(len(data))]
    variants += [data[:i] + b"\xff" + data[i + 1 :] for i in range(len(data))]
    variants += [data[:i] + b"\xff\xff\xff\x7f" + data[i + 4 :] for i in range(len(data) - 3)]
    sure = [v for v in variants if check(v)]
    assert all(_rclpy_takes(v, cls) for v in sure)
    # And it is not sure of what does not fit: no cut of a message with a sequence at its end.
    assert not any(check(data[:cut]) for cut in range(len(data) - 8))


def test_big_endian_and_other_encapsulations_are_left_to_rclpy() -> None:
    check = layout_check(String)
    assert check is not None
    data = serialize_message(String(data="ab"))
    assert check(b"\x00\x00" + data[2:]) is None
    assert check(b"\x00\x02" + data[2:]) is None
    assert check(b"") is None
