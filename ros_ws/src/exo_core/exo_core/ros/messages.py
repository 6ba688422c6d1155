"""Conversions between the cores' numbers and standard messages, shared by every node."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from exo_core.units import NS_PER_S

# Lockstep traffic must not be dropped: reliable, deep enough for a recorder that lags.
LOCKSTEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE
)
REPORT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""A node's status report (the recorder's ``~/status``): the latest one, kept for late joiners
(the plant subscribes when it sees the recorder's helper node; ``ros2 topic echo`` shows the
current status at once)."""


def stamp_from_ns(t_ns: int) -> Time:
    """``builtin_interfaces/Time`` of an integer sim time."""
    return Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)


def ns_from_stamp(stamp: Time) -> int:
    """Integer nanoseconds of a stamp (exact, no float round trip)."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def diagnostic(
    name: str, level: bytes, message: str, t_ns: int, values: Sequence[tuple[str, str]]
) -> DiagnosticArray:
    """A one-status ``/diagnostics`` message stamped with sim time."""
    status = DiagnosticStatus(
        level=level,
        name=name,
        message=message,
        hardware_id="exostack",
        values=[KeyValue(key=k, value=v) for k, v in values],
    )
    out = DiagnosticArray(status=[status])
    out.header.stamp = stamp_from_ns(t_ns)
    return out


def raw_publish(publisher: Publisher) -> Callable[[bytes], None]:
    """``publisher``'s publish of a serialized message, without ``Publisher.publish`` around it.

    ``Publisher.publish`` checks which of a message or bytes it was given and holds the handle
    for the call, so that another thread cannot destroy the publisher meanwhile; for serialized
    bytes it then calls the handle's ``publish_raw``. Of the 2.2 us a serialized JointState's
    publish takes (no subscriber; ``timeit``, 2026-12-24) those checks are 1.2 us, and the
    lockstep step publishes five to seven messages. The nodes call this only from their own
    callbacks, in the node's one callback group, and destroy a publisher only from those
    callbacks or once the node has stopped spinning, so the hold has nothing to guard there.
    Where rclpy's handle has no ``publish_raw`` (another rclpy), ``publisher.publish`` itself.
    """
    raw = getattr(getattr(publisher, "handle", None), "publish_raw", None)
    return raw if callable(raw) else publisher.publish
