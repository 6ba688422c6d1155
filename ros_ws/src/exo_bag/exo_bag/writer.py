"""Write rosbag2-compatible MCAP files from serialized (CDR) ROS 2 messages.

The files follow what ``ros2 bag record -s mcap`` writes in Jazzy closely enough for
``ros2 bag``, ``rosbags``, ``mcap_ros2`` and Foxglove to read them as their own: profile
``ros2``, one ``ros2msg`` schema per message type holding the complete definition, channels with
message encoding ``cdr``, the ``offered_qos_profiles`` of their publishers and the
``topic_type_hash`` of their type, and, when the file is finished, rosbag2's ``rosbag2``
metadata record (``exo_bag.rosbag2``) beside the run's own ``exostack`` one.

A channel's metadata is fixed when it is written (MCAP cannot change it), and the ``rosbag2``
record must describe each topic as its channel does: rosbags' reader of rosbag2 folders
matches ``metadata.yaml``'s topics to the storage's channels by their QoS too, and drops the
messages of a topic whose profiles differ (measured with rosbags 0.11.9), and rosbag2 never
makes them differ. So the profiles of publishers that come after a topic's channel was written
(``offer``) go to a record of the project's own, ``exostack_offered_qos`` (``OFFERED_METADATA``):
per topic, every publisher seen, in the same YAML; ``exo_bag.reader.read_offered_qos`` gives
them.

Crash safety is the reason for two choices here. Chunks are not compressed: the ``zstandard``
module that ``mcap`` needs for zstd is not part of this environment, and uncompressed chunks keep
a killed file readable by any tool. And every record goes to the operating system as soon as
``mcap`` emits it (messages are emitted a whole chunk at a time), so a process killed with
SIGKILL leaves a file that can be read up to its last complete chunk (it has no ``rosbag2``
record then, as rosbag2's own killed files have only the one written at their start).
"""

from __future__ import annotations

import io
import os
import pathlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Any, BinaryIO, Final, Self, cast

from mcap.writer import CompressionType, Writer

from exo_bag import rosbag2
from exo_bag.msgdefs import message_definition, type_description_hash
from exo_core.errors import BagError, BagFileError

METADATA_NAME: Final = "exostack"
"""Name of the metadata record that holds the run's key/value description."""
OFFERED_METADATA: Final = "exostack_offered_qos"
"""Name of the record of every publisher's offered QoS per topic, written at the end."""

PROFILE: Final = "ros2"
SCHEMA_ENCODING: Final = "ros2msg"
MESSAGE_ENCODING: Final = "cdr"
LIBRARY: Final = "exostack exo_bag.writer 0.1.0 (mcap-python)"


def _check_metadata(metadata: Mapping[str, str]) -> None:
    """Refuse metadata that is not str to str (MCAP stores strings only)."""
    bad = [
        repr(key)
        for key, value in metadata.items()
        if not isinstance(key, str) or not isinstance(value, str)
    ]
    if bad:
        raise BagError(f"bag metadata must map str to str; bad entries: {', '.join(bad)}")


class _PassThroughFile:
    """A write-only file that hands every write straight to the operating system.

    ``mcap.writer.Writer`` wraps raw files in a ``BufferedWriter``; passing this object (which
    is not an ``io.RawIOBase``) instead keeps the data out of user-space buffers, so nothing
    the writer emitted is lost when the process dies. ``mcap`` emits whole records, so this
    costs one system call per chunk, not per message.
    """

    def __init__(self, raw: io.FileIO) -> None:
        self._raw = raw

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        total = len(view)
        while view:
            written = self._raw.write(view)
            if written is None:  # only for non-blocking files, which regular files are not
                continue
            view = view[written:]
        return total

    def tell(self) -> int:
        return self._raw.tell()

    def flush(self) -> None:
        """Nothing is buffered in user space; kept because ``Writer.flush`` calls it."""

    def fsync(self) -> None:
        os.fsync(self._raw.fileno())

    def close(self) -> None:
        self._raw.close()


