"""``exo_bag.repair``: a cut, footerless or damaged bag rewritten finished, without ROS.

Each repaired bag is checked against what the project's reader recovers from the damaged one
(every message, its times, sequence and bytes), against the source's schemas, channels and
metadata, and by rosbags, a reader of its own.
"""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "61")

import pytest
from mcap.reader import make_reader
from mcap.records import Channel, Message
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from std_msgs.msg import String

from exo_bag import repair, rosbag2
from exo_bag.reader import (
    REPAIR_METADATA,
    is_complete,
    read_messages,
    read_rosbag2_metadata,
    scan,
    topic_counts,
)
from exo_bag.repair import RepairReport, repair_bag, repaired_path
from exo_bag.rosbag2 import OfferedQos
from exo_bag.writer import OFFERED_METADATA, BagWriter
from exo_core.errors import BagError
from exo_core.joint_state_cdr import JointStateEncoder

N_STATES = 300
STEP_NS = 1_000_000
BEST_EFFORT = (OfferedQos("keep_last", 7, "best_effort", "volatile"),)


@pytest.fixture(scope="module")
def good_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished bag of small chunks: states every 1 ms, a text every 10th, an empty topic."""
    path = tmp_path_factory.mktemp("repair") / "good.mcap"
    # The project's encoder: rclpy's serialize_message leaves stray bytes after a JointState,
    # which rosbags refuses ("CDR message size mismatch").
    encoder = JointStateEncoder(["hip", "knee"])
    with BagWriter(path, {"run": "repair-test"}, chunk_size=2048) as bag:
        bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        bag.add_topic("/text", "std_msgs/msg/String", BEST_EFFORT)
        bag.add_topic("/empty", "std_msgs/msg/String")
        bag.add_metadata("other", {"kept": "too"})
        for k in range(N_STATES):
            state = encoder.encode(k * STEP_NS, [0.001 * k, 0.0], [], [])
            bag.write("/joint_states", state, k * STEP_NS, k * STEP_NS + 5)
            if k % 10 == 0:
                bag.write("/text", serialize_message(String(data=f"t{k}")), k * STEP_NS)
    return path


def _chunks(path: Path) -> list[tuple[int, int]]:
    """(start, end) offsets of each chunk, from the intact file's index."""
    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    return sorted(
        (ci.chunk_start_offset, ci.chunk_start_offset + ci.chunk_length)
        for ci in summary.chunk_indexes
    )


def _chunk_ends(path: Path) -> list[int]:
    return [end for _, end in _chunks(path)]


def _cut(source: Path, target: Path, size: int) -> Path:
    target.write_bytes(source.read_bytes()[:size])
    return target


def _records(
    path: Path,
) -> tuple[list[tuple[object, ...]], dict[str, tuple[object, ...]], list[tuple[str, object]]]:
    """Messages (topic, log, publish, sequence, bytes), channels by topic, metadata records."""
    with scan(path) as scanner:
        topics: dict[int, str] = {}
        messages: list[tuple[object, ...]] = []
        for record in scanner.records():
            if isinstance(record, Channel):
                topics[record.id] = record.topic
            elif isinstance(record, Message):
                messages.append(
                    (
                        topics[record.channel_id],
                        record.log_time,
                        record.publish_time,
                        record.sequence,
                        record.data,
                    )
                )
        channels = {
            c.topic: (
                scanner.schemas[c.schema_id].name,
                scanner.schemas[c.schema_id].data,
                c.message_encoding,
                dict(c.metadata),
            )
            for c in scanner.channels.values()
        }
        metadata = [(m.name, dict(m.metadata)) for m in scanner.metadata]
    return messages, channels, metadata


def _check_repaired(source: Path, repaired: Path, report: RepairReport) -> None:
    """The repaired bag is finished, holds what the reader recovers of the source, says it."""
    assert repaired.read_bytes().endswith(b"\x89MCAP0\r\n")  # summary and footer
    messages, channels, metadata = _records(source)
    got_messages, got_channels, got_metadata = _records(repaired)
    assert got_messages == messages
    assert got_channels == channels
    repair_records = [values for name, values in got_metadata if name == REPAIR_METADATA]
    own = (REPAIR_METADATA, rosbag2.RECORD_NAME, OFFERED_METADATA)  # the output's own records
    assert [m for m in got_metadata if m[0] not in own] == [m for m in metadata if m[0] not in own]
    assert topic_counts(repaired) == report.counts
    # One rosbag2 record, of the repaired bag's own messages.
    assert [name for name, _ in got_metadata].count(rosbag2.RECORD_NAME) == 1
    record = read_rosbag2_metadata(repaired)
    counts = {
        t["topic_metadata"]["name"]: t["message_count"] for t in record["topics_with_message_count"]
    }
    assert counts == report.counts
    assert record["message_count"] == sum(report.counts.values())
    assert record["relative_file_paths"] == [repaired.name]
    assert record["custom_data"] == {"run": "repair-test"}
    with AnyReader([repaired]) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
        assert {c.topic: c.msgcount for c in reader.connections} == report.counts
    if report.damage is None:
        assert repair_records == [] and is_complete(repaired)
    else:
        assert repair_records == [
            {
                "source": str(source),
                "source_bytes": str(report.size),
                "intact_bytes": str(report.intact_bytes),
                "damage": report.damage,
            }
        ]
        assert not is_complete(repaired)  # it was cut: its readers are told so


