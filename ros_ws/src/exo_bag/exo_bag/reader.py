"""Read rosbag2 MCAP bags, including those whose writer was killed before finishing them.

A bag is one ``.mcap`` file or a rosbag2 folder (``metadata.yaml`` beside the ``.mcap``, as
``ros2 bag record -s mcap`` makes it); every function here takes either, and reads a folder's
storage file (``exo_bag.rosbag2.find_storage_file``), which a killed recording leaves without
its ``metadata.yaml``.

A finished file is read through its summary (index), in log-time order. A file without a
usable summary, typically because the recorder was killed, is read front to back, record by
record, up to the last record that is complete and intact; its messages come in the order they
were written. ``scan`` gives that front-to-back reading itself, every record and where and why
it stopped, to rewrite such a file finished (``exo_bag.repair``). Every failure becomes a
one-line ``BagError``: callers (the command line, the scoring code) report bags, not ``mcap``
internals.
"""

from __future__ import annotations

import io
import pathlib
import struct
from collections.abc import Callable, Collection, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property
from types import SimpleNamespace
from typing import Any, BinaryIO, Final

from mcap.exceptions import EndOfFile, McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Footer, McapRecord, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

from exo_bag import rosbag2
from exo_bag.writer import MESSAGE_ENCODING, METADATA_NAME, OFFERED_METADATA, SCHEMA_ENCODING
from exo_core.errors import BagError, BagFileError

REPAIR_METADATA: Final = "exostack_repair"
"""Name of the metadata record ``exo bag repair`` adds: the source's size, damage and where."""

_MAGIC: Final = b"\x89MCAP0\r\n"
_RECORD_HEADER: Final = struct.Struct("<BQ")
_FOOTER_LENGTH: Final = 20  # summary_start, summary_offset_start (u64 each), summary_crc (u32)
_TAIL_LENGTH: Final = _RECORD_HEADER.size + _FOOTER_LENGTH + len(_MAGIC)

# What the mcap parsers raise on damaged input besides their own errors.
_PARSE_ERRORS: Final = (
    McapError,
    struct.error,
    ValueError,
    KeyError,
    IndexError,
    EOFError,
    OverflowError,
    MemoryError,
)
# What mcap_ros2 raises on bytes that do not match the schema (or schema text it cannot parse).
_DECODE_ERRORS: Final = (*_PARSE_ERRORS, TypeError, AttributeError, NotImplementedError)


class _SchemaDecoder:
    """Deserialize the messages of one schema, building the decoder on first use.

    Most callers look at a few topics only; generating a decoder from the schema text costs
    more than reading the bag, so it is deferred until a message's ``msg`` is asked for.
    """

    def __init__(self, factory: DecoderFactory, schema: Schema, topic: str) -> None:
        self._factory = factory
        self._schema = schema
        self._topic = topic
        self._decode: Callable[[bytes], SimpleNamespace] | None = None

    def __call__(self, data: bytes) -> SimpleNamespace:
        try:
            if self._decode is None:
                self._decode = self._factory.decoder_for(MESSAGE_ENCODING, self._schema)
            if self._decode is None:
                raise BagError(f"no CDR decoder for schema {self._schema.name}")
            return self._decode(data)
        except BagError:
            raise
        except _DECODE_ERRORS as exc:
            raise BagError(
                f"cannot decode a {self._schema.name} message on {self._topic}: {exc}"
            ) from None


@dataclass(frozen=True)
class BagMessage:
    """One message of a bag.

    Attributes:
        topic: Topic name.
        type_name: ``pkg/msg/Type`` of the message (the schema name).
        log_time_ns: The message's log time (the simulation time for exostack bags).
        data: The serialized CDR bytes.
        decoder: Turns ``data`` into ``msg``; one per topic, so a schema is compiled once.
    """

    topic: str
    type_name: str
    log_time_ns: int
    data: bytes
    decoder: Callable[[bytes], SimpleNamespace] = field(repr=False, compare=False)

    @cached_property
    def msg(self) -> SimpleNamespace:
        """The deserialized message (attribute access like the ROS message, via mcap_ros2).

        Raises:
            BagError: The bytes do not decode with the message's schema.
        """
        return self.decoder(self.data)


