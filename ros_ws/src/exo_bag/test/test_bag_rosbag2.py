"""rosbag2's own records in exostack bags, without ROS: the ``rosbag2`` metadata record, each
channel's ``topic_type_hash`` and offered QoS, and the rosbag2 folder layout, each read back
by rosbags as well as by the project's reader."""

from __future__ import annotations

import re
import struct
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.interfaces import QosDurability, QosHistory, QosReliability
from rosbags.rosbag2 import Reader as Rosbag2Reader
from rosbags.typesys import Stores, get_typestore

from exo_bag import rosbag2
from exo_bag.msgdefs import type_description_hash
from exo_bag.reader import (
    is_complete,
    read_messages,
    read_metadata,
    read_offered_qos,
    read_rosbag2_metadata,
    topic_counts,
)
from exo_bag.repair import repair_bag, repaired_path
from exo_bag.rosbag2 import OfferedQos
from exo_bag.writer import BagWriter
from exo_bag.writer_process import TopicSpec, WriterProcess, WriterSpec
from exo_core.errors import BagError
from exo_core.joint_state_cdr import JointStateEncoder

STEP_NS = 1_000_000
LATCHED = OfferedQos("unknown", 0, "reliable", "transient_local")  # as the graph reports one
FAST = OfferedQos("unknown", 0, "best_effort", "volatile", deadline_ns=2_500_000_000)
TOPICS = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/empty": "std_msgs/msg/String",
}
HASH_RE = re.compile(r"^RIHS01_[0-9a-f]{64}$")


def _clock(t_ns: int) -> bytes:
    return b"\x00\x01\x00\x00" + struct.pack("<iI", t_ns // 1_000_000_000, t_ns % 1_000_000_000)


def _one_line(exc: BaseException) -> str:
    text = str(exc)
    assert "\n" not in text and "Traceback" not in text
    return text


def _write(path: Path, storage_name: str | None = None) -> list[tuple[str, int, bytes]]:
    """A little bag: 20 clocks and states from 3 ms, one topic never written."""
    encoder = JointStateEncoder(["hip", "knee"])
    written = []
    with BagWriter(path, {"seed": "3"}, chunk_size=1024, storage_name=storage_name) as bag:
        bag.add_topic("/clock", TOPICS["/clock"], (LATCHED,))
        bag.add_topic("/joint_states", TOPICS["/joint_states"], (LATCHED, FAST))
        bag.add_topic("/empty", TOPICS["/empty"])
        for k in range(3, 23):
            t = k * STEP_NS
            for topic, data in (
                ("/clock", _clock(t)),
                ("/joint_states", encoder.encode(t, [0.01 * k, 0.0], [], [])),
            ):
                bag.write(topic, data, t)
                written.append((topic, t, data))
        bag.offer("/clock", (LATCHED, FAST))  # a publisher seen after the channel was written
    return written


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rosbag2") / "run.mcap"
    _write(path)
    return path


def test_the_rosbag2_record_is_rosbag2s_yaml_with_the_bags_counts_and_times(bag: Path) -> None:
    with bag.open("rb") as stream:
        reader = make_reader(stream)
        records = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        summary = reader.get_summary()
    assert summary is not None and summary.statistics is not None
    stats = summary.statistics
    [record] = records  # one, written when the bag was finished
    assert list(record.metadata) == ["serialized_metadata"]
    meta = yaml.safe_load(record.metadata["serialized_metadata"])
    assert list(meta) == [  # yaml.hpp's keys, in its order
        "version",
        "storage_identifier",
        "duration",
        "starting_time",
        "message_count",
        "topics_with_message_count",
        "compression_format",
        "compression_mode",
        "relative_file_paths",
        "files",
        "custom_data",
        "ros_distro",
    ]
    assert (meta["version"], meta["storage_identifier"], meta["ros_distro"]) == (9, "mcap", "jazzy")
    assert meta["message_count"] == stats.message_count == 40
    assert meta["starting_time"] == {"nanoseconds_since_epoch": stats.message_start_time}
    assert stats.message_start_time == 3 * STEP_NS
    duration = stats.message_end_time - stats.message_start_time
    assert meta["duration"] == {"nanoseconds": duration} == {"nanoseconds": 19 * STEP_NS}
    counts = {
        t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]
    }
    assert counts == topic_counts(bag) == {"/clock": 20, "/joint_states": 20, "/empty": 0}
    assert (meta["compression_format"], meta["compression_mode"]) == ("", "")
    assert meta["relative_file_paths"] == ["run.mcap"]
    assert meta["files"] == [
        {
            "path": "run.mcap",
            "starting_time": {"nanoseconds_since_epoch": 3 * STEP_NS},
            "duration": {"nanoseconds": 19 * STEP_NS},
            "message_count": 40,
        }
    ]
    assert meta["custom_data"] == read_metadata(bag) == {"seed": "3"}  # the exostack record
    assert read_rosbag2_metadata(bag) == meta


