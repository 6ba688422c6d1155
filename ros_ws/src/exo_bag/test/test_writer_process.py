"""The bag writer process and its stamping, without ROS: batches in, a finished bag out."""

from __future__ import annotations

import os
import signal
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from exo_bag.reader import is_complete, read_messages, read_metadata, topic_counts
from exo_bag.writer_process import SimTimeStamper, TopicSpec, WriterProcess, WriterSpec
from exo_core.errors import BagError

TOPICS = (
    TopicSpec("/clock", "rosgraph_msgs/msg/Clock", True, True),
    TopicSpec("/text", "std_msgs/msg/String", False, False),
    TopicSpec("/js", "sensor_msgs/msg/JointState", True, False),
)
CLOCK, TEXT, STATE = range(3)


def _stamped(sec: int, nanosec: int = 0) -> bytes:
    """A little-endian CDR payload that starts with a stamp (a Clock, or a header's stamp)."""
    return b"\x00\x01\x00\x00" + struct.pack("<iI", sec, nanosec)


def _text(value: str) -> bytes:
    raw = value.encode() + b"\x00"
    return b"\x00\x01\x00\x00" + struct.pack("<I", len(raw)) + raw


def test_unstamped_messages_take_the_clock_current_at_their_publication() -> None:
    stamper = SimTimeStamper(TOPICS)
    # One batch, as the recorder takes it: other topics first, the clock last; the source
    # (publication) timestamps say what came first.
    batch = [
        (TEXT, _text("before"), 10),
        (TEXT, _text("between"), 30),
        (STATE, _stamped(0), 50),  # unset header stamp: the clock's time
        (STATE, _stamped(9, 5), 51),  # a header stamp is its own time
        (CLOCK, _stamped(1), 20),
        (CLOCK, _stamped(2), 40),
    ]
    out = stamper.stamp(batch)
    assert [(t, i) for t, i, _ in out] == [
        (0, TEXT),  # before any clock
        (1_000_000_000, CLOCK),
        (1_000_000_000, TEXT),
        (2_000_000_000, CLOCK),
        (2_000_000_000, STATE),
        (9_000_000_005, STATE),
    ]
    # A later batch remembers the clocks of earlier ones, even out of source order.
    later = stamper.stamp([(TEXT, _text("late"), 35), (TEXT, _text("now"), 60)])
    assert [t for t, _, _ in later] == [1_000_000_000, 2_000_000_000]
    stamper.stamp([(CLOCK, _stamped(3), 45)])  # a second clock publisher, between the others
    assert stamper.stamp([(TEXT, _text("x"), 46)])[0][0] == 3_000_000_000


def _spec(path: Path, flush_period_s: float = 0.0) -> WriterSpec:
    return WriterSpec(str(path), {"seed": "4"}, 4096, flush_period_s, TOPICS)


def test_batches_make_a_finished_bag(tmp_path: Path) -> None:
    path = tmp_path / "w.mcap"
    writer = WriterProcess(_spec(path, flush_period_s=0.1))
    writer.send([(CLOCK, _stamped(1), 1), (TEXT, _text("a"), 2)])
    writer.send([(TEXT, _text("b"), 3)])
    writer.close()
    writer.close()  # idempotent
    assert writer.message_counts == {"/clock": 1, "/text": 2, "/js": 0}
    assert topic_counts(path) == {"/clock": 1, "/text": 2, "/js": 0}
    assert read_metadata(path) == {"seed": "4"}
    texts = [(m.log_time_ns, m.msg.data) for m in read_messages(path) if m.topic == "/text"]
    assert texts == [(1_000_000_000, "a"), (1_000_000_000, "b")]
    with pytest.raises(BagError, match="closed"):
        writer.send([])


def test_a_bag_that_cannot_be_created_is_reported(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="cannot create bag"):
        WriterProcess(_spec(tmp_path / "missing" / "w.mcap"))


def test_a_dead_writer_is_a_clear_error(tmp_path: Path) -> None:
    writer = WriterProcess(_spec(tmp_path / "w.mcap"))
    writer._proc.kill()  # as if killed from outside
    writer._proc.wait()
    with pytest.raises(BagError, match="stopped"):
        for _ in range(100):  # the pipe takes a first write or two before it breaks
            writer.send([(TEXT, _text("x" * 1000), 1)])


