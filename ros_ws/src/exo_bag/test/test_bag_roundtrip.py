"""BagWriter files read back by the independent rosbags library and by our reader."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "61")

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.interfaces import (
    ConnectionExtRosbag2,
    QosDurability,
    QosHistory,
    QosReliability,
)
from rosbags.rosbag2 import Reader as Rosbag2Reader
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from exo_bag.msgdefs import message_definition
from exo_bag.reader import read_messages, read_metadata, topic_counts
from exo_bag.rosbag2 import OfferedQos
from exo_bag.writer import BagWriter
from exo_core.errors import BagError

TYPES = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/hip_force": "geometry_msgs/msg/WrenchStamped",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}
N_STEPS = 120
STEP_NS = 5_000_000  # 200 Hz
METADATA = {"scenario": "walk", "seed": "7", "note": "ünïcode ok"}
OFFERED = (OfferedQos("keep_last", 1000, "reliable", "volatile"),)


def _stamp(msg_stamp: object, t_ns: int) -> None:
    msg_stamp.sec = t_ns // 1_000_000_000  # type: ignore[attr-defined]
    msg_stamp.nanosec = t_ns % 1_000_000_000  # type: ignore[attr-defined]


def _messages() -> list[tuple[str, int, object]]:
    """A little run: clock and states every step, a wrench every other, diagnostics twice."""
    out: list[tuple[str, int, object]] = []
    for k in range(N_STEPS):
        t = k * STEP_NS
        clock = Clock()
        _stamp(clock.clock, t)
        out.append(("/clock", t, clock))
        state = JointState()
        _stamp(state.header.stamp, t)
        state.name = ["hip", "knee", "ankle"]
        state.position = [0.01 * k, -0.02 * k, 0.5]
        state.velocity = [1.0, -2.0, 0.0]
        state.effort = [float(k), 2.5, -1.0]
        out.append(("/joint_states", t, state))
        if k % 2 == 0:
            wrench = WrenchStamped()
            _stamp(wrench.header.stamp, t)
            wrench.header.frame_id = "pelvis"
            wrench.wrench.force.x = 10.0 + k
            wrench.wrench.torque.z = -0.5 * k
            out.append(("/hip_force", t, wrench))
        if k in (40, 90):
            diag = DiagnosticArray()
            _stamp(diag.header.stamp, t)
            diag.status = [
                DiagnosticStatus(
                    level=DiagnosticStatus.WARN,
                    name="plant/command",
                    message="command late",
                    values=[KeyValue(key="reason", value="late")],
                )
            ]
            out.append(("/diagnostics", t, diag))
    return out


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[tuple[str, int, bytes]]]:
    path = tmp_path_factory.mktemp("bags") / "run.mcap"
    written: list[tuple[str, int, bytes]] = []
    with BagWriter(path, METADATA, chunk_size=4096) as bag:
        for topic, type_name in TYPES.items():
            bag.add_topic(topic, type_name, OFFERED)
        for topic, t, msg in _messages():
            data = serialize_message(msg)
            bag.write(topic, data, t)
            written.append((topic, t, data))
        counts = bag.message_counts
    assert counts == {
        "/clock": N_STEPS,
        "/joint_states": N_STEPS,
        "/hip_force": N_STEPS // 2,
        "/diagnostics": 2,
    }
    return path, written


def _expected_counts(written: list[tuple[str, int, bytes]]) -> dict[str, int]:
    counts = dict.fromkeys(TYPES, 0)
    for topic, _, _ in written:
        counts[topic] += 1
    return counts


def test_rosbags_anyreader_reads_the_single_mcap(
    recorded: tuple[Path, list[tuple[str, int, bytes]]],
) -> None:
    path, written = recorded
    # No default typestore: every type must come from the schemas in the file.
    with AnyReader([path]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TYPES
        assert {c.topic: c.msgcount for c in reader.connections} == _expected_counts(written)
        read = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
        decoded = {
            c.topic: reader.deserialize(raw, c.msgtype)
            for c, _, raw in reader.messages()
            if c.topic in ("/joint_states", "/diagnostics")
        }
    assert sorted(read) == sorted(written)
    last_state = decoded["/joint_states"]
    assert list(last_state.name) == ["hip", "knee", "ankle"]  # type: ignore[attr-defined]
    assert list(last_state.effort) == [N_STEPS - 1.0, 2.5, -1.0]  # type: ignore[attr-defined]
    status = decoded["/diagnostics"].status[0]  # type: ignore[attr-defined]
    assert (status.name, status.values[0].key, status.values[0].value) == (
        "plant/command",
        "reason",
        "late",
    )


def test_rosbags_rosbag2_reader_sees_qos_and_definitions(
    recorded: tuple[Path, list[tuple[str, int, bytes]]],
) -> None:
    path, _ = recorded
    with Rosbag2Reader(path) as reader:
        assert reader.message_count == 2 * N_STEPS + N_STEPS // 2 + 2
        for connection in reader.connections:
            assert connection.msgdef.data == message_definition(connection.msgtype)
            assert isinstance(connection.ext, ConnectionExtRosbag2)
            (qos,) = connection.ext.offered_qos_profiles
            assert qos.history == QosHistory.KEEP_LAST
            assert qos.depth == 1000
            assert qos.reliability == QosReliability.RELIABLE
            assert qos.durability == QosDurability.VOLATILE


def test_mcap_header_schemas_channels(
    recorded: tuple[Path, list[tuple[str, int, bytes]]],
) -> None:
    path, _ = recorded
    with path.open("rb") as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        summary = reader.get_summary()
    assert header.profile == "ros2"
    assert "exostack" in header.library
    assert summary is not None
    assert {s.name for s in summary.schemas.values()} == set(TYPES.values())
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    assert len(summary.chunk_indexes) > 3  # small chunks were asked for
    assert {ci.compression for ci in summary.chunk_indexes} == {""}


def test_our_reader_round_trips(recorded: tuple[Path, list[tuple[str, int, bytes]]]) -> None:
    path, written = recorded
    messages = list(read_messages(path))
    # Written in log-time order, so the index's log-time order is the write order.
    assert [(m.topic, m.log_time_ns, m.data) for m in messages] == written
    assert {m.topic: m.type_name for m in messages} == TYPES
    assert read_metadata(path) == METADATA
    assert topic_counts(path) == _expected_counts(written)
    wrench = next(m for m in messages if m.topic == "/hip_force" and m.log_time_ns == 10 * STEP_NS)
    assert wrench.msg.wrench.force.x == 20.0
    assert wrench.msg.header.frame_id == "pelvis"
    state = next(m for m in messages if m.topic == "/joint_states" and m.log_time_ns == 0)
    assert list(state.msg.name) == ["hip", "knee", "ankle"]
    clock = next(m for m in messages if m.topic == "/clock" and m.log_time_ns == 3 * STEP_NS)
    assert clock.msg.clock.nanosec == 3 * STEP_NS


def test_empty_bag_is_complete_and_empty(tmp_path: Path) -> None:
    path = tmp_path / "empty.mcap"
    with BagWriter(path, {}) as bag:
        bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
    assert list(read_messages(path)) == []
    assert topic_counts(path) == {"/joint_states": 0}
    assert read_metadata(path) == {}
    with AnyReader([path]) as reader:
        assert [c.topic for c in reader.connections] == ["/joint_states"]


def test_writer_misuse_is_a_bag_error(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="cannot create bag"):
        BagWriter(tmp_path / "missing_dir" / "x.mcap", {})
    with pytest.raises(BagError, match="cannot create bag"):
        BagWriter(tmp_path, {})
    with pytest.raises(BagError, match="str to str"):
        BagWriter(tmp_path / "bad_meta.mcap", {"seed": 7})  # type: ignore[dict-item]
    path = tmp_path / "x.mcap"
    bag = BagWriter(path, {})
    bag.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    with pytest.raises(BagError, match="already registered"):
        bag.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    with pytest.raises(BagError, match="NoSuch"):
        bag.add_topic("/x", "sensor_msgs/msg/NoSuch")
    with pytest.raises(BagError, match="not registered"):
        bag.write("/joint_states", b"\x00\x01\x00\x00", 0)
    with pytest.raises(BagError, match="negative"):
        bag.write("/clock", serialize_message(Clock()), -1)
    bag.close()
    bag.close()  # idempotent
    assert bag.closed
    with pytest.raises(BagError, match="closed"):
        bag.write("/clock", serialize_message(Clock()), 0)
    assert topic_counts(path) == {"/clock": 0}


def test_sequence_numbers_count_per_channel(
    recorded: tuple[Path, list[tuple[str, int, bytes]]],
) -> None:
    path, _ = recorded
    sequences: dict[str, list[int]] = {}
    with path.open("rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages(log_time_order=False):
            sequences.setdefault(channel.topic, []).append(message.sequence)
    for topic, numbers in sequences.items():
        assert numbers == list(range(1, len(numbers) + 1)), topic
