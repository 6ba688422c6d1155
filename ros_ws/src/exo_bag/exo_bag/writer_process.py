"""The bag writer in a process of its own, fed batches of raw messages through a pipe.

Why a process: writing a message with ``mcap`` (pure Python) costs about 7 us, five messages a
control step. In the recorder's process that work holds the GIL, so in the in-process graph it
came straight out of the graph's speed (a writer thread would not help). In a child process it
runs on another core, and the recorder only takes the messages and sends them on, a batch at a
time. It is also safer: the child finishes the bag when its input ends, which happens when the
recorder closes it and equally when the recorder dies, even by SIGKILL.

The child is started with its own session, so a Ctrl-C in a terminal (SIGINT to the foreground
process group) reaches the recorder, which finishes properly, and not the writer in the middle
of a record. SIGTERM sent to the writer itself finishes the bag too (the recorder then stops,
saying so). A writer whose recorder died (its input ended and its reply finds no reader) has
finished the bag all the same and says so in one line on its stderr, the recorder's.

Protocol. Parent to child, on the child's stdin: frames of a 4-byte little-endian length and a
pickle. The first frame is the ``WriterSpec``; every later one a batch: a list of ``(topic
index, CDR bytes, source timestamp ns)``, or a ``TopicOffer``: the QoS profiles of every
publisher seen so far on one topic. The end of input finishes the bag.

A topic's channel is written when the first offer or the first message for it comes, whichever
is first, so that its ``offered_qos_profiles`` are those of the publishers the recorder knew by
then (as ``ros2 bag record``, which subscribes when it discovers a publisher); a topic that
never had either gets its channel when the bag is finished. MCAP fixes a channel's metadata
when it is written, and the ``rosbag2`` record (and ``metadata.yaml``) must say what the
channel says, so offers that come later go to the ``exostack_offered_qos`` record
(``exo_bag.writer``): the final answer, every publisher seen.
In the folder layout (``WriterSpec.folder``) the bag is ``DIR/DIR_0.mcap``, and
``DIR/metadata.yaml`` is written once the file is finished. Child to parent, on
its stdout, one line each: ``ready`` once the bag is created (or ``error N: ...``), and at the
end ``done`` (the input ended) or ``stopped`` (SIGTERM) and the JSON message counts per topic
(or ``error N: ...``); N is the error's ``exit_status`` (1: the file system refused the file, a
``BagFileError``; 2: refused), so the parent raises the same kind. The pipe's buffer gives
back pressure: if the child falls behind, the recorder waits; nothing is dropped.

Exit status of the child: 0 when it finished the bag (whether or not its recorder was still
there to hear it), 1 when the bag could not be created or written, 2 when its input was not
the protocol.
"""

from __future__ import annotations

import bisect
import contextlib
import fcntl
import importlib
import json
import os
import pathlib
import pickle
import re
import select
import signal
import struct
import subprocess
import sys
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from types import FrameType
from typing import Final

from exo_bag import rosbag2
from exo_bag.msgdefs import message_definition, stamp_from_cdr, type_description_hash
from exo_bag.writer import BagWriter
from exo_core.errors import BagError, BagFileError

_ERROR_LINE = re.compile(r"error (\d+): ")  # the writer's failure reply (module docstring)

CLOCK_HISTORY: Final = 4096
"""``/clock`` samples kept to stamp unstamped messages that come in a later batch."""
_FRAME: Final = struct.Struct("<I")
PIPE_BYTES: Final = 256 * 1024
"""The pipe's buffer to the writer (Linux's default is 64 KiB): slack for the bursts in which the
writer, on a busy 2-core machine, is not scheduled, so that the recorder does not block on a
full pipe in the middle of the graph's step (measured in the note of 2026-12-23). What a kill of
the writer itself loses grows by what the pipe holds then (at most this, about 250 ssp4 steps);
a kill of the recorder loses none of it (the writer reads on to the end of its input)."""

Batch = list[tuple[int, bytes, int]]
"""Messages taken from the subscriptions: ``(topic index, CDR bytes, source timestamp ns)``."""


