"""rosbag2's own records, as ``ros2 bag record -s mcap`` writes them in Jazzy (metadata version 9).

What rosbag2 keeps beside the messages, so that its tools and rosbags take an exostack bag for
one of their own:

- each channel's ``offered_qos_profiles``: a YAML sequence with one entry per publisher, the QoS
  it offered (``OfferedQos``, ``qos_profiles_yaml``), and its ``topic_type_hash``, the type's
  ``RIHS01_<64 hex>`` description hash (``exo_bag.msgdefs.type_description_hash``);
- a metadata record named ``rosbag2`` whose one key, ``serialized_metadata``, holds the bag's
  ``BagMetadata`` in YAML (``bag_metadata``, ``serialized_metadata``). rosbag2 writes one when it
  opens the file and another when it closes it, and its reader keeps the last; the project's
  writer writes only the last one, when the counts and times are known. Its topics are
  described as their channels are (rosbag2 fills both from one ``TopicMetadata``, and rosbags
  relies on it);
- in the folder layout, ``DIR/metadata.yaml`` (the same ``BagMetadata`` under
  ``rosbag2_bagfile_information``) beside the one storage file ``DIR/DIR_0.mcap``.

The format facts are read from rosbag2's sources (jazzy branch): ``rosbag2_storage_mcap``'s
``mcap_storage.cpp`` (``create_topic``, ``update_metadata``), ``rosbag2_storage``'s ``yaml.hpp``,
``qos.cpp`` and ``metadata_io.cpp`` (the YAML of each value), ``rosbag2_cpp``'s
``sequential_writer.cpp`` (which values: start and duration from the messages' times, file
names). The QoS policy names are rmw's (``rmw/qos_string_conversions.c``) plus rosbag2's
``unknown``. Nothing here imports rclpy: the recorder turns its endpoint infos into plain
``OfferedQos`` values.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final

import yaml

from exo_core.errors import BagError, BagFileError

VERSION: Final = 9
"""``BagMetadata.version`` of rosbag2 in Jazzy."""
STORAGE_IDENTIFIER: Final = "mcap"
ROS_DISTRO: Final = "jazzy"
"""The distribution whose formats these records follow (rosbag2 takes ``$ROS_DISTRO``)."""
RECORD_NAME: Final = "rosbag2"
"""Name of the MCAP metadata record holding the ``BagMetadata``."""
RECORD_KEY: Final = "serialized_metadata"
QOS_KEY: Final = "offered_qos_profiles"
"""Channel metadata key of the offered QoS profiles."""
TYPE_HASH_KEY: Final = "topic_type_hash"
"""Channel metadata key of the type description hash."""
METADATA_FILE: Final = "metadata.yaml"
"""The folder layout's metadata file."""
FILE_SUFFIX: Final = ".mcap"

INFINITE_NS: Final = 2**63 - 1
"""An unset (infinite) QoS duration, ns: ``RMW_DURATION_INFINITE`` is {9223372036, 854775807}."""
UNSET_TIME_NS: Final = 2**63 - 1
"""rosbag2's ``starting_time`` of a bag without messages (``nanoseconds::max()``)."""

# The policy names, indexed by rmw's enum values (metadata version 8 stored the numbers).
HISTORY: Final = ("system_default", "keep_last", "keep_all", "unknown")
RELIABILITY: Final = ("system_default", "reliable", "best_effort", "unknown", "best_available")
DURABILITY: Final = ("system_default", "transient_local", "volatile", "unknown", "best_available")
LIVELINESS: Final = (
    "system_default",
    "automatic",
    "",  # 2: manual_by_node, removed from rmw
    "manual_by_topic",
    "unknown",
    "best_available",
)
_NS_PER_S: Final = 1_000_000_000


