"""Damaged bags: one-line BagErrors, and cut-off files still yield their complete chunks."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "61")

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from exo_bag.reader import read_messages, read_metadata, topic_counts
from exo_bag.writer import BagWriter
from exo_core.errors import BagError

N_MESSAGES = 300
STEP_NS = 1_000_000


def _one_line(exc: BaseException) -> str:
    text = str(exc)
    assert text
    assert "\n" not in text
    assert "Traceback" not in text
    return text


@pytest.fixture(scope="module")
def good_bag(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[bytes]]:
    """A finished bag with many small chunks; message k has log time k ms."""
    path = tmp_path_factory.mktemp("corrupt") / "good.mcap"
    payloads = []
    with BagWriter(path, {"run": "corrupt-test"}, chunk_size=2048) as bag:
        bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        for k in range(N_MESSAGES):
            msg = JointState(name=["hip", "knee"], position=[0.001 * k, 0.0])
            msg.header.stamp.nanosec = k * STEP_NS
            data = serialize_message(msg)
            payloads.append(data)
            bag.write("/joint_states", data, k * STEP_NS)
    return path, payloads


def _chunk_ends(path: Path) -> list[tuple[int, int]]:
    """(end offset, last log time) of each chunk, from the intact file's index."""
    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    return sorted(
        (ci.chunk_start_offset + ci.chunk_length, ci.message_end_time)
        for ci in summary.chunk_indexes
    )


def _cut(source: Path, target: Path, size: int) -> Path:
    target.write_bytes(source.read_bytes()[:size])
    return target


@pytest.mark.parametrize("reader", [read_messages, topic_counts, read_metadata])
def test_missing_file(tmp_path: Path, reader: object) -> None:
    with pytest.raises(BagError) as info:
        result = reader(tmp_path / "nope.mcap")  # type: ignore[operator]
        list(result)
    assert "does not exist" in _one_line(info.value)


def test_directory(tmp_path: Path) -> None:
    with pytest.raises(BagError) as info:
        list(read_messages(tmp_path))
    assert "directory" in _one_line(info.value)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_bytes(tmp_path: Path, seed: int) -> None:
    path = tmp_path / "random.mcap"
    path.write_bytes(np.random.default_rng(seed).bytes(5000))
    for reader in (read_messages, topic_counts, read_metadata):
        with pytest.raises(BagError) as info:
            list(reader(path))
        assert "not an MCAP file" in _one_line(info.value)


def test_empty_file(tmp_path: Path) -> None:
    path = tmp_path / "empty.mcap"
    path.write_bytes(b"")
    with pytest.raises(BagError) as info:
        list(read_messages(path))
    assert "not an MCAP file" in _one_line(info.value)


def test_random_bytes_after_magic(tmp_path: Path) -> None:
    path = tmp_path / "magic_then_noise.mcap"
    path.write_bytes(b"\x89MCAP0\r\n" + np.random.default_rng(3).bytes(4000))
    with pytest.raises(BagError) as info:
        list(read_messages(path))
    assert "no complete chunk" in _one_line(info.value)


