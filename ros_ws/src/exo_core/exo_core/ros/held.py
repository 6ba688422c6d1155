"""A publisher that holds its first messages until it has matched the subscriptions it expects.

Why: DDS discovery is asymmetric. A subscription in another process (the recorder's, in its own
process) can have matched a controller's publisher while the publisher has not yet matched the
subscription; what the publisher sends in between never reaches that subscription (volatile
durability), and the bag lost the first commands of a run (step 0's command in 5 of 8 short runs,
measured with the plant waiting for the recorder's own report of its matches). Only the
publishing side can see its own matches (``Publisher.get_subscription_count``), so the
publishing node holds: its messages wait, in order, until the publisher has matched
``expected`` subscriptions, then go out, and from then on every message goes out at once. The
plant waits for the answer as it waits for any answer (lockstep), so nothing changes but the
wall time of step 0.

The hold is checked on a steady-clock timer (``CHECK_PERIOD_S``) that exists only while
something is held. A node whose subscriptions never come holds its messages for ever, keeping
the latest ``MAX_HELD`` and saying once (a log line) what it waits for.
"""

from __future__ import annotations

from collections import deque
from typing import Final

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.timer import Timer

from exo_core.ros.messages import raw_publish

CHECK_PERIOD_S: Final = 0.001
"""Wall s between two looks at the publisher's matches while messages are held."""
MAX_HELD: Final = 1000
"""Messages held at most (the lockstep queues' depth); older ones are dropped, and counted."""


class HeldPublisher:
    """``publisher`` behind a hold until it has matched ``expected`` subscriptions (docstring).

    Args:
        node: The node that owns ``publisher`` (its timer and logger).
        publisher: Where the messages go.
        expected: The subscriptions to have matched first; 0 opens at once.
    """

    def __init__(self, node: Node, publisher: Publisher, expected: int) -> None:
        self._node = node
        self._publisher = publisher
        self._raw = raw_publish(publisher)  # serialized messages, straight to rclpy's handle
        self._expected = expected
        self._open = expected <= 0
        self._held: deque[object] = deque(maxlen=MAX_HELD)
        self._timer: Timer | None = None
        self.dropped = 0
        """Held messages dropped because more than ``MAX_HELD`` were waiting."""

    @property
    def open(self) -> bool:
        """Whether messages go out at once (the expected subscriptions have matched)."""
        return self._open

    @property
    def held(self) -> int:
        """Messages waiting for the match."""
        return len(self._held)

    def publish(self, msg: object) -> None:
        """Publish ``msg`` (a message or its serialized bytes) now, or once matched, in order."""
        if self._open:  # every message after the first ones: nothing else to do
            if type(msg) is bytes:
                self._raw(msg)
            else:
                self._publisher.publish(msg)
            return
        if self._matched():
            self._release()
            self._publisher.publish(msg)
            return
        if len(self._held) == MAX_HELD:
            self.dropped += 1
        self._held.append(msg)
        if self._timer is None:
            self._node.get_logger().info(
                f"holding {self._publisher.topic_name} until it has matched {self._expected} "
                f"subscription(s) (it has {self._publisher.get_subscription_count()})"
            )
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self._timer = self._node.create_timer(CHECK_PERIOD_S, self._on_check, clock=steady)

    def _matched(self) -> bool:
        return self._publisher.get_subscription_count() >= self._expected

    def _on_check(self) -> None:
        if self._matched():
            self._release()

    def _release(self) -> None:
        """Open for good: send what is held, in order, and stop looking (once)."""
        self._open = True
        while self._held:
            self._publisher.publish(self._held.popleft())
        if self._timer is not None:
            self._timer.cancel()  # not destroyed: this may be its own callback
