"""Recorder node: writes the exostack topics into a rosbag2 MCAP bag, one file or a folder.

It does what ``ros2 bag record -s mcap`` would, with two differences that the scoring needs.
Messages are stamped with simulation time: the ``header.stamp`` of stamped messages (read
straight from the CDR bytes, nothing is deserialized), else the ``/clock`` that was latest when
the message was published (``SimTimeStamper``). And the recording survives a crash: the file
is written by a process of its own (``exo_bag.writer_process``), which finishes it when the
recorder closes its input and equally when the recorder dies, even by SIGKILL; its chunks are small,
written to the OS as soon as they are full, and finished every ``flush_period_s``, so a kill of
the writer itself loses at most that much. SIGINT and SIGTERM finish the file properly (summary
and index included).

The bag is what rosbag2 writes (``exo_bag.rosbag2``): ``bag_path`` ending in ``.mcap`` is one
MCAP file; any other path is a rosbag2 folder, ``PATH/metadata.yaml`` beside ``PATH/<name>_0.mcap``
(``<name>`` the folder's own name), as ``ros2 bag record -s mcap -o PATH`` makes it, which
``ros2 bag`` and rosbags open as their own and every ``exo`` command reads as well. The file
carries rosbag2's ``rosbag2`` metadata record (written when the bag is finished, with the
counts and times), each channel's ``topic_type_hash`` and the QoS each publisher actually
offered. The type hash is the installed type's (``msgdefs.type_description_hash``), the same a
publisher of it announces, so it needs no publisher; a publisher announcing another is logged.
The offered profiles come from the graph (``get_publishers_info_by_topic``), one per publisher,
as DDS discovery reports them (``history: unknown``, ``depth: 0``: discovery does not carry
them; rosbag2 records the same). A topic's channel is written when its first publisher is seen
or its first message taken, with the publishers known then (rosbag2 subscribes on discovery,
which is the same moment). MCAP fixes a channel's metadata when it is written, and the
``rosbag2`` record and ``metadata.yaml`` describe each topic as its channel does (rosbags'
folder reader drops the messages of a topic whose profiles differ between the two), so the
publishers seen after that (watched on each status report, when a topic's publisher count
changes) go to the bag's ``exostack_offered_qos`` record: the final answer, every publisher
the recorder saw (``exo_bag.reader.read_offered_qos``). A publisher that comes and goes between two
status reports is not seen; with ``status_period_s`` 0 the publishers are only looked at when
a topic's first message comes and when the bag is finished.

As an executable (``ros2 run exo_bag recorder``) it exits with 0 once SIGINT or SIGTERM has
finished the bag, 1 when the recording stopped (its writer died or could not write; one line
says why), 2 when a parameter is refused (one line, and no file is made).

Messages are taken in batches, not one callback each. The raw subscriptions belong to a helper
node (``<name>_taps``) that no executor spins; a steady-clock timer of the recorder takes
everything they hold every ``drain_period_s`` (the ``/clock`` queue last, which the stamping
needs) and sends it to the writer. In the in-process graph (five messages a control step),
one Python callback per message and the writing cost about half the graph's speed; see the
README's measurements for what is left. The subscriptions keep ``TAP_DEPTH`` messages each, far
more than arrive in one period; a take that finds a queue full means messages may have been
overwritten, and the recorder says so (log error, ``/recorder/status`` level ERROR and
``overflows``).

The recorder takes no ``use_sim_time`` of its own in the graph: nothing it does reads its clock
(log times come from the messages, its timers run on steady time so that flushing goes on when
sim time stops), and a sim-time clock would cost one more ``/clock`` callback per step.

The parameters are read-only (``ros2 param describe /recorder NAME`` shows each one's entry here).

Parameters:
    bag_path (string): The bag to write (required): a path ending in ``.mcap`` is one MCAP
        file (an existing file is replaced); any other path is a rosbag2 folder holding
        ``metadata.yaml`` and ``<name>_0.mcap`` (an existing folder is replaced when it holds a
        bag alone).
    topics (string[]): Topics to record.
    types (string[]): ``pkg/msg/Type`` of each topic, same length as ``topics``.
    metadata_json (string): A JSON object of strings, stored as the bag's metadata record.
    chunk_size (int): Bytes of messages per chunk, 16 KiB by default: what a kill of the
        writer can lose at most (about 15 steps of ssp4).
    flush_period_s (double): Period of the crash-safety flush, s (0.1 by default; 0 disables
        it): a chunk in progress is finished at least this often, for slow runs.
    drain_period_s (double): Period of taking the subscriptions' messages, s (0.01 by default;
        must be > 0).
    status_period_s (double): Period of the ``~/status`` report (``/recorder/status``), s (0.1
        by default; 0 disables the periodic report): a ``diagnostic_msgs/DiagnosticArray``
        whose values are the message count of every recorded topic (key: the topic), the
        publishers discovered on it (key: ``publishers TOPIC``) and those its subscription has
        matched (key: ``matched TOPIC``), so a supervisor in another process knows when the
        recorder is connected, and when it has everything before it asks it to finish. A report
        also goes out, whatever this period, whenever a subscription's matched publishers
        change: the plant waits for the one that says the recorder matched every publisher of
        the run (``exo_plant.connection``). The publisher is transient local, depth 1: who
        subscribes late gets the latest report at once.
"""