def test_each_channel_carries_its_types_hash_and_the_offers_known_when_written(bag: Path) -> None:
    with bag.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    channels = {c.topic: c.metadata for c in summary.channels.values()}
    for topic, type_name in TOPICS.items():
        digest = channels[topic]["topic_type_hash"]
        assert HASH_RE.match(digest) and digest == type_description_hash(type_name)
    # JointState's hash, as a Jazzy publisher of it announces it in the graph.
    assert channels["/joint_states"]["topic_type_hash"] == (
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
    )
    qos = {t: rosbag2.parse_qos_profiles(m["offered_qos_profiles"]) for t, m in channels.items()}
    assert qos == {"/clock": (LATCHED,), "/joint_states": (LATCHED, FAST), "/empty": ()}
    assert channels["/empty"]["offered_qos_profiles"] == "[]"  # yaml-cpp's empty sequence
    # The rosbag2 record describes each topic as its channel does (rosbag2 writes both from one
    # TopicMetadata, and rosbags' folder reader matches them on it) ...
    record = read_rosbag2_metadata(bag)
    assert rosbag2.offered_qos_by_topic(record, "record") == qos
    # ... and the final answer, with the clock's publisher seen after its channel was written,
    # is the bag's own record.
    assert read_offered_qos(bag) == {
        "/clock": (LATCHED, FAST),
        "/joint_states": (LATCHED, FAST),
        "/empty": (),
    }
    hashes = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["type_description_hash"]
        for t in record["topics_with_message_count"]
    }
    assert hashes == {t: channels[t]["topic_type_hash"] for t in TOPICS}


def test_offered_qos_is_rosbag2s_version_9_yaml_and_reads_version_8_too() -> None:
    text = rosbag2.qos_profiles_yaml([FAST])
    assert text == (
        "- history: unknown\n"
        "  depth: 0\n"
        "  reliability: best_effort\n"
        "  durability: volatile\n"
        "  deadline:\n"
        "    sec: 2\n"
        "    nsec: 500000000\n"
        "  lifespan:\n"
        "    sec: 9223372036\n"  # RMW_DURATION_INFINITE
        "    nsec: 854775807\n"
        "  liveliness: automatic\n"
        "  liveliness_lease_duration:\n"
        "    sec: 9223372036\n"
        "    nsec: 854775807\n"
        "  avoid_ros_namespace_conventions: false"
    )
    assert rosbag2.parse_qos_profiles(text) == (FAST,)
    old = text.replace("unknown", "3").replace("best_effort", "2").replace("volatile", "2")
    assert rosbag2.parse_qos_profiles(old.replace("automatic", "1")) == (FAST,)


@pytest.mark.parametrize(
    ("entry", "words"),
    [
        ({"history": "keep_most"}, "history 'keep_most'"),
        ({"depth": -1}, "depth"),
        ({"reliability": 9}, "number 9"),
        ({"deadline": "soon"}, "duration"),
        ({"durability": None}, "durability"),
    ],
)
def test_a_bad_qos_profile_is_one_line_naming_it(entry: dict[str, object], words: str) -> None:
    good = LATCHED.to_mapping()
    with pytest.raises(BagError) as info:
        OfferedQos.from_mapping({**good, **entry})
    assert words in _one_line(info.value)
    with pytest.raises(BagError, match="not YAML"):
        rosbag2.parse_qos_profiles("- [unclosed")


def test_a_bag_without_messages_has_rosbag2s_unset_start(tmp_path: Path) -> None:
    path = tmp_path / "empty.mcap"
    with BagWriter(path, None) as writer:
        writer.add_topic("/clock", TOPICS["/clock"])
    meta = read_rosbag2_metadata(path)
    assert meta["message_count"] == 0 and meta["duration"] == {"nanoseconds": 0}
    assert meta["starting_time"] == {"nanoseconds_since_epoch": 2**63 - 1}
    assert meta["custom_data"] is None  # yaml-cpp's empty map
    with Rosbag2Reader(path) as reader:
        assert reader.message_count == 0


