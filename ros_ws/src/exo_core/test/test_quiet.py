"""A node's callback that a shutdown cuts short ends quietly; any other error still raises."""

from __future__ import annotations

import os

import pytest
import rclpy

from exo_core.ros.quiet import QuietAtShutdown, quiet_at_shutdown


def test_an_error_after_shutdown_is_the_end_and_before_it_an_error() -> None:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=1 + os.getpid() % 100)
    node = QuietAtShutdown("quiet_probe", context=context, start_parameter_services=False)

    def publishes() -> str:
        raise RuntimeError("Failed to publish: publisher's context is invalid")

    callback = quiet_at_shutdown(node, publishes)
    with pytest.raises(RuntimeError):
        callback()  # the context is fine: a real error
    timer = node.create_timer(10.0, publishes)
    context.try_shutdown()
    assert callback() is None
    assert timer.callback() is None  # the node's own timers are wrapped too
    node.destroy_node()
