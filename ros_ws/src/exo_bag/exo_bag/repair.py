"""Rewrite a cut-off or damaged bag as a finished one (``exo bag repair IN [OUT]``).

A writer killed mid-recording (SIGKILL, a power cut, a full disk) leaves a file without summary
or footer, often ending inside a record. The project's reader takes such a file front to back
up to its last complete, intact record (``exo_bag.reader.scan``); this rewrites that part with
the project's writer, in file order: the same schemas, channels with their metadata (the QoS
profiles rosbag2 replays with), metadata records, and every message (log and publish times,
sequence number, bytes); then the summary, index and footer a finished bag has, so that any
reader (rosbags, ``ros2 bag``, Foxglove) opens it. A metadata record of its own
(``REPAIR_METADATA``) says what was wrong with the source and where, so the repaired bag still
says it was cut (``is_complete`` is False for it, and ``exo score`` notes it).

The ``rosbag2`` and ``exostack_offered_qos`` records are not copied: the repaired bag gets
its own, of the messages it holds (a killed source had neither), keeping every publisher's
profile that a finished source's ``exostack_offered_qos`` named. Source and output may each
be one ``.mcap`` file or a rosbag2 folder (a path not ending in ``.mcap``,
``exo_bag.rosbag2.is_folder_bag``), so a folder is repaired into a folder.

The output's file is written beside its final place and moved there once finished (with a
folder's ``metadata.yaml`` after it), so an interrupted repair leaves no half-written bag; the
source is never written.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
from dataclasses import dataclass
from typing import Any

from mcap.records import Channel, Message, Metadata, Schema

from exo_bag import rosbag2
from exo_bag.reader import REPAIR_METADATA, scan
from exo_bag.writer import MESSAGE_ENCODING, OFFERED_METADATA, SCHEMA_ENCODING, BagWriter
from exo_core.errors import BagError, BagFileError

REPAIRED_SUFFIX = ".repaired.mcap"
"""What ``repaired_path`` puts in place of the source's ``.mcap``."""


@dataclass(frozen=True)
class RepairReport:
    """What ``repair_bag`` did.

    Attributes:
        source: The damaged bag.
        target: The finished bag written.
        size: The source's size, bytes.
        intact_bytes: The bytes of the source read intact (the rest was dropped).
        damage: What was wrong with the source and where (None: it was a finished bag).
        counts: Messages kept per topic, in the source's channel order (empty topics too).
    """

    source: pathlib.Path
    target: pathlib.Path
    size: int
    intact_bytes: int
    damage: str | None
    counts: dict[str, int]

    def summary(self) -> str:
        """The report in one line: the damage, the messages kept per topic, the output."""
        total = sum(self.counts.values())
        topics = ", ".join(f"{topic}: {n}" for topic, n in self.counts.items())
        if self.damage is None:
            return (
                f"{self.source} was finished, no damage; kept all {total} messages ({topics}) "
                f"in {self.target}"
            )
        if self.intact_bytes == self.size:
            part = f"all {self.size} bytes"
        else:
            part = f"the first {self.intact_bytes} of {self.size} bytes"
        return (
            f"{self.source}: {self.damage}; kept {total} messages ({topics}), {part}, "
            f"in {self.target}"
        )


def repaired_path(source: pathlib.Path) -> pathlib.Path:
    """The default output: ``run.mcap`` gives ``run.repaired.mcap``; a folder, ``run.repaired``.

    A file not ending in ``.mcap`` (``run``) gives ``run.repaired.mcap`` too.
    """
    if source.is_dir():
        return source.with_name(source.name + ".repaired")
    stem = source.name[: -len(".mcap")] if source.name.endswith(".mcap") else source.name
    return source.with_name(stem + REPAIRED_SUFFIX)