@dataclass(frozen=True)
class TopicSpec:
    """One recorded topic, as the writer needs it.

    Attributes:
        topic: The topic name.
        type_name: ``pkg/msg/Type``.
        stamped: Whether the type starts with a ``builtin_interfaces/Time`` (``starts_with_stamp``).
        is_clock: Whether it is a ``rosgraph_msgs/msg/Clock`` topic (the sim time of the others).
        offered: The offered profiles known before any ``TopicOffer`` (none: ``[]``).
    """

    topic: str
    type_name: str
    stamped: bool
    is_clock: bool
    offered: tuple[rosbag2.OfferedQos, ...] = ()


@dataclass(frozen=True)
class TopicOffer:
    """The profiles of every publisher seen so far on one topic (one per publisher).

    Attributes:
        index: The topic's index in ``WriterSpec.topics``.
        offered: The profiles, in the order the publishers were seen.
    """

    index: int
    offered: tuple[rosbag2.OfferedQos, ...]


@dataclass(frozen=True)
class WriterSpec:
    """What the writer process writes.

    Attributes:
        path: The bag: the ``.mcap`` file, or with ``folder`` the rosbag2 folder (an existing
            one is replaced; ``rosbag2.prepare_folder``).
        metadata: The bag's metadata record.
        chunk_size: Bytes of messages per chunk.
        flush_period_s: The longest a written message stays in memory, s (0: until its chunk
            is full); bounds what a kill of the writer itself loses.
        topics: The topics, in the order of the batches' topic indices.
        folder: Whether ``path`` is a rosbag2 folder.
    """

    path: str
    metadata: dict[str, str]
    chunk_size: int
    flush_period_s: float
    topics: tuple[TopicSpec, ...]
    folder: bool = False


class SimTimeStamper:
    """Give each message its log time: its header stamp, else the sim time of its ``/clock``.

    Unstamped types, and an unset (zero) or negative header stamp (which says nothing about
    time), get the sim time of the latest ``/clock`` sample whose source timestamp is not later
    than the message's: the clock that was current when it was published. A message published
    before any clock gets 0. The source timestamp is the wall time DDS records at publication,
    on this machine's clock for every process here, so the answer does not depend on when the
    recorder took the message. It needs every clock published before a message to be known
    when the message is stamped; the recorder guarantees that by taking the clock's queue last.
    """

    def __init__(self, topics: Sequence[TopicSpec]) -> None:
        self._topics = tuple(topics)
        self._sources: deque[int] = deque(maxlen=CLOCK_HISTORY)
        self._times: deque[int] = deque(maxlen=CLOCK_HISTORY)

    def stamp(self, batch: Iterable[tuple[int, bytes, int]]) -> list[tuple[int, int, bytes]]:
        """``(log time, topic index, data)`` of each message, sorted by log time then topic.

        Equal log times keep the order of the topic list (the recorder's lists ``/clock``,
        then states, commands, references), so a file reads in causal order.
        """
        items = list(batch)
        stamps: list[int | None] = []
        for index, data, source in items:
            spec = self._topics[index]
            stamp = stamp_from_cdr(data) if spec.stamped else None
            if spec.is_clock and stamp is not None and stamp >= 0:
                at = bisect.bisect_right(self._sources, source)
                if at == len(self._sources):
                    self._sources.append(source)
                    self._times.append(stamp)
                else:  # out of source order (several clock publishers): keep the list sorted
                    self._sources.insert(at, source)
                    self._times.insert(at, stamp)
            stamps.append(stamp)
        out = []
        for (index, data, source), stamp in zip(items, stamps, strict=True):
            if stamp is None or stamp <= 0:
                at = bisect.bisect_right(self._sources, source)
                stamp = self._times[at - 1] if at > 0 else 0
            out.append((stamp, index, data))
        out.sort(key=lambda m: (m[0], m[1]))
        return out