class Scanner:
    """Read a file front to back, stopping at the first damage.

    Each top-level record is read whole before it is parsed; a record that runs past the end
    of the file (the cut of a killed writer) or fails its CRC ends the scan, so only complete,
    intact chunks contribute messages. The schemas, channels and metadata met on the way are
    collected for the caller. Once the records are read, ``stop`` says why the scan ended and
    ``end_offset`` where: the bytes before it were read intact.

    Attributes:
        path: The file.
        size: Its size, bytes.
        schemas, channels: Those met so far, by id.
        metadata: The metadata records met so far.
        complete: Whether the footer was reached.
        chunks: The complete, intact chunks read.
        end_offset: The end of the part read intact, bytes.
        stop: Why the scan ended: ``footer`` (a finished file), ``end`` (the file ends between
            two records, without a footer), ``cut`` (the record at ``end_offset`` runs past the
            end of the file) or ``damaged`` (the record at ``end_offset`` fails its CRC or does
            not parse); empty until the records are read.
    """

    def __init__(self, stream: BinaryIO, path: pathlib.Path) -> None:
        self._stream = stream
        self.path = path
        self.size = stream.seek(0, io.SEEK_END)
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metadata: list[Metadata] = []
        self.complete = False
        self.chunks = 0
        self.end_offset = len(_MAGIC)
        self.stop = ""

    def records(self) -> Iterator[Schema | Channel | Message | Metadata]:
        """Yield the schema, channel, message and metadata records, in file order.

        A chunk's records come one by one; indexes, statistics and the summary's own copies of
        the schemas and channels (already met) are not yielded.
        """
        size = self.size
        self._stream.seek(self.end_offset)
        self.stop = "end"
        while self.end_offset + _RECORD_HEADER.size <= size:
            header = self._stream.read(_RECORD_HEADER.size)
            opcode, length = _RECORD_HEADER.unpack(header)
            if length > size - self.end_offset - _RECORD_HEADER.size:
                self.stop = "cut"
                return
            body = self._stream.read(length)
            try:
                records = list(_parse_record(header + body))
            except _PARSE_ERRORS:
                self.stop = "damaged"
                return
            self.end_offset += _RECORD_HEADER.size + length
            if opcode == Opcode.CHUNK:
                self.chunks += 1
            for record in records:
                if isinstance(record, Message):
                    yield record
                elif isinstance(record, Schema):
                    if record.id not in self.schemas:
                        self.schemas[record.id] = record
                        yield record
                elif isinstance(record, Channel):
                    if record.id not in self.channels:
                        self.channels[record.id] = record
                        yield record
                elif isinstance(record, Metadata):
                    self.metadata.append(record)
                    yield record
                elif isinstance(record, Footer):  # finished, if the closing magic follows
                    self.complete = self._stream.read(len(_MAGIC)) == _MAGIC
                    self.stop = "footer" if self.complete else "cut"
                    return
        if self.end_offset < size:
            self.stop = "cut"  # a record header itself is cut

    def messages(self) -> Iterator[Message]:
        """Yield the message records, in file order, collecting everything else."""
        for record in self.records():
            if isinstance(record, Message):
                yield record

    @property
    def damage(self) -> str | None:
        """What ended the scan short of a footer, in words (None: the file is finished)."""
        if self.stop == "footer":
            return None
        if self.stop == "end":
            return f"no footer: it ends between two records, at byte {self.size}"
        if self.stop == "cut":
            return f"cut at byte {self.size}, inside the record at byte {self.end_offset}"
        return f"damaged at byte {self.end_offset}: the record there fails its check (CRC)"

    def channel(self, message: Message) -> Channel:
        """The channel of a message; a message before its channel means damage."""
        channel = self.channels.get(message.channel_id)
        if channel is None:
            raise BagError(f"bag {self.path} is damaged: a message has no channel")
        return channel

    def check_readable(self) -> None:
        """Refuse a cut-off file from which not even one chunk could be recovered."""
        if not self.complete and self.chunks == 0:
            raise BagError(
                f"bag {self.path} is truncated or damaged at byte {self.end_offset} "
                "and holds no complete chunk"
            )