def repair_bag(
    source: pathlib.Path | str, target: pathlib.Path | str | None = None
) -> RepairReport:
    """Rewrite ``source`` finished into ``target``, keeping every message up to its damage.

    A finished source is rewritten whole (a copy; no repair record is added).

    Args:
        source: The bag to repair (a ``.mcap`` file or a rosbag2 folder); it is only read.
        target: The finished bag to write (replaced if it exists): a rosbag2 folder unless it
            ends in ``.mcap``; default ``repaired_path(source)``.

    Returns:
        What was kept, and where the damage was.

    Raises:
        BagError: ``target`` is ``source``; the source is missing, not MCAP, not a ROS 2 bag,
            holds nothing to recover (not one complete chunk), or the target cannot be written.
    """
    src = pathlib.Path(source)
    dst = repaired_path(src) if target is None else pathlib.Path(target)
    if dst.resolve() == src.resolve() or (dst.exists() and src.exists() and dst.samefile(src)):
        raise BagError(f"the repaired bag must be another file than {src}")
    folder = rosbag2.is_folder_bag(dst)
    storage_name = rosbag2.storage_file(dst).name if folder else dst.name
    partial = dst.with_name(f".{dst.name}.partial")
    try:
        report, metadata = _rewrite(src, dst, partial, storage_name)
        if folder:
            os.replace(partial, rosbag2.prepare_folder(dst))
            rosbag2.write_metadata_file(dst, metadata)
        else:
            os.replace(partial, dst)
    except OSError as exc:
        _remove(partial)
        raise BagFileError(f"cannot write {dst}: {exc.strerror or exc}") from None
    except BaseException:  # a refusal, or an interrupted repair: no partial file is left
        _remove(partial)
        raise
    return report


def _rewrite(
    src: pathlib.Path, dst: pathlib.Path, partial: pathlib.Path, storage_name: str
) -> tuple[RepairReport, dict[str, Any]]:
    """Copy the intact part of ``src`` into ``partial``; the report names ``dst``.

    Returns the report and the ``BagMetadata`` of the ``rosbag2`` record written.
    """
    with (
        scan(src) as scanner,
        BagWriter(partial, None, storage_name=storage_name) as writer,
    ):
        topics: dict[int, str] = {}  # channel id -> topic
        counts: dict[str, int] = {}
        offered: dict[str, str] = {}
        for record in scanner.records():
            if isinstance(record, Message):
                topic = topics.get(record.channel_id)
                if topic is None:
                    raise BagError(f"bag {src} is damaged: a message has no channel")
                writer.write(
                    topic, record.data, record.log_time, record.publish_time, record.sequence
                )
                counts[topic] += 1
            elif isinstance(record, Channel):
                topics[record.id] = record.topic
                counts.setdefault(record.topic, 0)
                _copy_channel(writer, scanner.schemas, record, src)
            elif isinstance(record, Metadata):
                if record.name == OFFERED_METADATA:  # the output gets its own of these two
                    offered = dict(record.metadata)
                elif record.name != rosbag2.RECORD_NAME:
                    writer.add_metadata(record.name, record.metadata)
        if not scanner.complete and scanner.chunks == 0:
            raise BagError(
                f"bag {src} is truncated or damaged at byte {scanner.end_offset} and holds no "
                "complete chunk: nothing to repair"
            )
        _keep_final_offers(writer, offered)
        damage = scanner.damage
        if damage is not None:
            writer.add_metadata(
                REPAIR_METADATA,
                {
                    "source": str(src),
                    "source_bytes": str(scanner.size),
                    "intact_bytes": str(scanner.end_offset),
                    "damage": damage,
                },
            )
        report = RepairReport(src, dst, scanner.size, scanner.end_offset, damage, counts)
    return report, writer.bag_metadata()


def _keep_final_offers(writer: BagWriter, offered: dict[str, str]) -> None:
    """Carry a finished source's ``exostack_offered_qos`` over to the copy.

    Profiles that do not parse are left behind: the channel's own stand for that topic.
    """
    for topic, text in offered.items():
        if topic not in writer.topics:
            continue
        try:
            writer.offer(topic, rosbag2.parse_qos_profiles(text))
        except BagError:
            continue


def _copy_channel(
    writer: BagWriter, schemas: dict[int, Schema], channel: Channel, src: pathlib.Path
) -> None:
    """Register ``channel`` in ``writer`` with its schema, refusing what is not ROS 2 CDR."""
    schema = schemas.get(channel.schema_id)
    if schema is None:
        raise BagError(f"bag {src}: topic {channel.topic} has no schema")
    if schema.encoding != SCHEMA_ENCODING or channel.message_encoding != MESSAGE_ENCODING:
        raise BagError(
            f"bag {src}: topic {channel.topic} is {channel.message_encoding or 'unencoded'} "
            f"with a {schema.encoding or 'missing'} schema, not a ROS 2 {MESSAGE_ENCODING} "
            f"topic with a {SCHEMA_ENCODING} schema"
        )
    writer.add_channel(channel.topic, schema.name, schema.data, channel.metadata)


def _remove(path: pathlib.Path) -> None:
    with contextlib.suppress(FileNotFoundError):
        path.unlink()