def test_truncated_at_many_offsets_yields_complete_chunks(
    good_bag: tuple[Path, list[bytes]], tmp_path: Path
) -> None:
    path, payloads = good_bag
    size = path.stat().st_size
    ends = _chunk_ends(path)
    first_end = ends[0][0]
    offsets = sorted(
        {9, 40, first_end - 1, first_end, first_end + 1, size // 3, size // 2, size - 1, size - 30}
        | {end for end, _ in ends[::7]}
        | {end - 5 for end, _ in ends[::5]}
    )
    for offset in offsets:
        cut = _cut(path, tmp_path / f"cut_{offset}.mcap", offset)
        complete = [last for end, last in ends if end <= offset]
        if not complete:
            with pytest.raises(BagError) as info:
                list(read_messages(cut))
            assert "no complete chunk" in _one_line(info.value)
            continue
        expected = complete[-1] // STEP_NS + 1
        messages = list(read_messages(cut))
        assert [m.data for m in messages] == payloads[:expected], offset
        assert [m.log_time_ns for m in messages] == [k * STEP_NS for k in range(expected)]
        assert topic_counts(cut) == {"/joint_states": expected}
        assert read_metadata(cut) == {"run": "corrupt-test"}
        assert messages[-1].msg.position[0] == pytest.approx(0.001 * (expected - 1))


def test_cut_only_in_the_summary_keeps_every_message(
    good_bag: tuple[Path, list[bytes]], tmp_path: Path
) -> None:
    path, payloads = good_bag
    last_chunk_end = _chunk_ends(path)[-1][0]
    cut = _cut(path, tmp_path / "no_summary.mcap", last_chunk_end + 40)
    assert [m.data for m in read_messages(cut)] == payloads


def test_metadata_survives_a_cut_before_any_chunk(
    good_bag: tuple[Path, list[bytes]], tmp_path: Path
) -> None:
    path, _ = good_bag
    cut = _cut(path, tmp_path / "head_only.mcap", _chunk_ends(path)[0][0] - 1)
    assert read_metadata(cut) == {"run": "corrupt-test"}
    with pytest.raises(BagError) as info:
        topic_counts(cut)
    assert "no complete chunk" in _one_line(info.value)


def test_damaged_chunk_in_finished_file(good_bag: tuple[Path, list[bytes]], tmp_path: Path) -> None:
    path, _ = good_bag
    data = bytearray(path.read_bytes())
    end, _ = _chunk_ends(path)[3]
    data[end - 60] ^= 0xFF  # inside the fourth chunk's messages: its CRC no longer matches
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    with pytest.raises(BagError) as info:
        list(read_messages(damaged))
    assert "damaged" in _one_line(info.value)


def test_damaged_chunk_in_cut_file_stops_before_it(
    good_bag: tuple[Path, list[bytes]], tmp_path: Path
) -> None:
    path, payloads = good_bag
    ends = _chunk_ends(path)
    data = bytearray(path.read_bytes()[: ends[6][0]])
    data[ends[3][0] - 60] ^= 0xFF
    damaged = tmp_path / "damaged_cut.mcap"
    damaged.write_bytes(bytes(data))
    expected = ends[2][1] // STEP_NS + 1
    assert [m.data for m in read_messages(damaged)] == payloads[:expected]


def _foreign_bag(path: Path, schema_encoding: str, message_encoding: str) -> None:
    with path.open("wb") as stream:
        writer = Writer(stream, compression=CompressionType.NONE)
        writer.start(profile="", library="test")
        schema = writer.register_schema("Thing", schema_encoding, b"{}")
        channel = writer.register_channel("/thing", message_encoding, schema)
        writer.add_message(channel, log_time=1, data=b"{}", publish_time=1)
        writer.finish()


@pytest.mark.parametrize(
    ("schema_encoding", "message_encoding", "complaint"),
    [("jsonschema", "json", "not ros2msg"), ("ros2msg", "json", "not cdr")],
)
def test_not_a_ros2_bag(
    tmp_path: Path, schema_encoding: str, message_encoding: str, complaint: str
) -> None:
    path = tmp_path / "foreign.mcap"
    _foreign_bag(path, schema_encoding, message_encoding)
    with pytest.raises(BagError) as info:
        list(read_messages(path))
    assert complaint in _one_line(info.value)
    with pytest.raises(BagError) as info:
        read_metadata(path)
    assert "no 'exostack' metadata" in _one_line(info.value)


def test_undecodable_message_is_a_bag_error(tmp_path: Path) -> None:
    path = tmp_path / "garbage_payload.mcap"
    with BagWriter(path, {}) as bag:
        bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        bag.write("/joint_states", b"\x00\x01\x00\x00\xff", 0)
    (message,) = read_messages(path)
    with pytest.raises(BagError) as info:
        _ = message.msg
    assert "cannot decode" in _one_line(info.value)