def decodable_check(type_name: str) -> Callable[[bytes], bool] | None:
    """A test that bytes decode as ``type_name`` (None: no such message type here).

    The recorder takes any bytes a publisher sends; a message a standard reader cannot decode
    would make the whole bag unreadable to it (rosbags, ``ros2 bag``), so the writer keeps
    such messages out of the bag and counts them. JointStates, five a control step, are checked
    by the project's own decoder, the clock by its fixed size (4 + 8 bytes); the rest by a walk
    of their layout (``exo_bag.cdr_check``: 30 us for the plant's ``/skeleton``, where rclpy's
    typesupport takes 488 us), and by rclpy's typesupport where the walk is not sure. Run in
    the writer's process, the check costs the graph only the CPU it takes from it.
    """
    if type_name == "sensor_msgs/msg/JointState":
        from exo_core.joint_state_cdr import CdrError, decode_joint_state

        def joint_state(data: bytes) -> bool:
            try:
                decode_joint_state(data)
            except CdrError:
                return False
            return True

        return joint_state
    if type_name == "rosgraph_msgs/msg/Clock":  # one a step: its fixed size is its check
        return lambda data: len(data) == 12 and data[0] == 0 and data[1] in (0, 1)
    package, _, name = type_name.partition("/msg/")
    try:
        cls = getattr(importlib.import_module(f"{package}.msg"), name)
        from rclpy.serialization import deserialize_message, serialize_message

        from exo_bag.cdr_check import layout_check
    except (ImportError, AttributeError, ValueError):
        return None
    sure = layout_check(cls) or (lambda data: None)

    def typed(data: bytes) -> bool:
        if sure(data):  # the layout fits: rclpy would decode it (exo_bag.cdr_check)
            return True
        try:
            deserialize_message(data, cls)
        except Exception:  # any failure to decode is a refusal
            return False
        return True

    # rclpy loads a type's C typesupport on its first use: here, not at the topic's first
    # message, where it held the writer 39 ms and the recorder, its pipe full, with it (the
    # first /skeleton of an ssp4 run, measured 2026-12-23).
    typed(serialize_message(cls()))
    return typed


class _Sink:
    """The child's side: a ``BagWriter`` fed stamped batches and offers, flushed on time."""

    def __init__(self, spec: WriterSpec) -> None:
        self._spec = spec
        for topic in spec.topics:  # channels come later: refuse an unknown type before any file
            message_definition(topic.type_name)
            type_description_hash(topic.type_name)
        self._folder = pathlib.Path(spec.path) if spec.folder else None
        if self._folder is not None:
            target = rosbag2.prepare_folder(self._folder)
        else:
            target = pathlib.Path(spec.path)
        self._bag = BagWriter(target, spec.metadata, spec.chunk_size)
        self._names = [t.topic for t in spec.topics]
        self._offered = [t.offered for t in spec.topics]
        self._made = [False] * len(spec.topics)
        self._checks = [decodable_check(t.type_name) for t in spec.topics]
        self.undecodable: dict[str, int] = {}
        self._stamper = SimTimeStamper(spec.topics)
        self._dirty = False

    def _channel(self, index: int) -> None:
        """Write the channel of topic ``index`` if it is not written yet."""
        if not self._made[index]:
            topic = self._spec.topics[index]
            self._bag.add_topic(topic.topic, topic.type_name, self._offered[index])
            self._made[index] = True

    def offer(self, offer: TopicOffer) -> None:
        self._offered[offer.index] = offer.offered
        if self._made[offer.index]:
            self._bag.offer(self._names[offer.index], offer.offered)
        else:
            self._channel(offer.index)

    def write(self, batch: Batch) -> None:
        for log_time, index, data in self._stamper.stamp(batch):
            check = self._checks[index]
            if check is not None and not check(data):
                topic = self._names[index]
                self.undecodable[topic] = self.undecodable.get(topic, 0) + 1
                continue
            self._channel(index)
            self._bag.write(self._names[index], data, log_time)
        self._dirty = self._dirty or bool(batch)

    def flush(self) -> None:
        if self._dirty:
            self._bag.flush()
            self._dirty = False

    def close(self) -> dict[str, int]:
        """Finish the bag (every topic has its channel) and, in a folder, its metadata.yaml.

        Returns the message counts, in the spec's topic order.
        """
        try:
            for index in range(len(self._made)):
                self._channel(index)
        finally:
            self._bag.close()
        if self._folder is not None:
            rosbag2.write_metadata_file(self._folder, self._bag.bag_metadata())
        counts = self._bag.message_counts
        return {name: counts.get(name, 0) for name in self._names}


def _read_exact(fd: int, n: int) -> bytes | None:
    """``n`` bytes from ``fd``, or None at the end of input (a partial frame counts as the end)."""
    parts = []
    while n > 0:
        part = os.read(fd, n)
        if not part:
            return None
        parts.append(part)
        n -= len(part)
    return b"".join(parts)


def _read_frame(fd: int) -> object | None:
    header = _read_exact(fd, _FRAME.size)
    if header is None:
        return None
    payload = _read_exact(fd, _FRAME.unpack(header)[0])
    return None if payload is None else pickle.loads(payload)


