"""Replay a bag: publish its serialized messages on their topics in recorded order.

``/clock`` is driven from the recorded sim time: the bag's own ``/clock`` messages when they are
replayed, otherwise one synthesized ``Clock`` per distinct log time. Messages sharing a log time
form one frame; frames go out as fast as the executor allows (``rate`` 0) or paced at ``rate``
times the recorded speed. Publishing the recorded bytes (no decode, no re-encode) means a
subscriber sees exactly what the graph saw.

``ros2 run exo_bag replay --ros-args -p bag_path:=run.mcap [-p rate:=1.0] [-p topics:=[...]]
[-p wait_for_subscribers:=N]``: with N > 0 it starts once its publishers have N subscriptions
in total, so a subscriber that is still being discovered misses nothing. The parameters are
read-only.

Parameters:
    bag_path (string): The bag to replay (required).
    rate (double): 0 publishes as fast as the executor allows; r in [0.001, 1000] paces the
        frames at r times the recorded speed.
    topics (string[]): The topics to replay; empty: every topic of the bag.
    autostart (bool): Start by itself once wait_for_subscribers are matched; false waits for
        start().
    wait_for_subscribers (int): Subscriptions (over all publishers) to wait for before the
        first frame.
"""

from __future__ import annotations

import importlib
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock as ClockMsg

from exo_bag.reader import read_messages
from exo_core.config import RATE_RANGE, check_rate
from exo_core.errors import BagError, ExoError, ParameterError
from exo_core.ros.entry import init_or_exit, keep_dds_local, spin
from exo_core.ros.messages import LOCKSTEP_QOS, stamp_from_ns
from exo_core.ros.params import Kind, declare_typed, docstring_entries
from exo_core.ros.quiet import QuietAtShutdown

FRAME_PERIOD_S = 0.0002  # s, timer tick of the as-fast-as-possible mode
SETTLE_S = 0.5  # s, wall time given to subscribers after the last frame
_DOCS = docstring_entries(__doc__, "Parameters")


def message_class(type_name: str) -> Any:
    """The Python class of ``pkg/msg/Type``."""
    try:
        pkg, kind, name = type_name.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError):
        raise BagError(f"message type {type_name!r} is not installed") from None


class ReplayNode(QuietAtShutdown, Node):
    """Publishes the frames of one bag; ``done`` once the last frame is out."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("replay", **kwargs)
        path = Path(self._declare("bag_path", Kind.STRING, ""))
        self.rate: float = self._declare("rate", Kind.DOUBLE, 0.0, (0.0, RATE_RANGE[1]))
        check_rate("rate", self.rate)  # 1e-9 would take twelve days a step
        only = {t for t in self._declare("topics", Kind.STRING_ARRAY, ()) if t}
        self.autostart: bool = self._declare("autostart", Kind.BOOL, True)
        self.wait_for: int = self._declare("wait_for_subscribers", Kind.INTEGER, 0, (0, math.inf))
        self.started = False
        if not path.name:
            raise ParameterError("bag_path", "", "is required (the bag to replay)")
        self.frames: list[tuple[int, list[tuple[str, bytes]]]] = []
        types: dict[str, str] = {}
        for m in read_messages(path):
            if only and m.topic not in only:
                continue
            types[m.topic] = m.type_name
            if not self.frames or self.frames[-1][0] != m.log_time_ns:
                self.frames.append((m.log_time_ns, []))
            self.frames[-1][1].append((m.topic, m.data))
        self.synth_clock = "/clock" not in types
        if self.synth_clock:
            types["/clock"] = "rosgraph_msgs/msg/Clock"
        self.publishers_by_topic = {
            t: self.create_publisher(message_class(n), t, LOCKSTEP_QOS) for t, n in types.items()
        }
        self.published = dict.fromkeys(types, 0)
        self.done = not self.frames
        self._next = 0
        self._wall0: float | None = None
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(FRAME_PERIOD_S, self._tick, clock=steady)

    def _declare(
        self,
        name: str,
        kind: Parameter.Type,
        default: object,
        bounds: tuple[float, float] | None = None,
    ) -> Any:
        """Declare one read-only parameter, described by the module docstring."""
        try:
            return declare_typed(self, name, kind, default, _DOCS[name], bounds=bounds)
        except ExoError:
            raise

    def start(self) -> None:
        """Begin publishing (``autostart`` does it once ``wait_for_subscribers`` are matched)."""
        self.started = True

    def _tick(self) -> None:
        if self.done:
            return
        if not self.started:
            matched = sum(p.get_subscription_count() for p in self.publishers_by_topic.values())
            if not (self.autostart and matched >= self.wait_for):
                return
            self.started = True
        t_ns, batch = self.frames[self._next]
        if self.rate > 0.0:
            now = time.monotonic()
            if self._wall0 is None:
                self._wall0 = now
            due = self._wall0 + (t_ns - self.frames[0][0]) * 1e-9 / self.rate
            if now < due:
                return
        if self.synth_clock:
            self.publishers_by_topic["/clock"].publish(
                serialize_message(ClockMsg(clock=stamp_from_ns(t_ns)))
            )
            self.published["/clock"] += 1
        for topic, data in batch:
            self.publishers_by_topic[topic].publish(data)
            self.published[topic] += 1
        self._next += 1
        self.done = self._next >= len(self.frames)


def replay_bag(
    path: Path, rate: float = 0.0, topics: Sequence[str] | None = None
) -> dict[str, int]:
    """Replay ``path`` in this process (own context) and return the count per topic."""
    keep_dds_local("replay")
    context = rclpy.Context()
    rclpy.init(context=context)
    node = None
    executor = None
    try:
        node = ReplayNode(
            context=context,
            parameter_overrides=[
                Parameter("bag_path", value=str(path)),
                Parameter("rate", value=float(rate)),
                Parameter("topics", Parameter.Type.STRING_ARRAY, list(topics or ())),
            ],
        )
        executor = EventsExecutor(context=context)
        executor.add_node(node)
        while not node.done:
            executor.spin_once(timeout_sec=0.1)
        end = time.monotonic() + SETTLE_S
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        return dict(node.published)
    finally:
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        context.try_shutdown()


def main(args: list[str] | None = None) -> None:
    """``ros2 run exo_bag replay``."""
    init_or_exit("replay", args, help_text=__doc__)
    try:
        node = ReplayNode()
    except (ExoError, OSError) as err:
        print(f"replay: {err}", file=sys.stderr)
        rclpy.try_shutdown()
        raise SystemExit(2) from None
    try:
        spin(node, until=lambda: node.done)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