@contextmanager
def scan(path: pathlib.Path | str) -> Iterator[Scanner]:
    """A ``Scanner`` over ``path``, read front to back whatever its state; closed on exit.

    Raises:
        BagError: The file is missing or not MCAP.
    """
    bag = pathlib.Path(path)
    with _open(bag) as stream:
        yield Scanner(stream, bag)


def storage_path(path: pathlib.Path | str) -> pathlib.Path:
    """The MCAP file of a bag: ``path`` itself, or the storage file of a rosbag2 folder.

    Raises:
        BagError: ``path`` is a folder that holds no readable bag.
    """
    bag = pathlib.Path(path)
    return rosbag2.find_storage_file(bag) if bag.is_dir() else bag


def _open(path: pathlib.Path) -> BinaryIO:
    """Open a bag's MCAP file and check its magic, so later failures are about damage."""
    path = storage_path(path)
    try:
        stream = open(path, "rb")  # noqa: SIM115 - returned to the caller, who closes it
    except FileNotFoundError:
        raise BagError(f"bag {path} does not exist") from None
    except IsADirectoryError:
        raise BagError(f"bag {path} is a directory, not an MCAP file") from None
    except OSError as exc:
        raise BagFileError(f"cannot open bag {path}: {exc.strerror or exc}") from None
    if stream.read(len(_MAGIC)) != _MAGIC:
        stream.close()
        raise BagError(f"{path} is not an MCAP file")
    return stream


def _has_footer(stream: BinaryIO) -> bool:
    """Tell whether the file ends with a footer record and the closing magic."""
    size = stream.seek(0, io.SEEK_END)
    if size < len(_MAGIC) + _TAIL_LENGTH:
        return False
    stream.seek(size - _TAIL_LENGTH)
    tail = stream.read(_TAIL_LENGTH)
    opcode, length = _RECORD_HEADER.unpack_from(tail)
    return opcode == Opcode.FOOTER and length == _FOOTER_LENGTH and tail.endswith(_MAGIC)


def _indexed_reader(stream: BinaryIO) -> SeekingReader | None:
    """A reader over the file's summary, or None when there is no usable summary."""
    if not _has_footer(stream):
        return None
    try:
        stream.seek(0)
        reader = SeekingReader(stream, validate_crcs=True)
        summary = reader.get_summary()
    except _PARSE_ERRORS:
        return None
    if summary is None or (summary.statistics is None and not summary.chunk_indexes):
        return None
    return reader


def _parse_record(raw: bytes) -> Iterator[McapRecord]:
    """Parse one complete top-level record (a chunk yields the records inside it, CRC checked)."""
    reader = StreamReader(io.BytesIO(raw), skip_magic=True, validate_crcs=True)
    try:
        yield from reader.records
    except EndOfFile:
        # The reader looks for the next record (or, after a footer, the magic) and finds none.
        return


def _message(
    path: pathlib.Path,
    schemas: dict[int, Schema],
    channel: Channel,
    message: Message,
    decoders: dict[int, _SchemaDecoder],
    factory: DecoderFactory,
) -> BagMessage:
    """Wrap one record as a BagMessage after checking it is a ROS 2 CDR message."""
    schema = schemas.get(channel.schema_id)
    if schema is None:
        raise BagError(f"bag {path}: topic {channel.topic} has no schema")
    if schema.encoding != SCHEMA_ENCODING:
        raise BagError(
            f"bag {path}: topic {channel.topic} has a {schema.encoding or 'missing'!s} schema, "
            f"not {SCHEMA_ENCODING}"
        )
    if channel.message_encoding != MESSAGE_ENCODING:
        raise BagError(
            f"bag {path}: topic {channel.topic} is encoded as {channel.message_encoding}, "
            f"not {MESSAGE_ENCODING}"
        )
    decoder = decoders.get(channel.id)
    if decoder is None:
        decoder = decoders[channel.id] = _SchemaDecoder(factory, schema, channel.topic)
    return BagMessage(channel.topic, schema.name, message.log_time, bytes(message.data), decoder)


