"""``HeldPublisher``: the first messages wait for the expected matches, then go out in order."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import serialize_message
from std_msgs.msg import String

from exo_core.ros.held import HeldPublisher
from exo_core.ros.messages import LOCKSTEP_QOS, raw_publish


@pytest.fixture
def node() -> Iterator[Node]:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=1 + (os.getpid() + 7) % 100)
    made = Node("held_probe", context=context, start_parameter_services=False)
    yield made
    made.destroy_node()
    context.try_shutdown()


def _spin_until(node: Node, done: Callable[[], bool], limit: int = 2000) -> None:
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    for _ in range(limit):
        if done():
            break
        executor.spin_once(timeout_sec=0.01)
    executor.remove_node(node)


def test_messages_wait_for_the_subscription_then_arrive_in_order(node: Node) -> None:
    pub = node.create_publisher(String, "/held_topic", LOCKSTEP_QOS)
    held = HeldPublisher(node, pub, expected=1)
    for text in ("a", "b", "c"):
        held.publish(String(data=text))
    assert not held.open and held.held == 3  # nobody has subscribed: nothing is lost either
    got: list[str] = []
    node.create_subscription(String, "/held_topic", lambda m: got.append(m.data), LOCKSTEP_QOS)
    _spin_until(node, lambda: len(got) == 3)
    assert held.open and held.held == 0
    held.publish(String(data="d"))  # open: at once
    _spin_until(node, lambda: len(got) == 4)
    assert got == ["a", "b", "c", "d"]
    assert held.dropped == 0


def test_no_expected_subscription_opens_at_once(node: Node) -> None:
    pub = node.create_publisher(String, "/held_none", LOCKSTEP_QOS)
    held = HeldPublisher(node, pub, expected=0)
    held.publish(String(data="x"))
    assert held.open and held.held == 0


def test_serialized_messages_go_out_as_they_are_and_objects_still_do(node: Node) -> None:
    """An open hold sends bytes through ``raw_publish`` and a message object as rclpy does."""
    pub = node.create_publisher(String, "/held_raw", LOCKSTEP_QOS)
    held = HeldPublisher(node, pub, expected=0)
    got: list[bytes] = []
    node.create_subscription(String, "/held_raw", got.append, LOCKSTEP_QOS, raw=True)
    _spin_until(node, lambda: pub.get_subscription_count() == 1)
    data = serialize_message(String(data="serialized"))
    held.publish(data)
    held.publish(String(data="object"))
    _spin_until(node, lambda: len(got) == 2)
    assert got[0] == data
    assert got[1] == serialize_message(String(data="object"))


def test_raw_publish_is_the_handles_and_falls_back_to_publish(node: Node) -> None:
    pub = node.create_publisher(String, "/held_raw_fallback", LOCKSTEP_QOS)
    assert raw_publish(pub) == pub.handle.publish_raw

    class Bare:  # a publisher whose handle has no publish_raw (another rclpy)
        handle = object()

        def publish(self, msg: bytes) -> None: ...

    bare = Bare()
    assert raw_publish(bare) == bare.publish  # type: ignore[arg-type]