def test_a_cut_bag_is_rewritten_finished_with_every_complete_message(
    good_bag: Path, tmp_path: Path
) -> None:
    size = good_bag.stat().st_size
    ends = _chunk_ends(good_bag)
    offsets = sorted({ends[0] + 1, ends[3] - 7, size // 3, size // 2, ends[-1] + 40, size - 1})
    assert any(start < ends[3] - 7 < end for start, end in _chunks(good_bag))
    for offset in offsets:
        cut = _cut(good_bag, tmp_path / f"cut_{offset}.mcap", offset)
        report = repair_bag(cut)
        repaired = tmp_path / f"cut_{offset}.repaired.mcap"
        assert report.target == repaired
        assert report.counts == topic_counts(cut)  # what the reader recovers, all of it
        # Intact: the last complete chunk, and the records after it up to the one cut.
        assert max(end for end in ends if end <= offset) <= report.intact_bytes < offset
        inside = [start for start, end in _chunks(good_bag) if start < offset < end]
        if inside:  # cut inside a chunk: everything before that chunk is kept
            assert report.intact_bytes == inside[0]
        assert (
            report.damage
            == f"cut at byte {offset}, inside the record at byte {report.intact_bytes}"
        )
        assert report.size == offset
        _check_repaired(cut, repaired, report)
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_a_footerless_bag_is_rewritten_whole(good_bag: Path, tmp_path: Path) -> None:
    """A writer killed between two chunks: nothing is cut, only the summary is missing."""
    end = _chunk_ends(good_bag)[5]
    cut = _cut(good_bag, tmp_path / "footerless.mcap", end)
    report = repair_bag(cut, tmp_path / "mended.mcap")
    assert report.damage == f"no footer: it ends between two records, at byte {end}"
    assert report.intact_bytes == report.size == end
    assert "all " in report.summary()
    _check_repaired(cut, tmp_path / "mended.mcap", report)


def test_a_damaged_chunk_ends_what_is_kept(good_bag: Path, tmp_path: Path) -> None:
    chunks = _chunks(good_bag)
    data = bytearray(good_bag.read_bytes()[: chunks[6][1]])
    data[chunks[3][1] - 60] ^= 0xFF  # inside the fourth chunk: its CRC no longer matches
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    report = repair_bag(damaged)
    start = chunks[3][0]  # the third chunk's message indexes are intact
    assert report.damage == f"damaged at byte {start}: the record there fails its check (CRC)"
    assert report.intact_bytes == start
    _check_repaired(damaged, repaired_path(damaged), report)


def test_a_finished_bag_is_copied_and_not_marked(good_bag: Path, tmp_path: Path) -> None:
    report = repair_bag(good_bag, tmp_path / "copy.mcap")
    assert report.damage is None
    assert report.counts == {"/joint_states": N_STATES, "/text": N_STATES // 10, "/empty": 0}
    assert report.summary() == (
        f"{good_bag} was finished, no damage; kept all {N_STATES + N_STATES // 10} messages "
        f"(/joint_states: {N_STATES}, /text: {N_STATES // 10}, /empty: 0) "
        f"in {tmp_path / 'copy.mcap'}"
    )
    _check_repaired(good_bag, tmp_path / "copy.mcap", report)
    assert [m.data for m in read_messages(tmp_path / "copy.mcap")] == [
        m.data for m in read_messages(good_bag)
    ]


def test_the_summary_line_names_the_damage_and_the_counts(good_bag: Path, tmp_path: Path) -> None:
    cut = _cut(good_bag, tmp_path / "c.mcap", good_bag.stat().st_size // 2)
    report = repair_bag(cut)
    line = report.summary()
    assert "\n" not in line
    assert line.startswith(f"{cut}: cut at byte {report.size}, inside the record at byte ")
    counts = report.counts
    assert (
        f"kept {sum(counts.values())} messages (/joint_states: {counts['/joint_states']}, "
        f"/text: {counts['/text']}, /empty: 0), the first {report.intact_bytes} of "
        f"{report.size} bytes, in {tmp_path / 'c.repaired.mcap'}"
    ) in line


def test_repaired_path() -> None:
    assert repaired_path(Path("/b/run.mcap")) == Path("/b/run.repaired.mcap")
    assert repaired_path(Path("run")) == Path("run.repaired.mcap")


@pytest.mark.parametrize("how", ["same", "junk", "headless", "missing"])
def test_refusals_are_one_line_and_leave_nothing(good_bag: Path, tmp_path: Path, how: str) -> None:
    source = tmp_path / "in.mcap"
    target = tmp_path / "out.mcap"
    if how == "same":
        source.write_bytes(good_bag.read_bytes())
        target = source
    elif how == "junk":
        source.write_bytes(b"not a bag at all" * 100)
    elif how == "headless":  # cut before the first chunk ends: nothing to recover
        _cut(good_bag, source, _chunk_ends(good_bag)[0] - 1)
    with pytest.raises(BagError) as info:
        repair_bag(source, target)
    text = str(info.value)
    assert text and "\n" not in text
    expected = {
        "same": "must be another file",
        "junk": "is not an MCAP file",
        "headless": "nothing to repair",
        "missing": "does not exist",
    }[how]
    assert expected in text
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == ([] if how == "missing" else ["in.mcap"])


def test_an_interrupted_repair_leaves_no_file(
    good_bag: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C in the middle: neither the output nor its partial file is left."""
    original = BagWriter.write
    written = [0]

    def interrupted(self: BagWriter, *args: object, **kwargs: object) -> None:
        written[0] += 1
        if written[0] == 100:
            raise KeyboardInterrupt
        original(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(repair.BagWriter, "write", interrupted)
    source = _cut(good_bag, tmp_path / "in.mcap", good_bag.stat().st_size // 2)
    with pytest.raises(KeyboardInterrupt):
        repair_bag(source)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.mcap"]