_stop_requested = False


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    """Finish the bag at the next frame or flush tick (never in the middle of a record)."""
    del signum, frame
    global _stop_requested
    _stop_requested = True


def _reply(out: int, line: str) -> bool:
    """Write one protocol line to the recorder; False when nobody reads it any more.

    A raw write on the descriptor, not ``print``: a recorder killed with SIGKILL closes the
    pipe, and a buffered ``sys.stdout`` would raise ``BrokenPipeError`` again at exit.
    """
    try:
        os.write(out, f"{line}\n".encode())
    except BrokenPipeError:
        return False
    return True


def _say(text: str) -> None:
    """One line on stderr (inherited from the recorder), if it can still be written."""
    with contextlib.suppress(OSError):
        os.write(sys.stderr.fileno(), f"exo_bag writer: {text}\n".encode())


def _serve(fd: int, out: int) -> int:
    """Run the writer: read the spec, then batches until the input ends. Returns the exit code.

    ``fd`` is the input, ``out`` the descriptor of the replies.
    """
    spec = _read_frame(fd)
    if not isinstance(spec, WriterSpec):
        _reply(out, "error 2: the first frame is not a WriterSpec")
        return 2
    try:
        sink = _Sink(spec)
    except BagError as exc:
        _reply(out, f"error {exc.exit_status}: {exc}")
        return 1
    if not _reply(out, "ready"):
        sink.close()  # the recorder is gone already: an empty, finished bag
        _say(f"the recorder stopped before the first message; {spec.path} finished, empty")
        return 0
    period = spec.flush_period_s
    next_flush = time.monotonic() + period
    try:
        while not _stop_requested:
            timeout = max(0.0, next_flush - time.monotonic()) if period > 0.0 else 0.5
            readable, _, _ = select.select([fd], [], [], timeout)
            if readable:
                frame = _read_frame(fd)
                if frame is None:
                    break
                if isinstance(frame, TopicOffer):
                    sink.offer(frame)
                else:
                    sink.write(frame)  # type: ignore[arg-type]
            if period > 0.0 and time.monotonic() >= next_flush:
                sink.flush()
                next_flush = time.monotonic() + period
        counts = sink.close()
    except BagError as exc:
        if not _reply(out, f"error {exc.exit_status}: {exc}"):
            _say(str(exc))
        return 1
    word = "stopped" if _stop_requested else "done"
    if not _reply(out, f"{word} {json.dumps({'counts': counts, 'undecodable': sink.undecodable})}"):
        total = sum(counts.values())
        _say(
            f"the recorder stopped without closing the bag; {spec.path} finished, {total} messages"
        )
    return 0