def test_a_writer_killed_from_outside_says_so(tmp_path: Path) -> None:
    """SIGKILL of the writer: the error names the signal and that the bag has no footer."""
    writer = WriterProcess(_spec(tmp_path / "w.mcap"))
    os.kill(writer.pid, signal.SIGKILL)
    writer._proc.wait()
    with pytest.raises(BagError) as info:
        for _ in range(100):  # the pipe takes a first write or two before it breaks
            writer.send([(TEXT, _text("x" * 1000), 1)])
    assert "killed by SIGKILL" in str(info.value) and "no footer" in str(info.value)


def test_sigterm_of_the_writer_finishes_the_bag_and_the_recorder_hears_why(tmp_path: Path) -> None:
    path = tmp_path / "w.mcap"
    writer = WriterProcess(_spec(path))
    writer.send([(TEXT, _text("a"), 1)])
    os.kill(writer.pid, signal.SIGTERM)
    writer._proc.wait()
    assert writer._proc.returncode == 0
    with pytest.raises(BagError) as info:
        for _ in range(100):
            writer.send([(TEXT, _text("x" * 1000), 1)])
    assert "stopped on SIGTERM; it finished the bag" in str(info.value)
    assert is_complete(path)
    assert [m.msg.data for m in read_messages(path)] in ([], ["a"])  # what it had read
    # Closed after such a stop, without a send in between: the same error, not a success.
    other = WriterProcess(_spec(tmp_path / "other.mcap"))
    os.kill(other.pid, signal.SIGTERM)
    other._proc.wait()
    with pytest.raises(BagError, match="stopped on SIGTERM; it finished the bag"):
        other.close()


# A recorder that starts a writer, hands it a batch and dies by SIGKILL, never closing it.
_DYING_RECORDER = """
import os, signal, sys
from exo_bag.writer_process import TopicSpec, WriterProcess, WriterSpec
topics = (TopicSpec("/text", "std_msgs/msg/String", False, False),)
writer = WriterProcess(WriterSpec(sys.argv[1], {"seed": "4"}, 4096, 0.0, topics))
raw = "a".encode() + b"\\0"
writer.send([(0, b"\\0\\1\\0\\0" + len(raw).to_bytes(4, "little") + raw, 1)] * 3)
os.kill(os.getpid(), signal.SIGKILL)
"""


def test_a_writer_whose_recorder_died_finishes_the_bag_in_one_line(tmp_path: Path) -> None:
    """No BrokenPipeError traceback: the writer's reply finds no reader, and it says so."""
    path = tmp_path / "orphan.mcap"
    # run() reads the pipes to their end: the writer, which inherited stderr, has exited too.
    done = subprocess.run(
        [sys.executable, "-c", _DYING_RECORDER, str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == -signal.SIGKILL
    assert done.stderr.splitlines() == [
        f"exo_bag writer: the recorder stopped without closing the bag; {path} finished, 3 messages"
    ]
    assert is_complete(path)
    assert topic_counts(path) == {"/text": 3}


def test_a_message_that_does_not_decode_is_kept_out_and_counted(tmp_path: Path) -> None:
    """Through the layout walk (``exo_bag.cdr_check``) and, where it is not sure, rclpy."""
    from rclpy.serialization import serialize_message
    from visualization_msgs.msg import Marker, MarkerArray

    topics = (*TOPICS, TopicSpec("/skeleton", "visualization_msgs/msg/MarkerArray", False, False))
    good = serialize_message(MarkerArray(markers=[Marker(ns="leg", id=i) for i in range(3)]))
    path = tmp_path / "u.mcap"
    writer = WriterProcess(WriterSpec(str(path), {}, 4096, 0.0, topics))
    writer.send([(CLOCK, _stamped(1), 1), (3, good, 2), (3, good[:-9], 3), (TEXT, b"\x00\x01", 4)])
    writer.close()
    assert writer.undecodable_counts == {"/skeleton": 1, "/text": 1}
    assert topic_counts(path)["/skeleton"] == 1
    [kept] = [m for m in read_messages(path) if m.topic == "/skeleton"]
    assert [m.id for m in kept.msg.markers] == [0, 1, 2]
