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

``MainThreadWake`` closes that gap for the time it is entered: Python's C handler writes each
signal's number to a wakeup file descriptor (``signal.set_wakeup_fd``), which this object's
helper thread waits on. The byte wakes the helper, whose taking of the GIL makes the main
thread look at its pending signals and run the handler. No polling, nothing done per signal
beyond a one-byte read. ``exo_core.ros.entry.run_node`` enters it while a node is built.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from types import TracebackType
from typing import Self


class MainThreadWake:
    """While entered (in the main thread), a signal's Python handler runs within milliseconds.

    The previous wakeup file descriptor is restored on leaving. Outside the main thread no
    signal handler or wakeup fd can be installed at all; entering is then a no-op. Not
    reentrant: one ``with`` at a time per object.
    """

    def __init__(self) -> None:
        self._read = self._write = -1
        self._previous = -1
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    def __enter__(self) -> Self:
        if threading.current_thread() is not threading.main_thread():
            return self
        self._read, self._write = os.pipe()
        os.set_blocking(self._write, False)
        self._previous = signal.set_wakeup_fd(self._write, warn_on_full_buffer=False)
        self._thread = threading.Thread(target=self._wake, name="exo-signal-wake", daemon=True)
        self._thread.start()
        return self

    def _wake(self) -> None:
        """Wait without the GIL for a signal's byte; taking the GIL back alerts the main thread."""
        while not self._stop.is_set():
            try:
                if not os.read(self._read, 64):
                    return
            except OSError:
                return

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if self._thread is None:
            return
        signal.set_wakeup_fd(self._previous)
        self._stop.set()
        with contextlib.suppress(BlockingIOError):  # full of signals' bytes: it wakes anyway
            os.write(self._write, b"\0")
        self._thread.join()
        self._thread = None
        os.close(self._read)
        os.close(self._write)