def main() -> None:
    """The child's entry point (``python -m exo_bag.writer_process``)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the recorder decides when to finish
    signal.signal(signal.SIGTERM, _on_sigterm)
    raise SystemExit(_serve(sys.stdin.fileno(), sys.stdout.fileno()))


class WriterProcess:
    """The parent's handle on a writer process.

    Args:
        spec: What to write.

    Raises:
        BagError: The process could not start, or could not create the bag (its message).
    """

    def __init__(self, spec: WriterSpec) -> None:
        self._spec = spec
        self._counts: dict[str, int] = {t.topic: 0 for t in spec.topics}
        self._undecodable: dict[str, int] = {}
        self._closed = False
        env = dict(os.environ)
        package_root = str(pathlib.Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = os.pathsep.join(
            [package_root, *filter(None, env.get("PYTHONPATH", "").split(os.pathsep))]
        )
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "exo_bag.writer_process"],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                env=env,
                start_new_session=True,
            )
        except OSError as exc:
            raise BagError(f"cannot start the bag writer process: {exc}") from None
        assert self._proc.stdin is not None
        with contextlib.suppress(OSError, AttributeError):  # not Linux, or over the system's limit
            fcntl.fcntl(self._proc.stdin.fileno(), fcntl.F_SETPIPE_SZ, PIPE_BYTES)
        try:
            self._send(spec)
            line = self._reply()
        except BaseException:  # interrupted (KeyboardInterrupt): no orphan writer is left
            self._abandon()
            raise
        if line != "ready":
            self._closed = True
            self._proc.wait()
            raise self._failure(line)

    @property
    def path(self) -> pathlib.Path:
        """The file being written."""
        return pathlib.Path(self._spec.path)

    @property
    def closed(self) -> bool:
        """Whether ``close`` has been called."""
        return self._closed

    @property
    def pid(self) -> int:
        """The writer process's id."""
        return self._proc.pid

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written per topic, as the writer reported when it finished (a copy)."""
        return dict(self._counts)

    @property
    def undecodable_counts(self) -> dict[str, int]:
        """Messages kept out of the bag per topic, undecodable as its type (a copy)."""
        return dict(self._undecodable)

    def send(self, batch: Batch) -> None:
        """Hand a batch to the writer; waits while the writer is a full pipe behind.

        Raises:
            BagError: The writer has stopped (its error, when it gave one).
        """
        if self._closed:
            raise BagError(f"bag {self._spec.path} is already closed")
        self._send(batch)

    def offer(self, index: int, offered: tuple[rosbag2.OfferedQos, ...]) -> None:
        """Tell the writer every publisher's profile seen so far on topic ``index``.

        Raises:
            BagError: The writer has stopped (its error, when it gave one).
        """
        if self._closed:
            raise BagError(f"bag {self._spec.path} is already closed")
        self._send(TopicOffer(index, tuple(offered)))

    def close(self) -> None:
        """End the input, so that the writer finishes the bag, and wait for it.

        Calling it again does nothing.

        Raises:
            BagError: The writer failed or died; the message says why.
        """
        if self._closed:
            return
        self._closed = True
        assert self._proc.stdin is not None
        with contextlib.suppress(OSError):  # a writer that died is reported below
            self._proc.stdin.close()
        line = self._reply()
        code = self._proc.wait()
        if not line.startswith("done "):  # a writer stopped by SIGTERM may have lost the rest
            raise self._failure(line, code)
        reply = json.loads(line[5:])
        self._counts = {str(k): int(v) for k, v in reply["counts"].items()}
        self._undecodable = {str(k): int(v) for k, v in reply["undecodable"].items()}

    def _abandon(self) -> None:
        """End the writer's input and reap it, without reading its answer as a reply."""
        self._closed = True
        assert self._proc.stdin is not None and self._proc.stdout is not None
        with contextlib.suppress(OSError):
            self._proc.stdin.close()
        with contextlib.suppress(OSError):
            self._proc.stdout.read()  # its lines, to its exit
        self._proc.wait()

    def _send(self, obj: object) -> None:
        assert self._proc.stdin is not None
        payload = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
        try:
            self._proc.stdin.write(_FRAME.pack(len(payload)))
            self._proc.stdin.write(payload)
            self._proc.stdin.flush()
        except (BrokenPipeError, ValueError):
            self._closed = True
            line = self._reply()
            raise self._failure(line, self._proc.wait()) from None

    def _reply(self) -> str:
        assert self._proc.stdout is not None
        return self._proc.stdout.readline().decode("utf-8", errors="replace").strip()

    def _failure(self, line: str, code: int | None = None) -> BagError:
        """The error to raise for the writer's last ``line``: of the kind the writer named."""
        status = _ERROR_LINE.match(line)
        if status is not None and status.group(1) == "1":
            return BagFileError(self._error_text(line, code))
        return BagError(self._error_text(line, code))

    def _error_text(self, line: str, code: int | None = None) -> str:
        """Why the writer is gone: its error, a SIGTERM (the bag finished), or how it died."""
        status = _ERROR_LINE.match(line)
        if status is not None:
            return line[status.end() :]
        path = self._spec.path
        if line.startswith("stopped "):
            total = sum(json.loads(line[len("stopped ") :])["counts"].values())
            return (
                f"the bag writer process for {path} stopped on SIGTERM; "
                f"it finished the bag ({total} messages)"
            )
        code = self._proc.poll() if code is None else code
        if code is not None and code < 0:
            try:
                name = signal.Signals(-code).name
            except ValueError:  # a signal without a name (a real-time one)
                name = f"signal {-code}"
            return (
                f"the bag writer process for {path} stopped: killed by {name}; the bag has no "
                "footer (exo bag repair rewrites it finished)"
            )
        return f"the bag writer process for {path} stopped (exit status {code})"


if __name__ == "__main__":
    # Run the imported module's main, not this __main__ copy: the spec is unpickled as
    # exo_bag.writer_process.WriterSpec, which is a different class from __main__'s.
    from exo_bag import writer_process

    writer_process.main()