from __future__ import annotations

import importlib
import json
import math
import pathlib
import signal
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from types import FrameType
from typing import Any, Final

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from rclpy.logging import LoggingSeverity
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rclpy.timer import Timer
from rclpy.utilities import try_shutdown

from exo_bag import rosbag2
from exo_bag.msgdefs import normalize_type_name, starts_with_stamp, type_description_hash
from exo_bag.writer_process import TopicSpec, WriterProcess, WriterSpec
from exo_core.config import MATCHED_KEY_PREFIX, TAPS_SUFFIX, unknown_key
from exo_core.errors import BagError, ExoError, ParameterError
from exo_core.ros.entry import init_or_exit, signal_that_closed, spin, stopped_while_starting
from exo_core.ros.messages import REPORT_QOS
from exo_core.ros.params import (
    Kind,
    declare_typed,
    docstring_entries,
    refuse_given_parameters,
)
from exo_core.ros.quiet import QuietAtShutdown

DEFAULT_TOPICS: Final = (
    "/clock",
    "/joint_states",
    "/ground_truth/joint_states",
    "/joint_commands",
    "/reference",
    "/hip_force",
    "/diagnostics",
    "/controller_switch",
    "/ground_reaction",
    "/capacitor",
    "/skeleton",
)
DEFAULT_TYPES: Final = (
    "rosgraph_msgs/msg/Clock",
    "sensor_msgs/msg/JointState",
    "sensor_msgs/msg/JointState",
    "sensor_msgs/msg/JointState",
    "sensor_msgs/msg/JointState",
    "geometry_msgs/msg/WrenchStamped",
    "diagnostic_msgs/msg/DiagnosticArray",
    "std_msgs/msg/String",
    "geometry_msgs/msg/WrenchStamped",
    "sensor_msgs/msg/BatteryState",
    "visualization_msgs/msg/MarkerArray",
)
CLOCK_TYPE: Final = "rosgraph_msgs/msg/Clock"
STATUS_TOPIC: Final = "/recorder/status"
"""Where the recorder of the default name reports (``~/status``, ``<namespace>/<name>/status``)."""
TAP_DEPTH: Final = 5000
"""History depth of each recording subscription: what it holds between two drains. Fast DDS
keeps at most 5000 samples per reader by default (its resource limits), whatever the depth."""
DEFAULT_DRAIN_PERIOD_S: Final = 0.01  # s
# What a kill of the writer loses: at most a chunk, or a flush period of messages. Measured
# (SIGKILL of the writer in exo run, 5 kills each, the bag repaired): 64 KiB and 0.5 s lost 43
# to 95 steps, 16 KiB and 0.1 s 13 to 31 (counting the steps run until the recorder noticed);
# the cost is 1 % more file (chunk and message indexes), the writer's time per message within
# the noise of the measurement; 8 KiB saves little more and costs 2.4 %.
DEFAULT_CHUNK_SIZE: Final = 16 * 1024  # bytes
DEFAULT_FLUSH_PERIOD_S: Final = 0.1  # s
DEFAULT_STATUS_PERIOD_S: Final = 0.1  # s
_DOCS: Final = docstring_entries(__doc__, "Parameters")


