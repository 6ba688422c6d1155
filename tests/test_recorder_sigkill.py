"""The recorder as a process: SIGTERM/SIGINT and even SIGKILL of the recorder finish the bag
(its writer process finishes it when its input ends); SIGKILL of the writer leaves a file
readable up to its last flush or complete chunk."""

from __future__ import annotations

import os

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "61")

import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import rclpy
from mcap.reader import make_reader
from rclpy.context import Context
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState

import exo_bag
from exo_bag.reader import read_messages, read_metadata, topic_counts
from exo_core.errors import BagError

N_MESSAGES = 400
STEP_NS = 1_000_000
START_NS = 2_000_000_000
MAGIC = b"\x89MCAP0\r\n"
TIMEOUT_S = 120.0  # generous: only bounds a hang, never asserted on
QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def _wait_for(condition: Callable[[], bool], what: str, proc: subprocess.Popen[bytes]) -> None:
    """Poll ``condition`` until it holds; fail if the recorder dies or it never holds."""
    deadline = time.monotonic() + TIMEOUT_S
    while not condition():
        if proc.poll() is not None:
            raise AssertionError(f"recorder exited ({proc.returncode}) while waiting for {what}")
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up waiting for {what}")
        time.sleep(0.05)


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    package_root = Path(exo_bag.__file__).resolve().parents[2]
    paths = [str(package_root), *filter(None, env.get("PYTHONPATH", "").split(os.pathsep))]
    env["PYTHONPATH"] = os.pathsep.join(paths)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


class Rig:
    """A recorder subprocess and a publisher in this process, on topics of this test only."""

    def __init__(self, tmp_path: Path, node: Node, extra: list[str]) -> None:
        prefix = f"/exo_rec_{uuid.uuid4().hex[:8]}"
        self.topic = f"{prefix}/joint_states"
        self.clock_topic = f"{prefix}/clock"
        self.bag = tmp_path / "recorded.mcap"
        self.log = tmp_path / "recorder.log"
        args = [
            sys.executable,
            "-m",
            "exo_bag.nodes.recorder_node",
            "--ros-args",
            "-p",
            f"bag_path:={self.bag}",
            "-p",
            f"topics:=['{self.clock_topic}', '{self.topic}']",
            "-p",
            "types:=['rosgraph_msgs/msg/Clock', 'sensor_msgs/msg/JointState']",
            "-p",
            """metadata_json:='{"test": "recorder"}'""",
            *extra,
        ]
        with self.log.open("wb") as log:
            self.proc = subprocess.Popen(args, env=_child_env(), stdout=log, stderr=log)
        self.publisher: Publisher = node.create_publisher(JointState, self.topic, QOS)
        self.sent: list[JointState] = []

    def readable(self) -> int:
        """Messages of the test topic currently readable from the bag (0 if none yet)."""
        try:
            return sum(1 for m in read_messages(self.bag) if m.topic == self.topic)
        except BagError:
            return 0

    def publish_all(self) -> None:
        _wait_for(
            lambda: self.publisher.get_subscription_count() >= 1, "the subscription", self.proc
        )
        for k in range(N_MESSAGES):
            msg = JointState(name=["hip", "knee"], position=[0.001 * k, -0.5], effort=[1.0, 2.0])
            t = START_NS + k * STEP_NS
            msg.header.stamp.sec = t // 1_000_000_000
            msg.header.stamp.nanosec = t % 1_000_000_000
            self.publisher.publish(msg)
            self.sent.append(msg)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=TIMEOUT_S)

    def output(self) -> str:
        return self.log.read_text(errors="replace")


@pytest.fixture
def node() -> Iterator[Node]:
    ctx = Context()
    rclpy.init(context=ctx)
    test_node = rclpy.create_node(f"recorder_test_{os.getpid()}", context=ctx)
    try:
        yield test_node
    finally:
        test_node.destroy_node()
        ctx.try_shutdown()


