"""Recorder node: writes the exostack topics into a rosbag2-compatible MCAP file.

It does what ``ros2 bag record`` would, with two differences that the scoring needs. Messages
are stamped with simulation time: the ``header.stamp`` of stamped messages (read straight from
the CDR bytes, nothing is deserialized), else the latest ``/clock``. And the file survives the
recorder being killed: chunks are small, written to the OS as soon as they are full, and a
steady-clock timer finishes the chunk in progress every ``flush_period_s``, so a SIGKILL loses
at most that much. SIGINT and SIGTERM finish the file properly (summary and index included).

Parameters:
    bag_path (string, required): The ``.mcap`` file to write; an existing file is replaced.
    topics (string[]): Topics to record.
    types (string[]): ``pkg/msg/Type`` of each topic, same length as ``topics``.
    metadata_json (string): A JSON object of strings, stored as the bag's metadata record.
    chunk_size (int): Bytes of messages per chunk, 64 KiB by default.
    flush_period_s (double): Period of the crash-safety flush, s; 0 disables it.
    status_period_s (double): Period of the ``/recorder/status`` report, s (0.1 by default; 0
        disables it): a ``diagnostic_msgs/DiagnosticArray`` whose values are the message count
        of every recorded topic (key: the topic) and the publishers it has discovered on it
        (key: ``publishers TOPIC``), so a supervisor in another process knows when the recorder
        is connected, and when it has everything before it asks it to finish.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import pathlib
import signal
import struct
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from types import FrameType
from typing import Final

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.context import Context
from rclpy.exceptions import (
    InvalidParameterTypeException,
    ParameterUninitializedException,
)
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.timer import Timer
from rclpy.utilities import try_shutdown

from exo_tuner.bag.msgdefs import normalize_type_name, starts_with_stamp
from exo_tuner.bag.writer import BagWriter, qos_profile_yaml
from exo_tuner.errors import BagError, ExoTunerError, ParameterError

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
)
CLOCK_TYPE: Final = "rosgraph_msgs/msg/Clock"
STATUS_TOPIC: Final = "/recorder/status"
QOS_DEPTH: Final = 1000
DEFAULT_CHUNK_SIZE: Final = 64 * 1024  # bytes
DEFAULT_FLUSH_PERIOD_S: Final = 0.5  # s

_ENCAPSULATION_BYTES: Final = 4
_STAMP_LE: Final = struct.Struct("<iI")
_STAMP_BE: Final = struct.Struct(">iI")


def stamp_from_cdr(data: bytes) -> int | None:
    """Read the leading ``builtin_interfaces/Time`` of a serialized message, in ns.

    Valid for types where ``starts_with_stamp`` holds: the stamp (``int32 sec``, ``uint32
    nanosec``) is the first member, right after the 4-byte encapsulation header, whose second
    byte's low bit tells little (1) from big (0) endian in all CDR and XCDR variants.

    Args:
        data: The serialized message, encapsulation header included.

    Returns:
        The stamp in nanoseconds, or None when the payload is too short to hold one.
    """
    if len(data) < _ENCAPSULATION_BYTES + _STAMP_LE.size:
        return None
    layout = _STAMP_LE if data[1] & 0x01 else _STAMP_BE
    sec, nanosec = layout.unpack_from(data, _ENCAPSULATION_BYTES)
    return int(sec) * 1_000_000_000 + int(nanosec)


@dataclass(frozen=True)
class RecorderConfig:
    """The recorder's validated parameters.

    Attributes:
        bag_path: The file to write.
        topics: ``(topic, pkg/msg/Type)`` pairs to record.
        metadata: Key/value pairs for the bag's metadata record.
        chunk_size: Bytes of messages per chunk.
        flush_period_s: Period of the crash-safety flush, s (0: never).
    """

    bag_path: pathlib.Path
    topics: tuple[tuple[str, str], ...]
    metadata: tuple[tuple[str, str], ...]
    chunk_size: int
    flush_period_s: float

    @staticmethod
    def from_values(
        bag_path: str,
        topics: Sequence[str],
        types: Sequence[str],
        metadata_json: str,
        chunk_size: int,
        flush_period_s: float,
    ) -> RecorderConfig:
        """Validate raw parameter values.

        Raises:
            ParameterError: A value is unusable; the message names the parameter and the rule.
        """
        if not bag_path:
            raise ParameterError("parameter bag_path is required (the .mcap file to write)")
        if len(topics) != len(types):
            raise ParameterError(
                f"parameters topics and types must have the same length, got {len(topics)} "
                f"topics and {len(types)} types"
            )
        if len(set(topics)) != len(topics):
            raise ParameterError(f"parameter topics lists a topic twice: {list(topics)}")
        for type_name in types:
            try:
                normalize_type_name(type_name)
            except BagError as exc:
                raise ParameterError(f"parameter types: {exc}") from None
        try:
            metadata = json.loads(metadata_json)
        except json.JSONDecodeError as exc:
            raise ParameterError(
                f"parameter metadata_json is not valid JSON ({exc.msg} at column {exc.colno}): "
                f"{metadata_json!r}"
            ) from None
        if not isinstance(metadata, dict) or not all(
            isinstance(value, str) for value in metadata.values()
        ):
            raise ParameterError(
                f"parameter metadata_json must be a JSON object of strings, got {metadata_json!r}"
            )
        if chunk_size <= 0:
            raise ParameterError(f"parameter chunk_size must be positive, got {chunk_size}")
        if flush_period_s < 0.0:
            raise ParameterError(
                f"parameter flush_period_s must be >= 0 (0 disables), got {flush_period_s}"
            )
        return RecorderConfig(
            bag_path=pathlib.Path(bag_path),
            topics=tuple(zip(topics, types, strict=True)),
            metadata=tuple(sorted(metadata.items())),
            chunk_size=chunk_size,
            flush_period_s=flush_period_s,
        )


def _message_class(type_name: str) -> type:
    """Import the Python class of a message type (rclpy needs it even for raw subscriptions)."""
    package, name = normalize_type_name(type_name)
    try:
        module = importlib.import_module(f"{package}.msg")
        cls = getattr(module, name)
    except (ImportError, AttributeError):
        raise ParameterError(
            f"parameter types: message type {type_name} is not installed"
        ) from None
    if not isinstance(cls, type):
        raise ParameterError(f"parameter types: {type_name} is not a message type")
    return cls


@dataclass(frozen=True)
class _Route:
    """How one recorded topic's messages are stamped."""

    topic: str
    stamped: bool
    is_clock: bool