@dataclass(frozen=True)
class RecorderConfig:
    """The recorder's validated parameters.

    Attributes:
        bag_path: The bag to write.
        folder: Whether it is a rosbag2 folder (``bag_path`` does not end in ``.mcap``).
        topics: ``(topic, pkg/msg/Type)`` pairs to record.
        metadata: Key/value pairs for the bag's metadata record.
        chunk_size: Bytes of messages per chunk.
        flush_period_s: Period of the crash-safety flush, s (0: never).
        drain_period_s: Period of taking the subscriptions' messages, s.
        status_period_s: Period of the ``/recorder/status`` report, s (0: never).
    """

    bag_path: pathlib.Path
    folder: bool
    topics: tuple[tuple[str, str], ...]
    metadata: tuple[tuple[str, str], ...]
    chunk_size: int
    flush_period_s: float
    drain_period_s: float = DEFAULT_DRAIN_PERIOD_S
    status_period_s: float = DEFAULT_STATUS_PERIOD_S

    @staticmethod
    def from_values(
        bag_path: str,
        topics: Sequence[str],
        types: Sequence[str],
        metadata_json: str,
        chunk_size: int,
        flush_period_s: float,
        drain_period_s: float = DEFAULT_DRAIN_PERIOD_S,
        status_period_s: float = DEFAULT_STATUS_PERIOD_S,
    ) -> RecorderConfig:
        """Validate raw parameter values.

        Raises:
            ParameterError: A value is unusable; the message names the parameter and the rule.
        """
        if not bag_path:
            raise ParameterError(
                "bag_path", bag_path, "is required (a .mcap file, or a rosbag2 folder to write)"
            )
        if len(topics) != len(types):
            raise ParameterError(
                "types", list(types), f"must have as many entries as topics ({len(topics)})"
            )
        if len(set(topics)) != len(topics):
            raise ParameterError("topics", list(topics), "lists a topic twice")
        for type_name in types:
            try:
                normalize_type_name(type_name)
            except BagError as exc:
                raise ParameterError("types", type_name, str(exc)) from None
        try:
            metadata = json.loads(metadata_json)
        except json.JSONDecodeError as exc:
            raise ParameterError(
                "metadata_json", metadata_json, f"not valid JSON ({exc.msg} at column {exc.colno})"
            ) from None
        if not isinstance(metadata, dict) or not all(
            isinstance(value, str) for value in metadata.values()
        ):
            raise ParameterError("metadata_json", metadata_json, "must be a JSON object of strings")
        if chunk_size <= 0:
            raise ParameterError("chunk_size", chunk_size, "must be positive")
        if flush_period_s < 0.0:
            raise ParameterError("flush_period_s", flush_period_s, "must be >= 0 (0 disables)")
        if not drain_period_s > 0.0:
            raise ParameterError("drain_period_s", drain_period_s, "must be > 0")
        if not status_period_s >= 0.0:
            raise ParameterError("status_period_s", status_period_s, "must be >= 0 (0 disables)")
        return RecorderConfig(
            bag_path=pathlib.Path(bag_path),
            folder=rosbag2.is_folder_bag(bag_path),
            topics=tuple(zip(topics, types, strict=True)),
            metadata=tuple(sorted(metadata.items())),
            chunk_size=chunk_size,
            flush_period_s=flush_period_s,
            drain_period_s=drain_period_s,
            status_period_s=status_period_s,
        )


def _message_class(type_name: str) -> type:
    """Import the Python class of a message type (rclpy needs it even for raw subscriptions)."""
    package, name = normalize_type_name(type_name)
    try:
        module = importlib.import_module(f"{package}.msg")
        cls = getattr(module, name)
    except (ImportError, AttributeError):
        raise ParameterError("types", type_name, "is not an installed message type") from None
    if not isinstance(cls, type):
        raise ParameterError("types", type_name, "is not a message type")
    return cls


@dataclass(frozen=True)
class _Route:
    """One recorded topic: its index in the writer's list, and where it is taken from."""

    topic: str
    index: int
    is_clock: bool
    subscription: Subscription


