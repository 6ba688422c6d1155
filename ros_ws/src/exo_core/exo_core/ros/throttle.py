"""Log lines at most once a period, decided before rclpy's logger is called at all.

rclpy's own ``throttle_duration_sec`` finds its caller's frame with ``inspect`` on every call,
logged or not: 950 us a call, measured (cProfile of the plant's ``_on_command`` on undecodable
bytes). A flood of bad messages then costs the node about 1 ms each in its callback, and good
answers wait behind them. This check costs a clock read.
"""

from __future__ import annotations

import time


class Throttle:
    """``due()`` is True at most once every ``period_s`` of wall time (the first call is)."""

    def __init__(self, period_s: float = 1.0) -> None:
        self.period_s = period_s
        self._next = -float("inf")

    def due(self) -> bool:
        """Whether a line may go out now; if so, the next may not before ``period_s``."""
        now = time.monotonic()
        if now < self._next:
            return False
        self._next = now + self.period_s
        return True


class Throttles:
    """One ``Throttle`` per key (a fault's reason): a flood of one kind hides no other kind."""

    def __init__(self, period_s: float = 1.0) -> None:
        self.period_s = period_s
        self._by_key: dict[str, Throttle] = {}

    def due(self, key: str) -> bool:
        """Whether a line about ``key`` may go out now (``Throttle.due`` of that key's)."""
        throttle = self._by_key.get(key)
        if throttle is None:
            throttle = self._by_key[key] = Throttle(self.period_s)
        return throttle.due()