class RecorderNode(Node):
    """Subscribe to the configured topics (raw CDR) and write each message to the bag.

    Args:
        context: The rclpy context (tests use their own).
        parameter_overrides: Parameter values, as for any node.
        cli_args: Node-specific command-line arguments.

    Raises:
        ParameterError: A parameter is missing or invalid.
        BagError: The bag cannot be created.
    """

    def __init__(
        self,
        *,
        context: Context | None = None,
        parameter_overrides: list[Parameter] | None = None,
        cli_args: list[str] | None = None,
    ) -> None:
        super().__init__(
            "recorder",
            context=context,
            parameter_overrides=parameter_overrides,
            cli_args=cli_args,
        )
        self._bag: BagWriter | None = None
        self._timer: Timer | None = None
        self._received: dict[str, int] = {}
        self._clock_ns = 0
        self._failed = False
        self._status_pub = self.create_publisher(DiagnosticArray, STATUS_TOPIC, 10)
        try:
            config = self._start()
        except BaseException:
            self.destroy_node()  # also closes a bag already created
            raise
        self.get_logger().info(
            f"recording {len(config.topics)} topics to {config.bag_path} "
            f"(chunks of {config.chunk_size} B, flushed every {config.flush_period_s} s)"
        )

    def _start(self) -> RecorderConfig:
        """Read the parameters, create the bag, subscribe and start the flush timer."""
        config = self._read_parameters()
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=QOS_DEPTH,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE,
        )
        classes = [_message_class(type_name) for _, type_name in config.topics]
        try:
            routes = [
                _Route(topic, starts_with_stamp(type_name), type_name == CLOCK_TYPE)
                for topic, type_name in config.topics
            ]
        except BagError as exc:
            raise ParameterError(f"parameter types: {exc}") from None
        self._bag = BagWriter(config.bag_path, dict(config.metadata), config.chunk_size)
        for (topic, type_name), route, cls in zip(config.topics, routes, classes, strict=True):
            self._bag.add_topic(topic, type_name, qos_profile_yaml(depth=QOS_DEPTH))
            self._received[topic] = 0
            self.create_subscription(cls, topic, partial(self._on_message, route), qos, raw=True)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if config.flush_period_s > 0.0:
            self._timer = self.create_timer(config.flush_period_s, self._on_flush, clock=steady)
        status_period = float(self.declare_parameter("status_period_s", 0.1).value)
        if status_period > 0.0:
            self.create_timer(status_period, self._on_status, clock=steady)
        return config

    def _on_status(self) -> None:
        """Report the message count of every recorded topic."""
        status = DiagnosticStatus(
            level=DiagnosticStatus.ERROR if self._failed else DiagnosticStatus.OK,
            name="recorder/status",
            message="failed" if self._failed else "recording",
            hardware_id="exostack",
            values=[KeyValue(key=t, value=str(n)) for t, n in self._received.items()]
            + [
                KeyValue(key=f"publishers {t}", value=str(self.count_publishers(t)))
                for t in self._received
            ],
        )
        self._status_pub.publish(DiagnosticArray(status=[status]))

    def _read_parameters(self) -> RecorderConfig:
        """Declare the parameters and validate their values."""
        try:
            bag_path = self.declare_parameter("bag_path", "").value
            topics = self.declare_parameter("topics", list(DEFAULT_TOPICS)).value
            types = self.declare_parameter("types", list(DEFAULT_TYPES)).value
            metadata_json = self.declare_parameter("metadata_json", "{}").value
            chunk_size = self.declare_parameter("chunk_size", DEFAULT_CHUNK_SIZE).value
            flush = self.declare_parameter("flush_period_s", DEFAULT_FLUSH_PERIOD_S).value
        except (InvalidParameterTypeException, ParameterUninitializedException) as exc:
            raise ParameterError(str(exc)) from None
        return RecorderConfig.from_values(
            str(bag_path),
            [str(topic) for topic in topics],
            [str(type_name) for type_name in types],
            str(metadata_json),
            int(chunk_size),
            float(flush),
        )

    def _on_message(self, route: _Route, data: bytes) -> None:
        """Write one raw message, stamped with its header stamp or the latest /clock."""
        if self._bag is None or self._bag.closed or self._failed:
            return
        stamp = stamp_from_cdr(data) if route.stamped else None
        if route.is_clock and stamp is not None and stamp >= 0:
            self._clock_ns = stamp
        # An unset (zero) or negative stamp says nothing about time; fall back to /clock.
        log_time = stamp if stamp is not None and stamp > 0 else self._clock_ns
        try:
            self._bag.write(route.topic, data, log_time)
        except BagError as exc:
            self._fail(exc)
            return
        self._received[route.topic] += 1

    def _on_flush(self) -> None:
        """Finish the chunk in progress so that a kill loses at most one flush period."""
        if self._bag is None or self._bag.closed or self._failed:
            return
        try:
            self._bag.flush()
        except BagError as exc:
            self._fail(exc)

    def _fail(self, exc: BagError) -> None:
        """Stop recording after a write error and end spinning; the bag is closed by main."""
        self._failed = True
        self.get_logger().error(f"recording stopped: {exc}")
        self.context.try_shutdown()

    @property
    def failed(self) -> bool:
        """Whether a write error stopped the recording."""
        return self._failed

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
        """Finish the bag (last chunk, summary, index). Calling it again does nothing.

        Raises:
            BagError: The bag could not be finished.
        """
        if self._timer is not None:
            self._timer.cancel()
        if self._bag is None or self._bag.closed:
            return
        self._bag.close()
        counts = ", ".join(f"{topic}: {n}" for topic, n in self._bag.message_counts.items())
        self.get_logger().info(f"bag {self._bag.path} finished ({counts})")

    def destroy_node(self) -> None:
        """Finish the bag, then destroy the node, so that no way of ending forgets the file.

        Raises:
            BagError: The bag could not be finished (the node is destroyed anyway).
        """
        try:
            self.close()
        finally:
            super().destroy_node()