class RecorderNode(QuietAtShutdown, Node):
    """Subscribe to the configured topics (raw CDR) and write their messages to the bag.

    Every parameter is checked before the bag is created, so a refused one leaves no file. A
    parameter given to the recorder by name that it does not declare (in ``parameter_overrides``
    or on the command line ``argv``) is a typo, refused naming the nearest known one, as the
    plant and the controllers refuse theirs (ROS itself would ignore it).

    Args:
        context: The rclpy context (tests use their own).
        parameter_overrides: Parameter values, as for any node.
        cli_args: Node-specific command-line arguments.
        argv: The process's command line, whose parameters for this node are checked
            (``refuse_given_parameters``); empty in-process.

    Raises:
        ParameterError: A parameter is missing, invalid or unknown.
        BagError: The bag cannot be created.
    """

    def __init__(
        self,
        *,
        context: Context | None = None,
        parameter_overrides: list[Parameter] | None = None,
        cli_args: list[str] | None = None,
        argv: Sequence[str] = (),
    ) -> None:
        super().__init__(
            "recorder",
            context=context,
            parameter_overrides=parameter_overrides,
            cli_args=cli_args,
        )
        self._bag: WriterProcess | None = None
        self._drain_timer: Timer | None = None
        self._taps: Node | None = None
        self._routes: list[_Route] = []
        self._received: dict[str, int] = {}
        self._overflows = 0
        self._failure: BagError | None = None
        self._indices: dict[str, int] = {}
        self._type_hashes: dict[str, str] = {}
        self._offers: dict[str, dict[tuple[int, ...], rosbag2.OfferedQos]] = {}
        self._publisher_counts: dict[str, int] = {}
        self._matched: dict[str, int] = {}  # as last reported
        self._warned: set[str] = set()
        self._status_pub: Publisher | None = None  # made last in _start (see there)
        try:
            config = self._start(argv, parameter_overrides or [])
        except BaseException:
            self.destroy_node()  # also closes a bag already created
            raise
        self._log(
            f"recording {len(config.topics)} topics to {config.bag_path} "
            f"(chunks of {config.chunk_size} B, flushed every {config.flush_period_s} s)"
        )

    def _start(self, argv: Sequence[str], overrides: Sequence[Parameter]) -> RecorderConfig:
        """Check every parameter, then create the bag, subscribe and start the timers."""
        config = self._read_parameters()
        refuse_given_parameters(self, argv)
        declared = set(self.list_parameters([], 0).names)
        for given in overrides:
            if given.name not in declared:
                raise unknown_key(
                    given.name, given.value, declared, f"parameter of /{self.get_name()}"
                )
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=TAP_DEPTH,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE,
        )
        classes = [_message_class(type_name) for _, type_name in config.topics]
        try:
            topics = tuple(
                TopicSpec(topic, type_name, starts_with_stamp(type_name), type_name == CLOCK_TYPE)
                for topic, type_name in config.topics
            )
            self._type_hashes = {t: type_description_hash(name) for t, name in config.topics}
        except BagError as exc:
            raise ParameterError("types", [t for _, t in config.topics], str(exc)) from None
        self._indices = {spec.topic: index for index, spec in enumerate(topics)}
        self._bag = WriterProcess(
            WriterSpec(
                path=str(config.bag_path),
                metadata=dict(config.metadata),
                chunk_size=config.chunk_size,
                flush_period_s=config.flush_period_s,
                topics=topics,
                folder=config.folder,
            )
        )
        # Spun by no executor: its queues are emptied by _drain, a batch at a time.
        self._taps = Node(
            f"{self.get_name()}{TAPS_SUFFIX}",
            context=self.context,
            namespace=self.get_namespace(),
            enable_rosout=False,
            start_parameter_services=False,
        )
        for index, (spec, cls) in enumerate(zip(topics, classes, strict=True)):
            self._received[spec.topic] = 0
            sub = self._taps.create_subscription(cls, spec.topic, _never_called, qos, raw=True)
            self._routes.append(_Route(spec.topic, index, spec.is_clock, sub))
        # The clock's queue is emptied last: then every /clock published before a message
        # taken in the same drain is taken too, which the stamping needs (SimTimeStamper).
        self._routes.sort(key=lambda r: r.is_clock)
        # Only now an endpoint on a topic the plant also has (/diagnostics): a plant waiting for
        # this recorder (exo_plant.connection) must not see it before its taps subscribe.
        self._status_pub = self.create_publisher(DiagnosticArray, "~/status", REPORT_QOS)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._drain_timer = self.create_timer(config.drain_period_s, self._drain, clock=steady)
        if config.status_period_s > 0.0:
            self.create_timer(config.status_period_s, self._on_status, clock=steady)
        self._watch_publishers()  # those already there (the in-process graph's)
        self._report()  # the first report: nothing matched yet, perhaps
        return config

    def _matches(self) -> dict[str, int]:
        """The publishers each recording subscription has matched, by topic."""
        return {r.topic: r.subscription.get_publisher_count() for r in self._routes}

    def _on_status(self) -> None:
        """Take what arrived, then report (the periodic report)."""
        self._drain()
        self._report()

    def _report(self, matched: dict[str, int] | None = None) -> None:
        """Publish the status: counts, publishers discovered and ``matched``, overflows.

        ``matched`` is what the subscriptions matched, when the caller has just asked them.
        """
        if not self.context.ok():
            return  # shutting down (SIGINT): the graph can no longer be asked
        try:
            self._matched = self._matches() if matched is None else matched
        except RuntimeError:  # rclpy's RCLError: the context went down since the check
            return
        publishers = self._watch_publishers()
        if publishers is None:  # rclpy's RCLError: the context went down since the check
            return
        bad = self.failed or self._overflows > 0
        if self.failed:
            message = "failed"
        elif self._overflows:
            message = f"recording; {self._overflows} full queue(s): messages may be missing"
        else:
            message = "recording"
        status = DiagnosticStatus(
            level=DiagnosticStatus.ERROR if bad else DiagnosticStatus.OK,
            name=f"{self.get_name()}/status",
            message=message,
            hardware_id="exostack",
            values=[KeyValue(key=t, value=str(n)) for t, n in self._received.items()]
            + [KeyValue(key=f"publishers {t}", value=str(n)) for t, n in publishers.items()]
            + [
                KeyValue(key=f"{MATCHED_KEY_PREFIX}{t}", value=str(n))
                for t, n in self._matched.items()
            ]
            + [KeyValue(key="overflows", value=str(self._overflows))],
        )
        try:
            if self._status_pub is not None:
                self._status_pub.publish(DiagnosticArray(status=[status]))
        except RuntimeError:  # the context went down in between: nobody is listening
            return

    def _watch_publishers(self) -> dict[str, int] | None:
        """Count each topic's publishers; look at those of a topic whose count changed.

        Returns the counts (None: the context is down, the graph cannot be asked).
        """
        try:
            counts = {t: self.count_publishers(t) for t in self._received}
        except RuntimeError:  # rclpy's RCLError: the context is down
            return None
        for topic, count in counts.items():
            if count != self._publisher_counts.get(topic, 0):
                self._publisher_counts[topic] = count
                self._look_at_publishers(topic)
        return counts

    def _look_at_publishers(self, topic: str) -> None:
        """Note the publishers of ``topic`` not seen before; send the writer every profile seen.

        Sent only when there is a new one, before any batch that follows (the pipe keeps the
        order), so a channel written after this carries them.
        """
        try:
            infos = self.get_publishers_info_by_topic(topic)
        except RuntimeError:  # the context is down
            return
        seen = self._offers.setdefault(topic, {})
        new = False
        for info in infos:
            gid = tuple(info.endpoint_gid)
            if gid in seen:
                continue
            try:
                seen[gid] = offered_qos(info.qos_profile)
            except BagError as exc:
                self._warn_once(
                    topic, f"a publisher on {topic} offers QoS the bag cannot hold: {exc}"
                )
                continue
            new = True
            announced = info.topic_type_hash
            expected = self._type_hashes[topic]
            if announced.version > 0 and str(announced) != expected:
                self._warn_once(
                    topic,
                    f"a publisher on {topic} announces type hash {announced}, the installed type "
                    f"has {expected} (the bag's schema): its messages may not decode as recorded",
                )
        if new and self._bag is not None and not self._bag.closed and self._failure is None:
            try:
                self._bag.offer(self._indices[topic], tuple(seen.values()))
            except BagError as exc:
                self._fail(exc)

    def _warn_once(self, topic: str, text: str) -> None:
        if topic not in self._warned:
            self._warned.add(topic)
            self._log(text, LoggingSeverity.WARN)

    def _declare(self, name: str, kind: Parameter.Type, default: object, low: float = 0.0) -> Any:
        """Declare one read-only parameter, described by the module docstring."""
        bounds = (low, math.inf) if kind in (Kind.DOUBLE, Kind.INTEGER) else None
        return declare_typed(self, name, kind, default, _DOCS[name], bounds=bounds)

    def _log(self, text: str, severity: LoggingSeverity = LoggingSeverity.INFO) -> None:
        """Log one line; once the context is down (SIGINT, SIGTERM), print it to stderr instead.

        The node's logger also publishes on ``/rosout``, which fails once the context is shut
        down and makes rcl print "Failed to publish log message to rosout" after the line.
        """
        if self.context.ok():
            # One call site per severity: rclpy refuses a call site whose severity changes.
            logger = self.get_logger()
            if severity == LoggingSeverity.ERROR:
                logger.error(text)
            elif severity == LoggingSeverity.WARN:
                logger.warning(text)
            else:
                logger.info(text)
        else:
            print(f"recorder: {text}", file=sys.stderr, flush=True)

    def _read_parameters(self) -> RecorderConfig:
        """Declare the parameters and validate their values."""
        return RecorderConfig.from_values(
            self._declare("bag_path", Kind.STRING, ""),
            self._declare("topics", Kind.STRING_ARRAY, DEFAULT_TOPICS),
            self._declare("types", Kind.STRING_ARRAY, DEFAULT_TYPES),
            self._declare("metadata_json", Kind.STRING, "{}"),
            self._declare("chunk_size", Kind.INTEGER, DEFAULT_CHUNK_SIZE, low=1),
            self._declare("flush_period_s", Kind.DOUBLE, DEFAULT_FLUSH_PERIOD_S),
            self._declare("drain_period_s", Kind.DOUBLE, DEFAULT_DRAIN_PERIOD_S),
            self._declare("status_period_s", Kind.DOUBLE, DEFAULT_STATUS_PERIOD_S),
        )

    def _drain(self) -> None:
        """Take every message the subscriptions hold and send them to the writer in one batch."""
        if self._bag is None or self._bag.closed or self._failure is not None:
            return
        batch: list[tuple[int, bytes, int]] = []
        first: list[str] = []  # topics whose first messages these are
        for route in self._routes:
            sub = route.subscription
            take, cls, index = sub.handle.take_message, sub.msg_type, route.index
            before = len(batch)
            while (item := take(cls, True)) is not None:
                batch.append((index, item[0], item[1]["source_timestamp"]))
            n = len(batch) - before
            if n and not self._received[route.topic]:
                first.append(route.topic)
            self._received[route.topic] += n
            if n >= TAP_DEPTH:
                self._overflows += 1
                self._log(
                    f"the queue of {route.topic} was full ({TAP_DEPTH} messages): older ones "
                    "may have been lost; lower drain_period_s",
                    LoggingSeverity.ERROR,
                )
        for topic in first:  # their publishers are known by now: their channels carry them
            self._look_at_publishers(topic)
        try:
            matched = self._matches()
        except RuntimeError:  # the context is down
            matched = self._matched
        if matched != self._matched:
            self._report(matched)  # at once: a plant may be waiting for it
        if batch and self._failure is None:
            try:
                self._bag.send(batch)
            except BagError as exc:
                self._fail(exc)

    def _fail(self, exc: BagError) -> None:
        """Stop recording after a write error; whoever runs the node reports it (``failure``).

        The context is left alone: in the in-process graph it is the other nodes' too, whose
        callbacks would end in RCLError tracebacks; ``main`` stops spinning on its own.
        """
        self._failure = exc

    @property
    def failed(self) -> bool:
        """Whether a write error stopped the recording."""
        return self._failure is not None

    @property
    def failure(self) -> BagError | None:
        """The write error that stopped the recording (the writer died or failed), if any."""
        return self._failure

    @property
    def overflows(self) -> int:
        """Takes that found a subscription's queue full (messages may be missing)."""
        return self._overflows

    @property
    def bag_path(self) -> pathlib.Path | None:
        """The file being written (None if the bag could not be created)."""
        return None if self._bag is None else self._bag.path

    def received(self, topic: str) -> int:
        """Messages received and written on ``topic`` so far.

        Raises:
            BagError: ``topic`` is not recorded.
        """
        try:
            return self._received[topic]
        except KeyError:
            raise BagError(f"topic {topic} is not recorded by this recorder") from None

    def close(self) -> None:
        """Take what is left, finish the bag (summary, index). Calling it again does nothing.

        Raises:
            BagError: The bag could not be finished.
        """
        if self._drain_timer is not None:
            self._drain_timer.cancel()
        if self._bag is None or self._bag.closed:
            return
        self._drain()  # what arrived since the last drain
        if self.context.ok() and self._failure is None:
            self._watch_publishers()  # the last publishers, for the rosbag2 record
        self._bag.close()
        counts = ", ".join(f"{topic}: {n}" for topic, n in self._bag.message_counts.items())
        line = f"bag {self._bag.path} finished ({counts})"
        dropped = self._bag.undecodable_counts
        if dropped:
            kept_out = ", ".join(f"{topic}: {n}" for topic, n in sorted(dropped.items()))
            line += f"; messages that do not decode as their type were kept out ({kept_out})"
        self._log(line, LoggingSeverity.WARN if dropped else LoggingSeverity.INFO)

    def destroy_node(self) -> None:
        """Finish the bag, then destroy the node, so that no way of ending forgets the file.

        Raises:
            BagError: The bag could not be finished (the node is destroyed anyway).
        """
        try:
            self.close()
        finally:
            if self._taps is not None:
                self._taps.destroy_node()
                self._taps = None
            super().destroy_node()


