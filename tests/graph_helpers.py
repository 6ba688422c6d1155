"""Small helpers for tests that spin nodes in-process."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any


def spin_until(executor: Any, condition: Callable[[], bool], timeout_s: float = 60.0) -> None:
    """Spin until ``condition()``; fail (not assert on time) if it never holds."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached while spinning")
        executor.spin_once(timeout_sec=0.01)
