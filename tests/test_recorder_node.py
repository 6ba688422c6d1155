"""The recorder node in-process: parameter validation, sim-time stamping, batches, overflow."""

from __future__ import annotations

import os
import subprocess
import sys

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "61")

import struct
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from mcap.reader import make_reader
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from exo_bag.msgdefs import stamp_from_cdr
from exo_bag.nodes.recorder_node import TAP_DEPTH, RecorderNode
from exo_bag.reader import read_messages, read_metadata
from exo_core.errors import BagError, ParameterError

QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
TIMEOUT_S = 60.0  # bounds a hang only
STRING = "std_msgs/msg/String"


@pytest.fixture
def ctx() -> Iterator[Context]:
    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        context.try_shutdown()


def _spin_until(executor: SingleThreadedExecutor, condition: Callable[[], bool]) -> None:
    deadline = time.monotonic() + TIMEOUT_S
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached while spinning")
        executor.spin_once(timeout_sec=0.05)


def _subscribed(publisher: Publisher) -> Callable[[], bool]:
    return lambda: publisher.get_subscription_count() >= 1


def _text_recorder(ctx: Context, bag: Path, topic: str, **more: object) -> RecorderNode:
    """A recorder of one ``std_msgs/String`` topic into ``bag``, with ``more`` parameters."""
    values: dict[str, object] = {"bag_path": str(bag), "topics": [topic], "types": [STRING]}
    values.update(more)
    return RecorderNode(
        context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()]
    )


def test_stamp_from_cdr_both_endians() -> None:
    little = b"\x00\x01\x00\x00" + struct.pack("<iI", 3, 250) + b"rest"
    big = b"\x00\x00\x00\x00" + struct.pack(">iI", 3, 250)
    assert stamp_from_cdr(little) == 3_000_000_250
    assert stamp_from_cdr(big) == 3_000_000_250
    assert stamp_from_cdr(b"\x00\x01\x00\x00\x01") is None


@pytest.mark.parametrize(
    ("overrides", "parameter"),
    [
        ({}, "bag_path"),
        ({"metadata_json": "{not json"}, "metadata_json"),
        ({"metadata_json": '["a"]'}, "metadata_json"),
        ({"metadata_json": '{"seed": 7}'}, "metadata_json"),
        ({"topics": ["/a", "/b"], "types": ["sensor_msgs/msg/JointState"]}, "types"),
        ({"topics": ["/a"], "types": ["sensor_msgs/msg/Nope"]}, "types"),
        ({"topics": ["/a"], "types": ["not a type"]}, "types"),
        ({"chunk_size": 0}, "chunk_size"),
        ({"drain_period_s": 0.0}, "drain_period_s"),
        ({"status_period_s": -1.0}, "status_period_s"),
        ({"chunk_sise": 4096}, "chunk_sise"),
    ],
)
def test_bad_parameters_fail_naming_the_parameter_and_leave_no_file(
    ctx: Context, tmp_path: Path, overrides: dict[str, object], parameter: str
) -> None:
    """Every parameter is checked before the bag is made: a refused one leaves no file."""
    values = {"bag_path": str(tmp_path / "x.mcap"), **overrides}
    if parameter == "bag_path":
        values.pop("bag_path")
    params = [Parameter(name, value=value) for name, value in values.items()]
    with pytest.raises(ParameterError, match=parameter) as info:
        RecorderNode(context=ctx, parameter_overrides=params)
    assert "\n" not in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_a_bag_that_cannot_be_created_is_a_one_line_error(ctx: Context, tmp_path: Path) -> None:
    missing = tmp_path / "no_such_dir" / "x.mcap"
    with pytest.raises(BagError, match="cannot create bag") as info:
        RecorderNode(context=ctx, parameter_overrides=[Parameter("bag_path", value=str(missing))])
    assert "\n" not in str(info.value)


