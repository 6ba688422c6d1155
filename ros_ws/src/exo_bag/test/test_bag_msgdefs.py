"""Complete ros2msg definitions: rosbag2's layout, and parseable by mcap_ros2 and rosbags."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "61")

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from sensor_msgs.msg import JointState

from exo_bag.msgdefs import SEPARATOR, message_definition, starts_with_stamp
from exo_core.errors import BagError

SHARE = Path(sys.prefix) / "share"


def _msg(package: str, name: str) -> str:
    return (SHARE / package / "msg" / f"{name}.msg").read_text(encoding="utf-8")


def _block(dependency: str) -> str:
    package, name = dependency.split("/")
    return f"\n{SEPARATOR}\nMSG: {dependency}\n{_msg(package, name)}"


def _joint_state() -> JointState:
    msg = JointState()
    msg.header.stamp.sec = 12
    msg.header.stamp.nanosec = 345_000_000
    msg.header.frame_id = "pelvis"
    msg.name = ["hip", "knee"]
    msg.position = [0.25, -0.5]
    msg.velocity = [1.0, 2.0]
    msg.effort = [30.0, -4.5]
    return msg


def _diagnostics() -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp.sec = 3
    status = DiagnosticStatus(level=DiagnosticStatus.WARN, name="plant/command", message="late")
    status.values = [KeyValue(key="reason", value="late"), KeyValue(key="step", value="17")]
    msg.status = [status]
    return msg


def test_joint_state_definition_is_exactly_rosbag2_layout() -> None:
    expected = (
        _msg("sensor_msgs", "JointState")
        + _block("std_msgs/Header")
        + _block("builtin_interfaces/Time")
    )
    assert message_definition("sensor_msgs/msg/JointState") == expected
    assert message_definition("sensor_msgs/JointState") == expected


def test_dependencies_sorted_depth_first_each_once() -> None:
    text = message_definition("diagnostic_msgs/msg/DiagnosticArray")
    headers = [line for line in text.splitlines() if line.startswith("MSG: ")]
    assert headers == [
        "MSG: diagnostic_msgs/DiagnosticStatus",
        "MSG: diagnostic_msgs/KeyValue",
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
    ]
    wrench = message_definition("geometry_msgs/msg/WrenchStamped")
    # Vector3 is used twice (force, torque) but defined once.
    assert wrench.count("MSG: geometry_msgs/Vector3\n") == 1
    assert wrench.count(SEPARATOR) == 4
    assert all(len(line) == 80 for line in wrench.splitlines() if line.startswith("="))


@pytest.mark.parametrize(
    ("type_name", "message"),
    [
        ("sensor_msgs/msg/JointState", _joint_state()),
        ("diagnostic_msgs/msg/DiagnosticArray", _diagnostics()),
    ],
)
def test_mcap_ros2_decodes_with_the_definition(type_name: str, message: object) -> None:
    schema = Schema(
        id=1,
        name=type_name,
        encoding="ros2msg",
        data=message_definition(type_name).encode("utf-8"),
    )
    decoder = DecoderFactory().decoder_for("cdr", schema)
    assert decoder is not None
    decoded = decoder(serialize_message(message))
    if type_name.endswith("JointState"):
        assert decoded.header.stamp.sec == 12
        assert decoded.header.stamp.nanosec == 345_000_000
        assert decoded.header.frame_id == "pelvis"
        assert list(decoded.name) == ["hip", "knee"]
        assert list(decoded.effort) == [30.0, -4.5]
    else:
        assert decoded.status[0].name == "plant/command"
        assert decoded.status[0].level == 1  # WARN
        assert [(kv.key, kv.value) for kv in decoded.status[0].values] == [
            ("reason", "late"),
            ("step", "17"),
        ]


def test_rosbags_parses_and_decodes_with_the_definition() -> None:
    typestore = get_typestore(Stores.EMPTY)
    typestore.register(
        get_types_from_msg(
            message_definition("sensor_msgs/msg/JointState"), "sensor_msgs/msg/JointState"
        )
    )
    decoded = typestore.deserialize_cdr(
        serialize_message(_joint_state()), "sensor_msgs/msg/JointState"
    )
    assert decoded.header.stamp.sec == 12  # type: ignore[attr-defined]
    assert list(decoded.name) == ["hip", "knee"]  # type: ignore[attr-defined]
    assert list(decoded.position) == [0.25, -0.5]  # type: ignore[attr-defined]


@pytest.fixture
def fake_prefix(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An ament prefix with a made-up package exercising the .msg syntax corners."""
    (tmp_path / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (tmp_path / "share" / "ament_index" / "resource_index" / "packages" / "fake_msgs").touch()
    msg_dir = tmp_path / "share" / "fake_msgs" / "msg"
    msg_dir.mkdir(parents=True)
    (msg_dir / "Inner.msg").write_text(
        "# A comment line; the next line is blank\n"
        "\n"
        "int32 LIMIT=5  # a constant with a comment\n"
        'string LABEL="a # b = c"\n'
        "float64[3] xyz\n"
        "string<=5 short\n"
        "string[<=4] names\n"
        "uint8[] data\n"
        "int16 indented -3\n",
        encoding="utf-8",
    )
    (msg_dir / "Outer.msg").write_text(
        "std_msgs/Header header\n"
        "Inner[] inners  # relative name, same package\n"
        "Inner single\n"
        "fake_msgs/Inner[2] pair\n"
        "builtin_interfaces/Time t\n",
        encoding="utf-8",
    )
    # ROS 1 style bare Header: resolved to std_msgs/Header (rosbags does the same).
    (msg_dir / "Legacy.msg").write_text("Header header\nInner inner\n", encoding="utf-8")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    return tmp_path


def test_syntax_corners(fake_prefix: Path) -> None:
    share = fake_prefix / "share" / "fake_msgs" / "msg"
    text = message_definition("fake_msgs/msg/Outer")
    expected = (
        (share / "Outer.msg").read_text(encoding="utf-8")
        + _block("builtin_interfaces/Time")
        + f"\n{SEPARATOR}\nMSG: fake_msgs/Inner\n"
        + (share / "Inner.msg").read_text(encoding="utf-8")
        + _block("std_msgs/Header")  # its Time dependency was already written
    )
    assert text == expected
    assert starts_with_stamp("fake_msgs/msg/Outer")
    assert not starts_with_stamp("fake_msgs/msg/Inner")

    # Both independent parsers accept it, and agree on the wire format.
    typestore = get_typestore(Stores.EMPTY)
    typestore.register(get_types_from_msg(text, "fake_msgs/msg/Outer"))
    inner_cls = typestore.types["fake_msgs/msg/Inner"]
    outer_cls = typestore.types["fake_msgs/msg/Outer"]
    header_cls = typestore.types["std_msgs/msg/Header"]
    time_cls = typestore.types["builtin_interfaces/msg/Time"]

    def inner(k: int) -> Any:
        return inner_cls(
            xyz=np.array([k, k + 0.5, -k], dtype=np.float64),
            short="ab",
            names=["x", "y"],
            data=np.array([1, 2, k], dtype=np.uint8),
            indented=-k,
        )

    outer = outer_cls(
        header=header_cls(stamp=time_cls(sec=4, nanosec=5), frame_id="f"),
        inners=[inner(1), inner(2)],
        single=inner(3),
        pair=[inner(4), inner(5)],
        t=time_cls(sec=6, nanosec=7),
    )
    raw = bytes(typestore.serialize_cdr(outer, "fake_msgs/msg/Outer"))
    schema = Schema(id=1, name="fake_msgs/msg/Outer", encoding="ros2msg", data=text.encode())
    decoder = DecoderFactory().decoder_for("cdr", schema)
    assert decoder is not None
    decoded = decoder(raw)
    assert decoded.header.stamp.nanosec == 5
    assert [x.indented for x in decoded.inners] == [-1, -2]
    assert list(decoded.pair[1].xyz) == [5.0, 5.5, -5.0]
    assert decoded.single.names == ["x", "y"]
    assert decoded.t.sec == 6


@pytest.mark.parametrize("type_name", ["nonexistent_msgs/msg/Thing", "sensor_msgs/msg/NoSuchType"])
def test_unknown_type_is_a_bag_error_naming_it(type_name: str) -> None:
    with pytest.raises(BagError, match=type_name.split("/")[-1]) as info:
        message_definition(type_name)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("type_name", ["JointState", "sensor_msgs/srv/JointState", "a/b/c/d", ""])
def test_malformed_type_name_is_a_bag_error(type_name: str) -> None:
    with pytest.raises(BagError, match="not a message type name"):
        message_definition(type_name)


def test_bare_header_means_std_msgs_header(fake_prefix: Path) -> None:
    text = message_definition("fake_msgs/msg/Legacy")
    headers = [line for line in text.splitlines() if line.startswith("MSG: ")]
    assert headers == [
        "MSG: fake_msgs/Inner",
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
    ]
    assert starts_with_stamp("fake_msgs/msg/Legacy")
    _constants, fields = get_types_from_msg(text, "fake_msgs/msg/Legacy")["fake_msgs/msg/Legacy"]
    field_types = {name: spec[1] for name, spec in fields}
    assert field_types["header"] == "std_msgs/msg/Header"


def test_unknown_dependency_is_a_bag_error(fake_prefix: Path) -> None:
    msg_dir = fake_prefix / "share" / "fake_msgs" / "msg"
    (msg_dir / "Broken.msg").write_text("Missing thing\n", encoding="utf-8")
    with pytest.raises(BagError, match="fake_msgs/msg/Missing"):
        message_definition("fake_msgs/msg/Broken")
