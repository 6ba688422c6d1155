"""The log throttle: at most one line a period, decided by a clock read alone."""

from __future__ import annotations

import pytest

from exo_core.ros import throttle
from exo_core.ros.throttle import Throttle


def test_a_line_is_due_at_most_once_a_period(monkeypatch: pytest.MonkeyPatch) -> None:
    now = [100.0]
    monkeypatch.setattr(throttle.time, "monotonic", lambda: now[0])
    gate = Throttle(1.0)
    seen = []
    for t in (100.0, 100.1, 100.99, 101.0, 101.5, 102.2, 102.3):
        now[0] = t
        seen.append(gate.due())
    assert seen == [True, False, False, True, False, True, False]