@dataclass(frozen=True)
class OfferedQos:
    """The QoS profile one publisher offered, as the graph reports it (its endpoint info).

    DDS discovery does not carry a publisher's history or depth, so the profiles the graph
    reports, and rosbag2 records, have ``history: unknown`` and ``depth: 0``.

    Attributes:
        history, reliability, durability, liveliness: Policy names (``HISTORY``, ...).
        depth: History depth.
        deadline_ns, lifespan_ns, liveliness_lease_duration_ns: Durations, ns
            (``INFINITE_NS``: unset).
        avoid_ros_namespace_conventions: As the profile has it.

    Raises:
        BagError: A policy name or a value is not one rosbag2 stores.
    """

    history: str
    depth: int
    reliability: str
    durability: str
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        for name, value, names in (
            ("history", self.history, HISTORY),
            ("reliability", self.reliability, RELIABILITY),
            ("durability", self.durability, DURABILITY),
            ("liveliness", self.liveliness, LIVELINESS),
        ):
            if not value or value not in names:
                valid = ", ".join(n for n in names if n)
                raise BagError(f"QoS {name} {value!r} is not one of {valid}")
        for name, number in (
            ("depth", self.depth),
            ("deadline_ns", self.deadline_ns),
            ("lifespan_ns", self.lifespan_ns),
            ("liveliness_lease_duration_ns", self.liveliness_lease_duration_ns),
        ):
            if isinstance(number, bool) or not isinstance(number, int) or number < 0:
                raise BagError(f"QoS {name} must be an integer >= 0, got {number!r}")

    def to_mapping(self) -> dict[str, object]:
        """The profile as rosbag2's YAML holds it (``convert<rclcpp::QoS>::encode``, version 9)."""
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": _duration(self.deadline_ns),
            "lifespan": _duration(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": _duration(self.liveliness_lease_duration_ns),
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }

    @staticmethod
    def from_mapping(entry: object) -> OfferedQos:
        """Read one profile of rosbag2's YAML (policy names, or version 8's numbers).

        Raises:
            BagError: The entry is not such a profile.
        """
        if not isinstance(entry, Mapping):
            raise BagError(f"a QoS profile must be a mapping, got {entry!r}")
        try:
            return OfferedQos(
                history=_policy(entry["history"], HISTORY),
                depth=int(entry["depth"]),
                reliability=_policy(entry["reliability"], RELIABILITY),
                durability=_policy(entry["durability"], DURABILITY),
                deadline_ns=_nanoseconds(entry["deadline"]),
                lifespan_ns=_nanoseconds(entry["lifespan"]),
                liveliness=_policy(entry["liveliness"], LIVELINESS),
                liveliness_lease_duration_ns=_nanoseconds(entry["liveliness_lease_duration"]),
                avoid_ros_namespace_conventions=bool(entry["avoid_ros_namespace_conventions"]),
            )
        except KeyError as exc:
            raise BagError(f"a QoS profile has no {exc.args[0]!r}") from None
        except (TypeError, ValueError) as exc:
            raise BagError(f"a QoS profile has a bad value: {exc}") from None


def _duration(ns: int) -> dict[str, int]:
    """An ``rmw_time_t`` ({sec, nsec}); infinite is rmw's {9223372036, 854775807}."""
    sec, nsec = divmod(min(ns, INFINITE_NS), _NS_PER_S)
    return {"sec": sec, "nsec": nsec}


def _nanoseconds(value: object) -> int:
    if not isinstance(value, Mapping):
        raise BagError(f"a QoS duration must be a mapping of sec and nsec, got {value!r}")
    total = int(value["sec"]) * _NS_PER_S + int(value["nsec"])
    return min(total, INFINITE_NS)  # older RMWs' infinities were larger


def _policy(value: object, names: tuple[str, ...]) -> str:
    if isinstance(value, bool):
        raise BagError(f"a QoS policy must be a name, got {value!r}")
    if isinstance(value, int):
        if 0 <= value < len(names) and names[value]:
            return names[value]
        raise BagError(f"QoS policy number {value} is not one of rmw's")
    return str(value)


def _dump(data: object) -> str:
    """Block-style YAML, keys in the order given, without a trailing newline (as yaml-cpp)."""
    text: str = yaml.safe_dump(
        data, sort_keys=False, default_flow_style=False, allow_unicode=True, width=1_000_000
    )
    return text.removesuffix("\n...\n").rstrip("\n")


def qos_profiles_yaml(profiles: Sequence[OfferedQos]) -> str:
    """A channel's ``offered_qos_profiles``: one entry per publisher, ``[]`` for none."""
    return _dump([p.to_mapping() for p in profiles])