def read_messages(
    path: pathlib.Path | str, topics: Collection[str] | None = None
) -> Iterator[BagMessage]:
    """Iterate over the messages of a bag.

    Finished files are read in log-time order through their index. Files without a summary
    (a killed recorder) are read in the order the messages were written, up to the last
    complete chunk.

    Args:
        path: The ``.mcap`` file or rosbag2 folder.
        topics: Only these topics (None: all); other messages are skipped without parsing.

    Yields:
        The messages.

    Raises:
        BagError: The file is missing, not MCAP, damaged beyond recovery, or holds a topic
            that is not a ROS 2 ``ros2msg``/``cdr`` one.
    """
    bag = pathlib.Path(path)
    stream = _open(bag)
    factory = DecoderFactory()
    decoders: dict[int, _SchemaDecoder] = {}
    with stream:
        reader = _indexed_reader(stream)
        if reader is not None:
            summary = reader.get_summary()
            assert summary is not None  # _indexed_reader checked it
            stream.seek(0)
            iterator = reader.iter_messages(
                topics=None if topics is None else list(topics), log_time_order=True
            )
            while True:
                try:
                    item = next(iterator, None)
                except _PARSE_ERRORS as exc:
                    raise BagError(f"bag {bag} is damaged: {exc}") from None
                if item is None:
                    return
                _schema, channel, message = item
                yield _message(bag, summary.schemas, channel, message, decoders, factory)
        scanner = Scanner(stream, bag)
        for record in scanner.messages():
            channel = scanner.channel(record)
            if topics is None or channel.topic in topics:
                yield _message(bag, scanner.schemas, channel, record, decoders, factory)
        scanner.check_readable()


def read_metadata(path: pathlib.Path | str) -> dict[str, str]:
    """Return the ``exostack`` metadata record of a bag.

    Args:
        path: The ``.mcap`` file or rosbag2 folder.

    Raises:
        BagError: The file is unreadable or has no ``exostack`` metadata record.
    """
    bag = pathlib.Path(path)
    with _open(bag) as stream:
        records = _metadata_records(stream, bag)
    for record in records:
        if record.name == METADATA_NAME:
            return dict(record.metadata)
    raise BagError(f"bag {bag} has no {METADATA_NAME!r} metadata record")


def _metadata_records(stream: BinaryIO, bag: pathlib.Path) -> list[Metadata]:
    """The metadata records of a bag: from its index, else read front to back."""
    reader = _indexed_reader(stream)
    if reader is not None:
        try:
            return list(reader.iter_metadata())
        except _PARSE_ERRORS as exc:
            raise BagError(f"bag {bag} is damaged: {exc}") from None
    scanner = Scanner(stream, bag)
    for _record in scanner.messages():
        pass
    return scanner.metadata


def read_rosbag2_metadata(path: pathlib.Path | str) -> dict[str, Any]:
    """Return the ``BagMetadata`` of a bag's ``rosbag2`` record (the last one, as rosbag2 reads).

    Args:
        path: The ``.mcap`` file or rosbag2 folder.

    Raises:
        BagError: The bag is unreadable, has no ``rosbag2`` record (its writer was killed), or
            the record is not rosbag2's.
    """
    bag = pathlib.Path(path)
    with _open(bag) as stream:
        records = _metadata_records(stream, bag)
    found = [r for r in records if r.name == rosbag2.RECORD_NAME]
    if not found:
        raise BagError(f"bag {bag} has no {rosbag2.RECORD_NAME!r} metadata record")
    text = found[-1].metadata.get(rosbag2.RECORD_KEY)
    if text is None:
        raise BagError(f"the {rosbag2.RECORD_NAME!r} record of {bag} has no {rosbag2.RECORD_KEY}")
    return rosbag2.parse_metadata(text, f"the {rosbag2.RECORD_NAME!r} record of {bag}")