@pytest.fixture
def make_rig(tmp_path: Path, node: Node) -> Iterator[Callable[[list[str]], Rig]]:
    rigs: list[Rig] = []

    def make(extra: list[str]) -> Rig:
        rig = Rig(tmp_path, node, extra)
        rigs.append(rig)
        return rig

    yield make
    for rig in rigs:
        rig.stop()


def _assert_prefix(rig: Rig, count: int) -> None:
    messages = [m for m in read_messages(rig.bag) if m.topic == rig.topic]
    assert len(messages) == count
    # Compare content, not bytes: CDR padding bytes are unspecified and differ between
    # serializations of the same message.
    assert [list(m.msg.position) for m in messages] == [list(s.position) for s in rig.sent[:count]]
    assert [m.log_time_ns for m in messages] == [START_NS + k * STEP_NS for k in range(count)]


def _writer_pid(rig: Rig) -> int:
    """The recorder's bag writer process (its only child)."""
    children = Path(f"/proc/{rig.proc.pid}/task/{rig.proc.pid}/children").read_text().split()
    assert len(children) == 1, children
    return int(children[0])


def _gone(pid: int) -> bool:
    """Whether ``pid`` has exited (a zombie nobody reaps counts: it runs no more)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return True
    return stat.rsplit(")", 1)[1].split()[0] in ("Z", "X")


def _kill_writer(pid: int, rig: Rig) -> None:
    os.kill(pid, signal.SIGKILL)
    _wait_for(lambda: _gone(pid), "the writer to die", rig.proc)


def test_sigkill_of_the_recorder_still_finishes_the_bag(
    make_rig: Callable[[list[str]], Rig],
) -> None:
    rig = make_rig(["-p", "chunk_size:=4096", "-p", "flush_period_s:=0.2"])
    rig.publish_all()
    _wait_for(lambda: rig.readable() == N_MESSAGES, "all messages on disk", rig.proc)
    writer = _writer_pid(rig)
    rig.proc.send_signal(signal.SIGKILL)
    rig.proc.wait(timeout=TIMEOUT_S)
    assert rig.proc.returncode == -signal.SIGKILL
    # The writer's input ends with the recorder: it finishes the file (summary and footer).
    deadline = time.monotonic() + TIMEOUT_S
    while not _gone(writer):
        assert time.monotonic() < deadline, "the writer did not finish"
        time.sleep(0.05)
    assert rig.bag.read_bytes().endswith(MAGIC)
    _assert_prefix(rig, N_MESSAGES)
    assert topic_counts(rig.bag) == {rig.clock_topic: 0, rig.topic: N_MESSAGES}
    assert read_metadata(rig.bag) == {"test": "recorder"}
    # The writer says so on the recorder's stderr, in one line (no BrokenPipeError traceback).
    last = rig.output().strip().splitlines()[-1]
    assert last == (
        f"exo_bag writer: the recorder stopped without closing the bag; {rig.bag} finished, "
        f"{N_MESSAGES} messages"
    )
    assert "Traceback" not in rig.output()


def test_sigkill_of_the_writer_after_flush_keeps_every_message(
    make_rig: Callable[[list[str]], Rig],
) -> None:
    rig = make_rig(["-p", "chunk_size:=4096", "-p", "flush_period_s:=0.2"])
    rig.publish_all()
    _wait_for(lambda: rig.readable() == N_MESSAGES, "all messages on disk", rig.proc)
    _kill_writer(_writer_pid(rig), rig)
    assert not rig.bag.read_bytes().endswith(MAGIC)  # never finished: no summary, no footer
    _assert_prefix(rig, N_MESSAGES)
    # A channel is written with its topic's first publisher or message (so that it carries
    # the publishers' QoS); the clock had neither, and the bag was never finished.
    assert topic_counts(rig.bag) == {rig.topic: N_MESSAGES}
    assert read_metadata(rig.bag) == {"test": "recorder"}
    # The recorder notices at its next batch: it says why and exits with an error.
    rig.publisher.publish(rig.sent[0])
    rig.proc.wait(timeout=TIMEOUT_S)
    assert rig.proc.returncode == 1
    assert "recording stopped" in rig.output()


def test_sigkill_of_the_writer_without_flush_keeps_complete_chunks(
    make_rig: Callable[[list[str]], Rig],
) -> None:
    chunk_size = 2048
    rig = make_rig(["-p", f"chunk_size:={chunk_size}", "-p", "flush_period_s:=0.0"])
    rig.publish_all()
    # Without the timer only full chunks reach the disk; at most one chunk stays in memory.
    per_chunk = chunk_size // len(serialize_message(rig.sent[0])) + 1
    _wait_for(lambda: rig.readable() >= N_MESSAGES - per_chunk, "the full chunks on disk", rig.proc)
    _kill_writer(_writer_pid(rig), rig)
    count = rig.readable()
    assert N_MESSAGES - per_chunk <= count < N_MESSAGES
    _assert_prefix(rig, count)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signal_finishes_the_bag(make_rig: Callable[[list[str]], Rig], signum: int) -> None:
    rig = make_rig(["-p", "chunk_size:=4096", "-p", "flush_period_s:=0.2"])
    rig.publish_all()
    _wait_for(lambda: rig.readable() == N_MESSAGES, "all messages on disk", rig.proc)
    rig.proc.send_signal(signum)
    rig.proc.wait(timeout=TIMEOUT_S)
    assert rig.proc.returncode == 0, rig.output()
    assert rig.bag.read_bytes().endswith(MAGIC)
    with rig.bag.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    assert summary.statistics is not None
    assert summary.statistics.message_count == N_MESSAGES
    _assert_prefix(rig, N_MESSAGES)
    with AnyReader([rig.bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts == {rig.clock_topic: 0, rig.topic: N_MESSAGES}
    # Quiet: the start's line, then one line of its own (no rosout complaint, no traceback).
    lines = rig.output().strip().splitlines()
    assert len(lines) == 2, lines
    assert "recording 2 topics" in lines[0]
    assert lines[1] == (
        f"recorder: bag {rig.bag} finished ({rig.clock_topic}: 0, {rig.topic}: {N_MESSAGES})"
    )


def test_invalid_metadata_json_fails_at_startup(tmp_path: Path) -> None:
    args = [
        sys.executable,
        "-m",
        "exo_bag.nodes.recorder_node",
        "--ros-args",
        "-p",
        f"bag_path:={tmp_path / 'never.mcap'}",
        "-p",
        "metadata_json:='{not json'",
    ]
    done = subprocess.run(
        args, check=False, env=_child_env(), capture_output=True, timeout=TIMEOUT_S
    )
    assert done.returncode == 2
    stderr = done.stderr.decode()
    assert "metadata_json" in stderr
    assert "Traceback" not in stderr
    assert not (tmp_path / "never.mcap").exists()


def test_an_unknown_parameter_is_refused_before_the_bag_is_made(tmp_path: Path) -> None:
    """As the plant and controllers do: named, with the nearest known name, status 2, no file."""
    bag = tmp_path / "never.mcap"
    args = [
        sys.executable,
        "-m",
        "exo_bag.nodes.recorder_node",
        "--ros-args",
        "-p",
        f"bag_path:={bag}",
        "-p",
        "chunk_sise:=4096",
    ]
    done = subprocess.run(
        args, check=False, env=_child_env(), capture_output=True, text=True, timeout=TIMEOUT_S
    )
    assert done.returncode == 2, done.stderr
    line = done.stderr.strip().splitlines()[-1]
    assert line.startswith("recorder: invalid parameter 'chunk_sise'"), done.stderr
    assert "(did you mean 'chunk_size'?)" in line
    assert "Traceback" not in done.stderr
    assert not bag.exists()