def parse_qos_profiles(text: str) -> tuple[OfferedQos, ...]:
    """Read a channel's ``offered_qos_profiles`` (empty text: none).

    Raises:
        BagError: The text is not such a list.
    """
    if not text.strip():
        return ()
    try:
        entries = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise BagError(f"offered_qos_profiles is not YAML: {_first_line(exc)}") from None
    if not isinstance(entries, list):
        raise BagError("offered_qos_profiles is not a list of QoS profiles")
    return tuple(OfferedQos.from_mapping(entry) for entry in entries)


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag, as its ``topics_with_message_count`` entry describes it.

    Attributes:
        name: The topic.
        type_name: ``pkg/msg/Type``.
        offered_qos: Every publisher's offered profile known when the bag was finished.
        type_hash: ``RIHS01_...`` (empty: not known, as rosbag2 leaves it).
        message_count: Messages in the bag.
    """

    name: str
    type_name: str
    offered_qos: tuple[OfferedQos, ...]
    type_hash: str
    message_count: int


def bag_metadata(
    file_name: str,
    topics: Sequence[TopicInfo],
    first_ns: int | None,
    last_ns: int | None,
    custom_data: Mapping[str, str],
) -> dict[str, Any]:
    """The ``BagMetadata`` of a one-file bag, in rosbag2's key order (``yaml.hpp``).

    Args:
        file_name: The storage file's name, without folder (``run.mcap``, ``run_0.mcap``).
        topics: Every topic, in channel order.
        first_ns: The earliest message log time, ns (None: no message).
        last_ns: The latest one, ns.
        custom_data: rosbag2's user key/value pairs (the exostack record).

    Returns:
        A mapping to dump as YAML. ``starting_time`` and ``duration`` come from the messages'
        log times (rosbag2: their receive times), so an exostack bag starts at sim time 0; a
        bag without messages has rosbag2's unset start (``UNSET_TIME_NS``) and duration 0.
    """
    count = sum(t.message_count for t in topics)
    start = UNSET_TIME_NS if first_ns is None else first_ns
    duration = 0 if first_ns is None or last_ns is None else last_ns - first_ns
    return {
        "version": VERSION,
        "storage_identifier": STORAGE_IDENTIFIER,
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type_name,
                    "serialization_format": "cdr",
                    QOS_KEY: [p.to_mapping() for p in t.offered_qos],
                    "type_description_hash": t.type_hash,
                },
                "message_count": t.message_count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [
            {
                "path": file_name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        # yaml-cpp writes an empty map as null (~); rosbag2 and rosbags read both.
        "custom_data": dict(custom_data) or None,
        "ros_distro": ROS_DISTRO,
    }


def serialized_metadata(metadata: Mapping[str, Any]) -> str:
    """The ``rosbag2`` record's ``serialized_metadata``: the ``BagMetadata`` itself."""
    return _dump(dict(metadata))


def metadata_file_text(metadata: Mapping[str, Any]) -> str:
    """The text of ``metadata.yaml``: the ``BagMetadata`` under ``rosbag2_bagfile_information``."""
    return _dump({"rosbag2_bagfile_information": dict(metadata)}) + "\n"


def parse_metadata(text: str, where: str) -> dict[str, Any]:
    """Read a ``BagMetadata`` (the record's text, or ``metadata.yaml``'s without its root key).

    Raises:
        BagError: The text is not a rosbag2 ``BagMetadata``; ``where`` names it.
    """
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise BagError(f"{where} is not YAML: {_first_line(exc)}") from None
    if isinstance(data, Mapping) and "rosbag2_bagfile_information" in data:
        data = data["rosbag2_bagfile_information"]
    if not isinstance(data, Mapping) or not isinstance(data.get("version"), int):
        raise BagError(f"{where} is not rosbag2 bag metadata (no version)")
    return dict(data)


def offered_qos_by_topic(
    metadata: Mapping[str, Any], where: str
) -> dict[str, tuple[OfferedQos, ...]]:
    """Each topic's ``offered_qos_profiles`` of a parsed ``BagMetadata`` (version 9's lists).

    Raises:
        BagError: The topics are not rosbag2's ``topics_with_message_count``.
    """
    out: dict[str, tuple[OfferedQos, ...]] = {}
    topics = metadata.get("topics_with_message_count") or []
    if not isinstance(topics, list):
        raise BagError(f"{where}: topics_with_message_count is not a list")
    for entry in topics:
        try:
            topic = entry["topic_metadata"]
            name = str(topic["name"])
            profiles = topic.get(QOS_KEY) or []
        except (KeyError, TypeError):
            raise BagError(f"{where}: a topic entry has no topic_metadata name") from None
        if isinstance(profiles, str):  # version 8 and older: the YAML as a string
            out[name] = parse_qos_profiles(profiles)
        elif isinstance(profiles, list):
            out[name] = tuple(OfferedQos.from_mapping(p) for p in profiles)
        else:
            raise BagError(f"{where}: offered_qos_profiles of {name} is not a list")
    return out


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__