def offered_qos(qos: QoSProfile) -> rosbag2.OfferedQos:
    """A publisher's profile, as its endpoint info reports it, in plain data for the bag.

    The policy names are rclpy's short keys, which are rmw's names (rosbag2's YAML).

    Raises:
        BagError: A value the bag cannot hold.
    """
    return rosbag2.OfferedQos(
        history=qos.history.short_key,
        depth=qos.depth,
        reliability=qos.reliability.short_key,
        durability=qos.durability.short_key,
        deadline_ns=qos.deadline.nanoseconds,
        lifespan_ns=qos.lifespan.nanoseconds,
        liveliness=qos.liveliness.short_key,
        liveliness_lease_duration_ns=qos.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=qos.avoid_ros_namespace_conventions,
    )


def _never_called(data: bytes) -> None:
    """The callback of a subscription no executor spins (rclpy requires one)."""
    raise AssertionError("the recorder's subscriptions are drained, never spun")


_stop_signals: list[int] = []
"""The SIGINT/SIGTERM received by this process's recorder (``main``), in order."""


def _request_shutdown(signum: int, frame: FrameType | None) -> None:
    """Note SIGINT/SIGTERM; ``main``'s loop sees it within one spin slice and finishes the bag.

    It only appends to a list. Python runs this handler in the main thread between two
    bytecodes, wherever that thread is, including inside rclpy's ``Context.ok()`` or
    ``get_default_context()``, which hold a plain (non-reentrant) ``threading.Lock``. An earlier
    version called ``try_shutdown`` here, which takes those same locks: a signal that came while
    the loop was asking ``rclpy.ok()`` deadlocked the recorder for good (CI, 2026-12-17,
    ``tests/test_ros2_run.py``: the recorder ignored SIGINT for 60 s and was killed, the writer
    finished its bag alone). rclpy's own handlers (``SignalHandlerOptions.ALL``) shut the context
    down from their own thread, which wakes the executor; without them the loop's 0.1 s slices
    see the note. It never raises either, so SIGINT no longer raises ``KeyboardInterrupt``
    inside a bag write.
    """
    del frame
    _stop_signals.append(signum)


