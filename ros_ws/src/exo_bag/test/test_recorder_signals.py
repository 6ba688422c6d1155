"""The recorder's signal handler takes no lock: a signal inside ``rclpy.ok()`` cannot hang it.

CI, 2026-12-17: a SIGINT that came while the recorder's loop was inside ``rclpy.ok()`` (which
holds rclpy's global context lock and the context's own plain ``threading.Lock``) ran a handler
that called ``try_shutdown``, which takes the same locks: the recorder hung until it was killed.
Python runs handlers in the main thread between bytecodes, so this is what happens when the
handler runs with those locks held by the code it interrupted.
"""

from __future__ import annotations

import signal
import threading

import rclpy
from rclpy import utilities

from exo_bag.nodes import recorder_node


def test_the_handler_returns_while_rclpy_holds_its_context_locks() -> None:
    context = rclpy.context.Context()
    context.init(args=["--ros-args"])
    try:
        returned = threading.Event()

        def interrupted() -> None:
            recorder_node._request_shutdown(signal.SIGINT, None)
            returned.set()

        with utilities.g_context_lock, context._lock:  # the locks rclpy.ok() holds
            runner = threading.Thread(target=interrupted, daemon=True)
            runner.start()
            runner.join(timeout=30.0)  # a liveness bound: a lock taken here never returns
            assert returned.is_set(), "the signal handler waits for a lock rclpy.ok() holds"
        assert recorder_node._stop_signals[-1] == signal.SIGINT
    finally:
        recorder_node._stop_signals.clear()
        context.try_shutdown()