@pytest.mark.parametrize("name", ["rosbag2", "exostack_offered_qos"])
def test_the_writer_refuses_to_copy_the_records_it_writes(tmp_path: Path, name: str) -> None:
    with BagWriter(tmp_path / "x.mcap", None) as writer, pytest.raises(BagError) as info:
        writer.add_metadata(name, {"serialized_metadata": "version: 9"})
    assert "written when it is finished" in _one_line(info.value)


def test_the_plain_mcap_opens_in_rosbags_reader_with_its_qos(bag: Path) -> None:
    """rosbags reads a bare .mcap through its MCAP storage: channels' QoS, not the record's."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with Rosbag2Reader(bag) as reader:
        assert reader.message_count == 40
        conns = {c.topic: c for c in reader.connections}
        assert (
            conns["/clock"].ext.offered_qos_profiles[0].durability == QosDurability.TRANSIENT_LOCAL
        )
        states = [
            typestore.deserialize_cdr(raw, c.msgtype)
            for c, _, raw in reader.messages()
            if c.topic == "/joint_states"
        ]
    assert [s.header.stamp.nanosec for s in states] == [k * STEP_NS for k in range(3, 23)]
    assert list(states[-1].name) == ["hip", "knee"]


def _folder_spec(folder: Path) -> WriterSpec:
    topics = tuple(
        TopicSpec(topic, type_name, type_name != "std_msgs/msg/String", topic == "/clock")
        for topic, type_name in TOPICS.items()
    )
    return WriterSpec(str(folder), {"seed": "5"}, 1024, 0.0, topics, folder=True)


def _record_folder(folder: Path) -> None:
    """The recorder's way: an offer before the first state, a second publisher after it."""
    encoder = JointStateEncoder(["hip"])
    writer = WriterProcess(_folder_spec(folder))
    writer.offer(1, (LATCHED,))
    writer.send([(0, _clock(k * STEP_NS), 10 * k) for k in range(5)])
    writer.send([(1, encoder.encode(k * STEP_NS, [0.1 * k], [], []), 10 * k + 1) for k in range(5)])
    writer.offer(1, (LATCHED, FAST))
    writer.close()


def test_the_folder_layout_is_ros2_bag_records_and_opens_in_rosbags(tmp_path: Path) -> None:
    folder = tmp_path / "walk"
    _record_folder(folder)
    assert sorted(p.name for p in folder.iterdir()) == ["metadata.yaml", "walk_0.mcap"]
    info = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info == read_rosbag2_metadata(folder)  # the same BagMetadata as the record
    assert info["relative_file_paths"] == ["walk_0.mcap"]
    assert info["custom_data"] == {"seed": "5"}
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with Rosbag2Reader(folder) as reader:  # rosbags' reader of rosbag2 folders (metadata.yaml)
        assert reader.message_count == 10
        assert reader.start_time == 0 and reader.duration == 4 * STEP_NS + 1
        conns = {c.topic: c for c in reader.connections}
        assert {t: c.msgcount for t, c in conns.items()} == {
            "/clock": 5,
            "/joint_states": 5,
            "/empty": 0,
        }
        assert {t: c.digest for t, c in conns.items()} == {
            t: type_description_hash(n) for t, n in TOPICS.items()
        }
        # metadata.yaml's offers are the channel's: the publisher known when it was written.
        offered = conns["/joint_states"].ext.offered_qos_profiles
        assert [(q.history, q.depth, q.reliability, q.durability) for q in offered] == [
            (QosHistory.UNKNOWN, 0, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL),
        ]
        decoded = [
            (c.topic, typestore.deserialize_cdr(raw, c.msgtype)) for c, _, raw in reader.messages()
        ]
    positions = [list(m.position) for t, m in decoded if t == "/joint_states"]
    assert positions == [[0.1 * k] for k in range(5)]
    clocks = [m.clock.nanosec for t, m in decoded if t == "/clock"]
    assert clocks == [k * STEP_NS for k in range(5)]
    # Every topic: metadata.yaml says what the channel says (else rosbags drops its messages).
    with (folder / "walk_0.mcap").open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    channels = {
        c.topic: rosbag2.parse_qos_profiles(c.metadata["offered_qos_profiles"])
        for c in summary.channels.values()
    }
    assert rosbag2.offered_qos_by_topic(info, "metadata.yaml") == channels
    assert channels["/joint_states"] == (LATCHED,)
    # The second publisher, seen after the first state was written, in the final answer.
    assert read_offered_qos(folder)["/joint_states"] == (LATCHED, FAST)
    # The project's readers take the folder as they take a file.
    assert topic_counts(folder) == {"/clock": 5, "/joint_states": 5, "/empty": 0}
    assert read_metadata(folder) == {"seed": "5"} and is_complete(folder)
    assert len(list(read_messages(folder, ["/joint_states"]))) == 5