def main(args: list[str] | None = None) -> None:
    """Run the recorder until SIGINT/SIGTERM or shutdown, then finish the bag."""
    signal.signal(signal.SIGINT, _request_shutdown)
    signal.signal(signal.SIGTERM, _request_shutdown)
    init_or_exit(
        "recorder", args, help_text=__doc__, signal_handler_options=SignalHandlerOptions.ALL
    )
    try:
        node = RecorderNode(argv=sys.argv if args is None else args)
    except ExoError as exc:
        print(f"recorder: {exc}", file=sys.stderr)
        try_shutdown()
        raise SystemExit(exc.exit_status) from None
    except Exception:
        # A signal shut the context down while the recorder was being built: it ends as a
        # signal does then (the writer, if it had started, finishes its empty bag on its own).
        signum = signal_that_closed(_stop_signals)
        if signum is None:
            raise
        stopped_while_starting("recorder", signum)
    try:  # served as every executable is (EventsExecutor, in slices); a signal ends a slice
        spin(node, until=lambda: bool(_stop_signals) or node.failure is not None)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        try:
            node.close()
        except BagError as exc:
            print(f"recorder: {exc}", file=sys.stderr)
        node.destroy_node()
        try_shutdown()
    if node.failure is not None:
        print(f"recorder: recording stopped: {node.failure}", file=sys.stderr)
        raise SystemExit(1)


if __name__ == "__main__":
    main()
