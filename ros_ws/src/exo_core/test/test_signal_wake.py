"""``exo_core.ros.signal_wake``: the helper thread lives only while entered, and leaves nothing.

That a signal taken by another thread then reaches the main thread's handler is shown in
``tests/test_hostile_controller.py`` (a signal sent with ``tgkill`` to each of rmw's threads).
"""

from __future__ import annotations

import os
import signal
import threading

from exo_core.ros.signal_wake import main_thread_wake


def test_entered_it_owns_the_wakeup_fd_and_leaving_restores_the_previous_one() -> None:
    before = threading.active_count()
    r, w = os.pipe()
    os.set_blocking(w, False)
    previous = signal.set_wakeup_fd(w)
    try:
        with main_thread_wake():
            current = signal.set_wakeup_fd(-1)
            signal.set_wakeup_fd(current)
            assert current not in (-1, w)  # its own
            assert threading.active_count() == before + 1
        assert signal.set_wakeup_fd(previous) == w  # restored
        assert threading.active_count() == before  # the helper thread has ended
    finally:
        os.close(r)
        os.close(w)


def test_outside_the_main_thread_it_does_nothing() -> None:
    seen: list[int] = []

    def enter() -> None:
        with main_thread_wake():
            seen.append(threading.active_count())

    thread = threading.Thread(target=enter)
    thread.start()
    thread.join()
    assert seen == [2]  # the main thread and this one: no helper