@dataclass
class _Topic:
    """What the ``rosbag2`` record says of one registered topic."""

    type_name: str
    offered: tuple[rosbag2.OfferedQos, ...]  # the channel's
    type_hash: str
    count: int = 0
    seen: tuple[rosbag2.OfferedQos, ...] | None = None  # every publisher's (None: the channel's)


class BagWriter:
    """Record serialized ROS 2 messages into one MCAP file.

    Usable as a context manager; leaving the ``with`` block closes the file. An existing file at
    ``path`` is replaced.

    Args:
        path: The ``.mcap`` file to create.
        metadata: Key/value pairs describing the run, stored as the ``exostack`` metadata record
            and as the ``rosbag2`` record's ``custom_data`` (None: no such record; a copy of a
            bag adds the records it had, ``add_metadata``).
        chunk_size: Uncompressed size in bytes above which a chunk is finished and written. It
            bounds what a killed process can lose.
        storage_name: The file's name in the ``rosbag2`` record (``relative_file_paths``,
            ``files``); default the name of ``path``. A file written under a temporary name,
            or as a folder's ``DIR_0.mcap``, gives its final name here.

    Raises:
        BagError: The file cannot be created, or the arguments are invalid.
    """

    def __init__(
        self,
        path: pathlib.Path,
        metadata: Mapping[str, str] | None,
        chunk_size: int = 256 * 1024,
        storage_name: str | None = None,
    ) -> None:
        if chunk_size <= 0:
            raise BagError(f"chunk_size must be positive, got {chunk_size}")
        if metadata is not None:
            _check_metadata(metadata)
        self._path = pathlib.Path(path)
        self._storage_name = self._path.name if storage_name is None else storage_name
        try:
            raw = open(self._path, "wb", buffering=0)  # noqa: SIM115 - closed by close()
        except OSError as exc:
            raise BagFileError(f"cannot create bag {self._path}: {exc.strerror or exc}") from None
        self._file = _PassThroughFile(raw)
        self._writer = Writer(
            cast(BinaryIO, self._file), chunk_size=chunk_size, compression=CompressionType.NONE
        )
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._topics: dict[str, _Topic] = {}
        self._custom_data: dict[str, str] = dict(metadata or {})
        self._first_ns: int | None = None
        self._last_ns: int | None = None
        self._bag_metadata: dict[str, Any] | None = None
        self._closed = False
        try:
            self._writer.start(profile=PROFILE, library=LIBRARY)
            if metadata is not None:
                self._writer.add_metadata(METADATA_NAME, dict(metadata))
        except OSError as exc:
            self._file.close()
            self._closed = True
            raise BagFileError(f"cannot write bag {self._path}: {exc.strerror or exc}") from None

    @property
    def path(self) -> pathlib.Path:
        """The file being written."""
        return self._path

    @property
    def closed(self) -> bool:
        """Whether ``close`` has finished the file."""
        return self._closed

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written so far, per registered topic (a copy)."""
        return {topic: info.count for topic, info in self._topics.items()}

    @property
    def topics(self) -> tuple[str, ...]:
        """The registered topics, in channel order."""
        return tuple(self._topics)

    def add_topic(
        self,
        topic: str,
        type_name: str,
        offered: Sequence[rosbag2.OfferedQos] = (),
        type_hash: str | None = None,
    ) -> None:
        """Register a topic (an MCAP channel) and, once per type, its schema.

        The schema is the type's complete definition, from the message files installed here.
        The channel's metadata is fixed from here on (MCAP has no way to change it); a later
        answer on the publishers goes to the ``exostack_offered_qos`` record (``offer``).

        Args:
            topic: The topic name, e.g. ``/joint_states``.
            type_name: ``pkg/msg/Type`` of the messages.
            offered: The profiles the topic's publishers offered, one each, known now: the
                channel's ``offered_qos_profiles`` (none known: ``[]``, as rosbag2 writes it).
            type_hash: The channel's ``topic_type_hash``; default the installed type's
                (``msgdefs.type_description_hash``).

        Raises:
            BagError: The bag is closed, the topic is already registered, or the type is unknown.
        """
        self._check_open()
        if topic in self._channels:
            raise BagError(f"topic {topic} is already registered in {self._path}")
        definition = b"" if type_name in self._schemas else message_definition(type_name).encode()
        digest = type_description_hash(type_name) if type_hash is None else type_hash
        self.add_channel(
            topic,
            type_name,
            definition,
            {
                rosbag2.QOS_KEY: rosbag2.qos_profiles_yaml(offered),
                rosbag2.TYPE_HASH_KEY: digest,
            },
        )

    def add_channel(
        self, topic: str, type_name: str, definition: bytes, metadata: Mapping[str, str]
    ) -> None:
        """Register a topic with the schema text and channel metadata given (a copied bag's).

        The ``rosbag2`` record takes the topic's offered profiles and type hash from that
        metadata; profiles it cannot read (a foreign writer's) are left out of the records,
        the channel keeps them as they are.

        Args:
            topic: The topic name.
            type_name: ``pkg/msg/Type`` of the messages: the schema's name.
            definition: The ``ros2msg`` schema text; the first one given for a type is its
                schema, later ones are not looked at.
            metadata: The channel's metadata (rosbag2's ``offered_qos_profiles``, ...).

        Raises:
            BagError: The bag is closed, the topic is already registered, or the file cannot
                be written.
        """
        self._check_open()
        if topic in self._channels:
            raise BagError(f"topic {topic} is already registered in {self._path}")
        _check_metadata(metadata)
        schema_id = self._schemas.get(type_name)
        try:
            if schema_id is None:
                schema_id = self._writer.register_schema(
                    name=type_name, encoding=SCHEMA_ENCODING, data=bytes(definition)
                )
                self._schemas[type_name] = schema_id
            channel_id = self._writer.register_channel(
                topic=topic,
                message_encoding=MESSAGE_ENCODING,
                schema_id=schema_id,
                metadata=dict(metadata),
            )
        except OSError as exc:
            raise BagFileError(f"cannot write bag {self._path}: {exc.strerror or exc}") from None
        try:
            offered = rosbag2.parse_qos_profiles(metadata.get(rosbag2.QOS_KEY, ""))
        except BagError:
            offered = ()
        self._channels[topic] = channel_id
        self._topics[topic] = _Topic(type_name, offered, metadata.get(rosbag2.TYPE_HASH_KEY, ""))

    def offer(self, topic: str, offered: Sequence[rosbag2.OfferedQos]) -> None:
        """Set the profiles of every publisher the topic had, for ``exostack_offered_qos``.

        The final answer, once publishers that came after the channel was written are known;
        the channel and the ``rosbag2`` record keep the profiles it was written with.

        Raises:
            BagError: The bag is closed or the topic is not registered.
        """
        self._check_open()
        info = self._topics.get(topic)
        if info is None:
            raise BagError(f"topic {topic} is not registered in {self._path}")
        info.seen = tuple(offered)

    def add_metadata(self, name: str, metadata: Mapping[str, str]) -> None:
        """Add a metadata record (key/value pairs under ``name``), as a copied bag had it.

        An ``exostack`` record also becomes the ``rosbag2`` record's ``custom_data``. A
        ``rosbag2`` or ``exostack_offered_qos`` record is refused: the writer writes its own
        when it finishes the file (a copy passes the latter's profiles to ``offer``).

        Raises:
            BagError: The bag is closed, the record is one the writer writes, an entry is not
                str to str, or the file cannot be written.
        """
        self._check_open()
        if name in (rosbag2.RECORD_NAME, OFFERED_METADATA):
            raise BagError(
                f"the {name!r} metadata record of {self._path} is written when it is "
                "finished, from what it holds"
            )
        _check_metadata(metadata)
        try:
            self._writer.add_metadata(name, dict(metadata))
        except OSError as exc:
            raise BagFileError(f"cannot write bag {self._path}: {exc.strerror or exc}") from None
        if name == METADATA_NAME:
            self._custom_data = dict(metadata)

    def write(
        self,
        topic: str,
        data: bytes,
        log_time_ns: int,
        publish_time_ns: int | None = None,
        sequence: int | None = None,
    ) -> None:
        """Append one serialized message.

        Args:
            topic: A topic registered with ``add_topic``.
            data: The CDR bytes, encapsulation header included (as rclpy serializes them).
            log_time_ns: The message's time in the bag (the simulation time it belongs to).
            publish_time_ns: When it was published; defaults to ``log_time_ns``.
            sequence: Its sequence number; defaults to its count on the topic (1, 2, ...).

        Raises:
            BagError: The bag is closed, the topic is not registered, a time is negative, or the
                file cannot be written.
        """
        self._check_open()
        channel_id = self._channels.get(topic)
        if channel_id is None:
            raise BagError(f"topic {topic} is not registered in {self._path}")
        publish = log_time_ns if publish_time_ns is None else publish_time_ns
        if log_time_ns < 0 or publish < 0:
            raise BagError(f"negative time for a message on {topic}: {log_time_ns} ns")
        info = self._topics[topic]
        count = info.count + 1
        try:
            self._writer.add_message(
                channel_id=channel_id,
                log_time=log_time_ns,
                data=bytes(data),
                publish_time=publish,
                sequence=count if sequence is None else sequence,
            )
        except OSError as exc:
            raise BagFileError(f"cannot write bag {self._path}: {exc.strerror or exc}") from None
        info.count = count
        if self._first_ns is None or log_time_ns < self._first_ns:
            self._first_ns = log_time_ns
        if self._last_ns is None or log_time_ns > self._last_ns:
            self._last_ns = log_time_ns

    def bag_metadata(self) -> dict[str, Any]:
        """rosbag2's ``BagMetadata`` of what is written so far (the ``rosbag2`` record's)."""
        if self._bag_metadata is not None:
            return self._bag_metadata
        topics = [
            rosbag2.TopicInfo(topic, info.type_name, info.offered, info.type_hash, info.count)
            for topic, info in self._topics.items()
        ]
        return rosbag2.bag_metadata(
            self._storage_name, topics, self._first_ns, self._last_ns, self._custom_data
        )

    def flush(self) -> None:
        """Finish the chunk in progress so that everything written so far survives a crash.

        Raises:
            BagError: The bag is closed or the file cannot be written.
        """
        self._check_open()
        try:
            self._writer.flush()
        except OSError as exc:
            raise BagFileError(f"cannot write bag {self._path}: {exc.strerror or exc}") from None

    def offered_qos(self) -> dict[str, tuple[rosbag2.OfferedQos, ...]]:
        """Every publisher's profile per topic, as ``exostack_offered_qos`` holds it."""
        return {
            topic: info.offered if info.seen is None else info.seen
            for topic, info in self._topics.items()
        }

    def close(self) -> None:
        """Write the closing records, the last chunk, the summary and the footer; close the file.

        The closing records are ``exostack_offered_qos`` and ``rosbag2``.

        Calling it again does nothing; ``bag_metadata`` then gives the record written.

        Raises:
            BagError: The file cannot be written (it is closed anyway).
        """
        if self._closed:
            return
        metadata = self.bag_metadata()
        self._closed = True
        offered = {t: rosbag2.qos_profiles_yaml(q) for t, q in self.offered_qos().items()}
        try:
            self._writer.add_metadata(OFFERED_METADATA, offered)
            self._writer.add_metadata(
                rosbag2.RECORD_NAME, {rosbag2.RECORD_KEY: rosbag2.serialized_metadata(metadata)}
            )
            self._writer.finish()
            self._file.fsync()
        except OSError as exc:
            raise BagFileError(f"cannot finish bag {self._path}: {exc.strerror or exc}") from None
        finally:
            self._file.close()
        self._bag_metadata = metadata

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(f"bag {self._path} is already closed")

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