def read_offered_qos(path: pathlib.Path | str) -> dict[str, tuple[rosbag2.OfferedQos, ...]]:
    """Every publisher's offered QoS per topic: the ``exostack_offered_qos`` record's.

    A bag without that record (its writer was killed, or another tool wrote it) answers with
    its channels' ``offered_qos_profiles``: the publishers known when each was written.

    Raises:
        BagError: The bag is unreadable, or the profiles are not rosbag2's YAML.
    """
    bag = pathlib.Path(path)
    with _open(bag) as stream:
        records = _metadata_records(stream, bag)
        final = [r for r in records if r.name == OFFERED_METADATA]
        if final:
            texts = dict(final[-1].metadata)
        else:
            reader = _indexed_reader(stream)
            summary = None if reader is None else reader.get_summary()
            if summary is not None:
                channels = list(summary.channels.values())
            else:
                scanner = Scanner(stream, bag)
                for _record in scanner.messages():
                    pass
                channels = list(scanner.channels.values())
            texts = {c.topic: c.metadata.get(rosbag2.QOS_KEY, "") for c in channels}
    out = {}
    for topic, text in texts.items():
        try:
            out[topic] = rosbag2.parse_qos_profiles(text)
        except BagError as exc:
            raise BagError(f"bag {bag}, topic {topic}: {exc}") from None
    return out


def is_complete(path: pathlib.Path | str) -> bool:
    """Whether the bag holds its recording whole: finished by its writer (footer and summary).

    False: the recording was cut off. A cut file is read up to its last complete chunk; one
    rewritten finished by ``exo bag repair`` is read whole, but says it was cut (its
    ``exostack_repair`` metadata record, ``REPAIR_METADATA``).

    Raises:
        BagError: The file is missing or not MCAP.
    """
    with _open(pathlib.Path(path)) as stream:
        reader = _indexed_reader(stream)
        if reader is None:
            return False
        try:
            return not any(m.name == REPAIR_METADATA for m in reader.iter_metadata())
        except _PARSE_ERRORS:
            return False


def topic_counts(path: pathlib.Path | str) -> dict[str, int]:
    """Count the messages per topic (topics without messages included, with 0).

    A finished file answers from its statistics; a cut-off one is counted up to its last
    complete chunk.

    Args:
        path: The ``.mcap`` file or rosbag2 folder.

    Raises:
        BagError: The file is missing, not MCAP or damaged beyond recovery.
    """
    bag = pathlib.Path(path)
    with _open(bag) as stream:
        reader = _indexed_reader(stream)
        if reader is not None:
            summary = reader.get_summary()
            if summary is not None and summary.statistics is not None:
                counts = dict.fromkeys((c.topic for c in summary.channels.values()), 0)
                for channel_id, count in summary.statistics.channel_message_counts.items():
                    channel = summary.channels.get(channel_id)
                    if channel is None:
                        raise BagError(f"bag {bag} is damaged: statistics name an unknown channel")
                    counts[channel.topic] += count
                return counts
        scanner = Scanner(stream, bag)
        per_channel: dict[int, int] = {}
        for record in scanner.messages():
            channel = scanner.channel(record)
            per_channel[channel.id] = per_channel.get(channel.id, 0) + 1
        scanner.check_readable()
    counts = dict.fromkeys((c.topic for c in scanner.channels.values()), 0)
    for channel_id, count in per_channel.items():
        counts[scanner.channels[channel_id].topic] += count
    return counts