def test_log_time_is_header_stamp_else_latest_clock(ctx: Context, tmp_path: Path) -> None:
    prefix = f"/exo_rec_{uuid.uuid4().hex[:8]}"
    clock_topic, state_topic, text_topic = f"{prefix}/clock", f"{prefix}/js", f"{prefix}/text"
    bag = tmp_path / "stamps.mcap"
    recorder = RecorderNode(
        context=ctx,
        parameter_overrides=[
            Parameter("bag_path", value=str(bag)),
            Parameter("topics", value=[clock_topic, state_topic, text_topic]),
            Parameter(
                "types",
                value=[
                    "rosgraph_msgs/msg/Clock",
                    "sensor_msgs/msg/JointState",
                    "std_msgs/msg/String",
                ],
            ),
            Parameter("metadata_json", value='{"controller": "pd", "seed": "3"}'),
        ],
    )
    publisher_node = rclpy.create_node(f"stamp_pub_{os.getpid()}", context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(recorder)
    executor.add_node(publisher_node)
    try:
        clock_pub = publisher_node.create_publisher(Clock, clock_topic, QOS)
        state_pub = publisher_node.create_publisher(JointState, state_topic, QOS)
        text_pub = publisher_node.create_publisher(String, text_topic, QOS)
        for pub in (clock_pub, state_pub, text_pub):
            _spin_until(executor, _subscribed(pub))

        # Published with no spinning in between: the recorder takes them in one batch, and
        # the stamps must still be those of publication order (the text before the clock has
        # no clock yet, the one after it has the clock).
        text_pub.publish(String(data="before any clock"))
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = 5, 500
        clock_pub.publish(clock)
        text_pub.publish(String(data="after clock"))
        stamped = JointState(name=["hip"], position=[0.1])
        stamped.header.stamp.sec, stamped.header.stamp.nanosec = 7, 25
        state_pub.publish(stamped)
        state_pub.publish(JointState(name=["hip"], position=[0.2]))  # unset stamp
        _spin_until(
            executor,
            lambda: (
                recorder.received(text_topic) == 2
                and recorder.received(state_topic) == 2
                and recorder.received(clock_topic) == 1
            ),
        )
        clock.clock.sec = 6
        clock_pub.publish(clock)
        text_pub.publish(String(data="a later batch"))
        _spin_until(executor, lambda: recorder.received(text_topic) == 3)
        with pytest.raises(BagError, match="not recorded"):
            recorder.received("/elsewhere")
    finally:
        recorder.close()
        recorder.close()  # idempotent
        executor.shutdown()
        publisher_node.destroy_node()
        recorder.destroy_node()  # closes the bag too; harmless after close()

    times = {(m.topic, m.log_time_ns) for m in read_messages(bag)}
    assert times == {
        (text_topic, 0),  # no clock yet
        (clock_topic, 5_000_000_500),
        (text_topic, 5_000_000_500),  # unstamped type: latest clock
        (state_topic, 7_000_000_025),  # header stamp
        (state_topic, 5_000_000_500),  # zero header stamp: latest clock
        (clock_topic, 6_000_000_500),
        (text_topic, 6_000_000_500),
    }
    texts = [m.msg.data for m in read_messages(bag) if m.topic == text_topic]
    assert texts == ["before any clock", "after clock", "a later batch"]
    assert read_metadata(bag) == {"controller": "pd", "seed": "3"}


def test_a_full_queue_is_reported_not_silent(ctx: Context, tmp_path: Path) -> None:
    topic = f"/exo_rec_{uuid.uuid4().hex[:8]}/text"
    recorder = _text_recorder(ctx, tmp_path / "full.mcap", topic)
    publisher_node = rclpy.create_node(f"full_pub_{os.getpid()}", context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(publisher_node)  # not the recorder: nothing drains while we publish
    try:
        pub = publisher_node.create_publisher(String, topic, QOS)
        _spin_until(executor, _subscribed(pub))
        for k in range(TAP_DEPTH + 5):
            pub.publish(String(data=str(k)))
        executor.add_node(recorder)
        _spin_until(executor, lambda: recorder.received(topic) == TAP_DEPTH)
        assert recorder.overflows == 1
    finally:
        executor.shutdown()
        publisher_node.destroy_node()
        recorder.destroy_node()
    kept = [m.msg.data for m in read_messages(tmp_path / "full.mcap")]
    assert kept == [str(k) for k in range(5, TAP_DEPTH + 5)]  # the oldest were overwritten


def test_the_scenario_knows_the_recorders_parameters() -> None:
    """``exo_bringup.scenario.RECORDER_KEYS`` (what a scenario's ``recorder:`` may set) are the
    parameters the recorder documents and declares (each is declared from its docstring entry)."""
    from exo_bag.nodes import recorder_node
    from exo_bringup.scenario import RECORDER_KEYS
    from exo_core.ros.params import docstring_entries

    assert set(docstring_entries(recorder_node.__doc__, "Parameters")) == set(RECORDER_KEYS)


def test_chunks_are_small_and_flushed_often_by_default(ctx: Context, tmp_path: Path) -> None:
    """What a kill of the writer can lose: one 16 KiB chunk, or 0.1 s of messages."""
    recorder = RecorderNode(
        context=ctx, parameter_overrides=[Parameter("bag_path", value=str(tmp_path / "d.mcap"))]
    )
    try:
        assert recorder.get_parameter("chunk_size").value == 16 * 1024
        assert recorder.get_parameter("flush_period_s").value == 0.1
    finally:
        recorder.destroy_node()


LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
WATCHED = QoSProfile(  # reliable, as the recorder's subscriptions are, but with a deadline
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
    deadline=Duration(seconds=2.5),
)


def test_the_status_says_what_the_taps_matched_at_once_and_to_late_subscribers(
    ctx: Context, tmp_path: Path
) -> None:
    """With no periodic report, a report still goes out when a tap's matches change.

    The plant waits for it (``exo_plant.connection``): it subscribes when it sees the taps,
    perhaps after the first report, which it gets anyway (transient local, the latest one).
    """
    from exo_bag.nodes.recorder_node import STATUS_TOPIC
    from exo_core.ros.messages import REPORT_QOS

    topic = f"/exo_rec_{uuid.uuid4().hex[:8]}/matched"
    recorder = _text_recorder(ctx, tmp_path / "m.mcap", topic, status_period_s=0.0)
    late = rclpy.create_node(f"late_{os.getpid()}", context=ctx)
    reports: list[dict[str, str]] = []
    late.create_subscription(
        DiagnosticArray,
        STATUS_TOPIC,
        lambda m: reports.append({kv.key: kv.value for s in m.status for kv in s.values}),
        REPORT_QOS,
    )
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(recorder)
    executor.add_node(late)
    try:
        _spin_until(executor, lambda: bool(reports))
        assert reports[-1][f"matched {topic}"] == "0"  # made before this subscription
        late.create_publisher(String, topic, 10)
        _spin_until(executor, lambda: reports[-1].get(f"matched {topic}") == "1")
    finally:
        executor.shutdown()
        late.destroy_node()
        recorder.destroy_node()


@pytest.mark.parametrize("layout", ["file", "folder"])
def test_the_bag_holds_the_qos_each_publisher_offered_and_the_types_hash(
    ctx: Context, tmp_path: Path, layout: str
) -> None:
    """A transient_local depth-1 publisher before the first message, one with a deadline after.

    The channel (and the rosbag2 record, and metadata.yaml) carry the first, as the graph
    reported it; the bag's exostack_offered_qos record carries both. The type hash is the one
    the publishers announce. The folder layout opens in rosbags, every message decoded.
    """
    from rosbags.interfaces import QosDurability, QosReliability
    from rosbags.rosbag2 import Reader as Rosbag2Reader
    from rosbags.typesys import Stores, get_typestore

    from exo_bag import rosbag2
    from exo_bag.nodes.recorder_node import STATUS_TOPIC, offered_qos
    from exo_bag.reader import read_offered_qos, read_rosbag2_metadata

    topic = f"/exo_rec_{uuid.uuid4().hex[:8]}/latched"
    bag = tmp_path / ("qos.mcap" if layout == "file" else "qos")
    recorder = RecorderNode(
        context=ctx,
        parameter_overrides=[
            Parameter("bag_path", value=str(bag)),
            Parameter("topics", value=[topic]),
            Parameter("types", value=["std_msgs/msg/String"]),
            Parameter("status_period_s", value=0.05),
        ],
    )
    publisher_node = rclpy.create_node(f"qos_pub_{os.getpid()}", context=ctx)
    status: dict[str, str] = {}
    publisher_node.create_subscription(
        DiagnosticArray,
        STATUS_TOPIC,
        lambda m: status.update({kv.key: kv.value for s in m.status for kv in s.values}),
        10,
    )
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(recorder)
    executor.add_node(publisher_node)
    try:
        latched = publisher_node.create_publisher(String, topic, LATCHED)
        _spin_until(executor, _subscribed(latched))
        [info] = publisher_node.get_publishers_info_by_topic(topic)
        announced_hash = str(info.topic_type_hash)
        first = offered_qos(info.qos_profile)
        latched.publish(String(data="first"))
        _spin_until(executor, lambda: recorder.received(topic) == 1)
        watched = publisher_node.create_publisher(String, topic, WATCHED)
        _spin_until(executor, lambda: status.get(f"publishers {topic}") == "2")
        second = next(
            offered_qos(i.qos_profile)
            for i in publisher_node.get_publishers_info_by_topic(topic)
            if i.qos_profile.durability == DurabilityPolicy.VOLATILE
        )
        _spin_until(executor, _subscribed(watched))
        watched.publish(String(data="second"))
        _spin_until(executor, lambda: recorder.received(topic) == 2)
    finally:
        executor.shutdown()
        publisher_node.destroy_node()
        recorder.destroy_node()

    # What DDS discovery reports of a publisher: no history or depth (rosbag2 records the same).
    assert (first.history, first.depth) == ("unknown", 0)
    assert (first.reliability, first.durability) == ("reliable", "transient_local")
    assert (second.reliability, second.durability) == ("reliable", "volatile")
    assert second.deadline_ns == 2_500_000_000 and first.deadline_ns == rosbag2.INFINITE_NS
    storage = bag if layout == "file" else bag / "qos_0.mcap"
    with storage.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    [channel] = summary.channels.values()
    assert rosbag2.parse_qos_profiles(channel.metadata["offered_qos_profiles"]) == (first,)
    assert channel.metadata["topic_type_hash"] == announced_hash
    assert announced_hash.startswith("RIHS01_")
    record = read_rosbag2_metadata(bag)
    assert rosbag2.offered_qos_by_topic(record, "record") == {topic: (first,)}
    [entry] = record["topics_with_message_count"]
    assert entry["message_count"] == 2 == record["message_count"]
    assert entry["topic_metadata"]["type_description_hash"] == announced_hash
    assert read_offered_qos(bag) == {topic: (first, second)}
    if layout == "folder":
        assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "qos_0.mcap"]
        typestore = get_typestore(Stores.ROS2_JAZZY)
        with Rosbag2Reader(bag) as reader:
            [connection] = reader.connections
            [qos] = connection.ext.offered_qos_profiles
            assert (qos.reliability, qos.durability) == (
                QosReliability.RELIABLE,
                QosDurability.TRANSIENT_LOCAL,
            )
            assert connection.digest == announced_hash
            texts = [
                typestore.deserialize_cdr(raw, c.msgtype).data for c, _, raw in reader.messages()
            ]
        assert texts == ["first", "second"]


STOPPED_WHILE_BUILT = """
import os, signal, sys, time
import rclpy
import exo_bag.writer_process as wp
from exo_bag.nodes import recorder_node

started = wp.WriterProcess.__init__

def start_then_signal(self, *args, **kwargs):
    # The moment of a new user's trial: the writer runs, the taps are not made yet, and a
    # SIGINT shuts the context down (rclpy's handlers, from their own thread).
    started(self, *args, **kwargs)
    os.kill(os.getpid(), signal.SIGINT)
    deadline = time.monotonic() + 60.0  # bounds a hang only
    while rclpy.ok() and time.monotonic() < deadline:
        time.sleep(0.01)

wp.WriterProcess.__init__ = start_then_signal
recorder_node.main(sys.argv[1:])
"""


def test_a_signal_between_the_writers_start_and_the_taps_ends_it_with_one_line(
    tmp_path: Path,
) -> None:
    """It ended in ``NotInitializedException``'s traceback and status 1 (found 2026-12-24)."""
    bag = tmp_path / "b.mcap"
    env = {**os.environ, "ROS_DOMAIN_ID": str(1 + (os.getpid() + 11) % 100)}
    result = subprocess.run(
        [sys.executable, "-c", STOPPED_WHILE_BUILT, "--ros-args", "-p", f"bag_path:={bag}"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert result.returncode == 130, result.stderr
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines()[-1] == "recorder: SIGINT while starting; stopped"