def test_a_folder_is_replaced_only_when_it_holds_a_bag_alone(tmp_path: Path) -> None:
    folder = tmp_path / "again"
    _record_folder(folder)
    _record_folder(folder)  # a bag's own folder: replaced
    assert topic_counts(folder)["/clock"] == 5
    (folder / "notes.txt").write_text("mine")
    with pytest.raises(BagError) as info:
        WriterProcess(_folder_spec(folder))
    assert "holds other files (notes.txt)" in _one_line(info.value)
    assert (folder / "metadata.yaml").exists()  # nothing was touched
    (tmp_path / "plain").write_text("a file")
    with pytest.raises(BagError, match="it is a file"):
        WriterProcess(_folder_spec(tmp_path / "plain"))
    with pytest.raises(BagError, match="cannot create bag"):
        WriterProcess(_folder_spec(tmp_path / "missing" / "bag"))


def test_a_killed_folder_recording_is_read_and_repaired_into_a_folder(tmp_path: Path) -> None:
    """What a SIGKILL of the writer leaves: the .mcap without footer, and no metadata.yaml."""
    whole = tmp_path / "whole.mcap"
    written = _write(whole)
    folder = tmp_path / "cut"
    folder.mkdir()
    with whole.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    # Killed before its end: without the records written at close, and what follows them.
    closing = min(m.offset for m in summary.metadata_indexes if m.name != "exostack")
    (folder / "cut_0.mcap").write_bytes(whole.read_bytes()[:closing])
    kept = list(read_messages(folder))
    assert 0 < len(kept) < len(written) and not is_complete(folder)
    with pytest.raises(BagError, match="no 'rosbag2' metadata record"):
        read_rosbag2_metadata(folder)  # written when the bag is finished, never here
    report = repair_bag(folder)
    target = repaired_path(folder)
    assert target == tmp_path / "cut.repaired" and report.target == target
    assert sorted(p.name for p in target.iterdir()) == ["cut.repaired_0.mcap", "metadata.yaml"]
    meta = read_rosbag2_metadata(target)
    assert meta["message_count"] == len(kept) == sum(report.counts.values())
    with Rosbag2Reader(target) as reader:
        assert reader.message_count == len(kept)
    # A folder repaired into a file, by its name.
    assert repair_bag(folder, tmp_path / "fixed.mcap").counts == report.counts
    assert read_rosbag2_metadata(tmp_path / "fixed.mcap")["relative_file_paths"] == ["fixed.mcap"]


def test_a_repaired_copy_keeps_the_final_offers(bag: Path, tmp_path: Path) -> None:
    copy = tmp_path / "copy.mcap"
    repair_bag(bag, copy)
    assert read_offered_qos(copy) == read_offered_qos(bag)
    assert read_offered_qos(copy)["/clock"] == (LATCHED, FAST)


@pytest.mark.parametrize(
    ("setup", "words"),
    [
        ("empty", "a directory without a bag"),
        ("two", "a directory of 2 .mcap files"),
        ("garbage", "metadata.yaml is not YAML"),
        ("not_metadata", "is not rosbag2 bag metadata"),
        ("sqlite", "stored as 'sqlite3'"),
        ("split", "split into 2 files"),
    ],
)
def test_a_folder_that_is_not_a_readable_bag_is_one_line(
    tmp_path: Path, setup: str, words: str
) -> None:
    folder = tmp_path / "odd"
    folder.mkdir()
    meta = folder / "metadata.yaml"
    base = {"version": 9, "storage_identifier": "mcap", "relative_file_paths": ["odd_0.mcap"]}
    if setup == "two":
        (folder / "a.mcap").write_bytes(b"")
        (folder / "b.mcap").write_bytes(b"")
    elif setup == "garbage":
        meta.write_text("rosbag2_bagfile_information: [unclosed\n")
    elif setup == "not_metadata":
        meta.write_text("- just\n- a list\n")
    elif setup == "sqlite":
        meta.write_text(yaml.safe_dump({**base, "storage_identifier": "sqlite3"}))
    elif setup == "split":
        meta.write_text(yaml.safe_dump({**base, "relative_file_paths": ["a.mcap", "b.mcap"]}))
    for reader in (read_messages, topic_counts, read_metadata, is_complete):
        with pytest.raises(BagError) as info:
            result = reader(folder)
            list(result) if not isinstance(result, bool) else None
        assert words in _one_line(info.value)