def _request_shutdown(signum: int, frame: FrameType | None) -> None:
    """End spinning on SIGINT/SIGTERM without raising into the middle of a bag write.

    rclpy's own handlers, installed after this one, run first and chain to it; they shut the
    context down, which wakes the executor so that spinning ends with
    ``ExternalShutdownException``. This Python-level handler runs between two bytecodes of the
    main thread and does the same, so the signals finish the bag even when rclpy's handlers
    are absent, and SIGINT no longer raises ``KeyboardInterrupt`` inside a write.

    It must never raise itself: it runs inside whatever the main thread was doing (a timer
    callback publishing the status, a bag write). When rclpy's handler has just shut the
    context down, ``try_shutdown`` can still raise "rcl_shutdown already called" (seen in
    ``tests/test_ros2_run.py``: the exception surfaced in the status timer and the recorder
    exited 1 with its bag finished); that only means the shutdown is done.
    """
    del signum, frame
    with contextlib.suppress(Exception):  # already shut down: nothing left to do
        try_shutdown()


def main(args: list[str] | None = None) -> None:
    """Run the recorder until SIGINT/SIGTERM or shutdown, then finish the bag."""
    signal.signal(signal.SIGINT, _request_shutdown)
    signal.signal(signal.SIGTERM, _request_shutdown)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.ALL)
    try:
        node = RecorderNode()
    except ExoTunerError as exc:
        print(f"recorder: {exc}", file=sys.stderr)
        try_shutdown()
        raise SystemExit(2) from None
    # EventsExecutor (several times faster than the default executor); its spin() is not woken
    # by a shutdown here, so spin in slices and look at the context between them.
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        try:
            node.close()
        except BagError as exc:
            print(f"recorder: {exc}", file=sys.stderr)
        node.destroy_node()
        try_shutdown()
    if node.failed:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
