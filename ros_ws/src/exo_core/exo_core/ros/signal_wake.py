"""A signal taken by any thread reaches the main thread's Python handler at once.

Python runs its signal handlers in the main thread, between two bytecodes, once its
interpreter notices a pending signal. It notices at once only when the signal interrupts the
main thread itself. The kernel may give a signal sent to the process to any of its threads
that does not block it, and after ``rclpy.init`` the process has several (rmw's, Fast DDS's).
For a signal taken by one of them, CPython 3.12 marks the signal pending but does not alert
the main thread's interpreter; the main thread notices only the next time it takes the GIL
back from another thread. A main thread that computes in Python without letting the GIL go
(a controller's design while a node is built) therefore ran on past a SIGTERM or SIGINT, and
stopped only at a second signal. On this 2-core machine under load, four signals of five
were lost that way (a node computing ``while True: sum(range(1000))`` after ``rclpy.init``,
SIGTERM, one busy loop on the same core: 2026-12-24).

``main_thread_wake`` closes that gap for the time it is entered: Python's C handler writes each
signal's number to a wakeup file descriptor (``signal.set_wakeup_fd``), which its
helper thread waits on. The byte wakes the helper, whose taking of the GIL makes the main
thread look at its pending signals and run the handler. No polling, nothing done per signal
beyond a one-byte read. ``exo_core.ros.entry.run_node`` enters it while a node is built.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator


def _wake(read: int) -> None:
    """Wait without the GIL for a signal's byte; taking the GIL back alerts the main thread.

    Ends when the pipe's write end is closed (``main_thread_wake`` on leaving).
    """
    with contextlib.suppress(OSError):
        while os.read(read, 64):
            pass


@contextlib.contextmanager
def main_thread_wake() -> Iterator[None]:
    """While entered (in the main thread), a signal's Python handler runs within milliseconds.

    The previous wakeup file descriptor is restored on leaving. Outside the main thread no
    signal handler or wakeup fd can be installed at all; entering is then a no-op.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    read, write = os.pipe()
    os.set_blocking(write, False)
    previous = signal.set_wakeup_fd(write, warn_on_full_buffer=False)
    thread = threading.Thread(target=_wake, args=(read,), name="exo-signal-wake", daemon=True)
    thread.start()
    try:
        yield
    finally:
        signal.set_wakeup_fd(previous)
        os.close(write)  # the helper's read returns b"": it ends
        thread.join()
        os.close(read)
