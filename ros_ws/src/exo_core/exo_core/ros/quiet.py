"""A node whose callbacks end quietly when its context goes down under them (SIGINT, SIGTERM).

rclpy's signal handlers shut the context down from another thread while a callback may be
running; the callback's next ``publish`` then raises ``Failed to publish: publisher's context is
invalid``. rclpy's default executor let that exception out of ``spin``, where the executables
(``exo_core.ros.entry.run_node``) took it for the end it is; the EventsExecutor, which every
node now spins on, first logs it as FATAL with its traceback (a new user's trial, 2026-12-23).
So the nodes' own callbacks are wrapped: an exception raised once the context is no longer ok
ends the callback silently, and any other exception goes on as before.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.node import Node


class QuietAtShutdown(Node):
    """Mixin, before ``Node`` or ``LifecycleNode``: callbacks quiet at shutdown.

    Subscriptions' and timers' callbacks are wrapped by ``quiet_at_shutdown``.
    """

    def create_subscription(
        self, msg_type: Any, topic: str, callback: Callable[..., Any], *args: Any, **kwargs: Any
    ) -> Any:
        """``Node.create_subscription`` with ``callback`` quiet at shutdown."""
        return super().create_subscription(
            msg_type, topic, quiet_at_shutdown(self, callback), *args, **kwargs
        )

    def create_timer(
        self,
        timer_period_sec: float,
        callback: Callable[..., Any],
        *args: Any,
        **kwargs: Any,
    ) -> Any:
        """``Node.create_timer`` with ``callback`` quiet at shutdown."""
        return super().create_timer(
            timer_period_sec, quiet_at_shutdown(self, callback), *args, **kwargs
        )


def quiet_at_shutdown(node: Node, callback: Callable[..., Any]) -> Callable[..., Any]:
    """``callback``, returning None instead of raising once ``node``'s context is shut down."""
    context = node.context

    def run(*args: Any) -> Any:
        try:
            return callback(*args)
        except Exception:
            if context.ok():
                raise  # a real error of the node's
            return None  # the context went down under the callback: the end, not an error

    return run