# -- the folder layout ---------------------------------------------------------------------


def is_folder_bag(path: pathlib.Path | str) -> bool:
    """Whether a bag path names the rosbag2 folder layout: any path not ending in ``.mcap``.

    ``run.mcap`` is one MCAP file; ``run`` (or ``run/``) is a folder ``run/`` holding
    ``metadata.yaml`` and ``run_0.mcap``, as ``ros2 bag record -s mcap -o run`` makes it.
    """
    return not str(path).rstrip("/").endswith(FILE_SUFFIX)


def storage_file(folder: pathlib.Path) -> pathlib.Path:
    """The storage file of a folder bag: ``DIR/DIR_0.mcap`` (rosbag2's ``format_storage_uri``)."""
    return folder / f"{folder.name}_0{FILE_SUFFIX}"


def prepare_folder(folder: pathlib.Path) -> pathlib.Path:
    """Create the folder of a bag (or clear the bag a previous recording left in it).

    The parent must exist, as for a one-file bag. An existing folder is taken only when it
    holds a bag alone (``metadata.yaml`` and ``DIR_0.mcap``); its ``metadata.yaml`` is removed
    at once, so a recording that is killed leaves no description of the previous one (rosbag2
    refuses any existing folder; the one-file layout replaces its file, and this does the same
    for a bag's own folder). Returns the storage file to write.

    Raises:
        BagError: The folder cannot be created, is a file, or holds anything else.
    """
    target = storage_file(folder)
    if folder.is_dir():
        others = sorted(
            p.name for p in folder.iterdir() if p.name not in (METADATA_FILE, target.name)
        )
        if others:
            shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
            raise BagError(
                f"cannot create bag {folder}: the folder holds other files ({shown}); a bag "
                "folder is replaced only when it holds a bag alone"
            )
        with contextlib.suppress(FileNotFoundError):
            (folder / METADATA_FILE).unlink()
        return target
    if folder.exists():
        raise BagError(
            f"cannot create bag {folder}: it is a file (a bag path without {FILE_SUFFIX} is a "
            "rosbag2 folder)"
        )
    try:
        folder.mkdir()
    except OSError as exc:
        raise BagFileError(f"cannot create bag {folder}: {exc.strerror or exc}") from None
    return target


def write_metadata_file(folder: pathlib.Path, metadata: Mapping[str, Any]) -> None:
    """Write ``folder/metadata.yaml`` whole or not at all (written beside it, then renamed).

    Raises:
        BagError: It cannot be written.
    """
    final = folder / METADATA_FILE
    partial = folder / f".{METADATA_FILE}.partial"
    try:
        with open(partial, "w", encoding="utf-8") as stream:
            stream.write(metadata_file_text(metadata))
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(partial, final)
    except OSError as exc:
        with contextlib.suppress(OSError):
            partial.unlink()
        raise BagFileError(f"cannot write {final}: {exc.strerror or exc}") from None


def find_storage_file(folder: pathlib.Path) -> pathlib.Path:
    """The MCAP file of a rosbag2 folder: the one ``metadata.yaml`` names, else its one ``.mcap``.

    A folder whose recording was killed has no ``metadata.yaml`` yet (rosbag2 writes it at the
    end, as this project's writer does); its ``.mcap`` is read all the same.

    Raises:
        BagError: The folder holds no bag, a bag of another storage, or one split into files.
    """
    meta = folder / METADATA_FILE
    if meta.is_file():
        try:
            text = meta.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise BagError(f"cannot read {meta}: {exc}") from None
        data = parse_metadata(text, str(meta))
        storage = data.get("storage_identifier")
        if storage != STORAGE_IDENTIFIER:
            raise BagError(f"bag {folder} is stored as {storage!r}; only mcap bags are read here")
        paths = data.get("relative_file_paths")
        if not isinstance(paths, list) or not paths:
            raise BagError(f"{meta} names no storage file (relative_file_paths)")
        if len(paths) > 1:
            raise BagError(
                f"bag {folder} is split into {len(paths)} files; only one-file bags are read here"
            )
        return folder / pathlib.PurePath(str(paths[0])).name
    files = sorted(folder.glob(f"*{FILE_SUFFIX}"))
    if len(files) == 1:
        return files[0]
    if not files:
        raise BagError(f"bag {folder} is a directory without a bag (no {METADATA_FILE}, no .mcap)")
    raise BagError(
        f"bag {folder} is a directory of {len(files)} .mcap files and no {METADATA_FILE}"
    )
