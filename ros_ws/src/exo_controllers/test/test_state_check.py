"""A state a controller cannot use is refused by reason, never turned into an effort."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.pid import PidLaw
from exo_controllers.state_check import REASONS, STATE_LIMIT, Refusal, usable_state
from exo_core.errors import ParameterError

NAMES = ("a", "b", "c", "d")
Q = np.array([0.1, 0.2, 0.3, 0.4])


def _reason(result: object) -> str:
    assert isinstance(result, Refusal), result
    assert result.reason in REASONS
    return result.reason


@pytest.mark.parametrize("n", [0, 3, 6])
def test_arrays_that_do_not_match_the_names(n: int) -> None:
    assert _reason(usable_state(NAMES, np.zeros(n), np.zeros(4), NAMES)) == "lengths"
    assert _reason(usable_state(NAMES, np.zeros(4), np.zeros(n), NAMES)) == "lengths"


def test_names_in_another_order_are_reordered_and_wrong_ones_refused() -> None:
    q, qd = usable_state(("d", "c", "b", "a"), Q[::-1], 2 * Q[::-1], NAMES)  # type: ignore[misc]
    assert q.tolist() == Q.tolist() and qd.tolist() == (2 * Q).tolist()
    assert _reason(usable_state(("b", "a"), Q[:2], Q[:2], NAMES)) == "names"
    assert _reason(usable_state(("a", "a", "c", "d"), Q, Q, NAMES)) == "names"
    assert _reason(usable_state(("a", "b", "c", "x"), Q, Q, NAMES)) == "names"


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e300, -2 * STATE_LIMIT])
def test_non_finite_or_absurd_values(bad: float) -> None:
    for which in range(2):
        arrays = [Q.copy(), Q.copy()]
        arrays[which][2] = bad
        reason = _reason(usable_state(NAMES, arrays[0], arrays[1], NAMES))
        assert reason == ("non_finite" if not math.isfinite(bad) else "out_of_range")


def test_a_usable_state_passes_unchanged() -> None:
    q, qd = usable_state(NAMES, Q, -Q, NAMES)  # type: ignore[misc]
    assert q is Q and qd.tolist() == (-Q).tolist()


def test_pid_never_keeps_a_non_finite_integral() -> None:
    law = build_law(ControllerConfig.of("pid"))
    assert isinstance(law, PidLaw)
    q0, qd0, _ = law.reference_at(0)
    law.command(0, q0 + 0.01, qd0)
    law.command(1_000_000, q0 + 0.01, qd0)
    before = law.integral.copy()
    bad = q0.copy()
    bad[1] = math.nan
    assert not np.isfinite(law.command(2_000_000, bad, qd0)).any()
    assert law.integral.tolist() == before.tolist()
    assert np.isfinite(law.command(3_000_000, q0, qd0)).all()


@pytest.mark.parametrize(
    "law, key, value",
    [
        ("lqr", "nodes", 100_000_000),
        ("periodic_lqr", "cycle_nodes", 10**7),
        ("lqr", "phases", 10**6),
    ],
)
def test_sizes_have_bounds(law: str, key: str, value: int) -> None:
    model = "walker9" if law == "periodic_lqr" else "ssp4"
    with pytest.raises(ParameterError, match=rf"'{key}' = {value}: must be within \[.*, 10000\]"):
        ControllerConfig.of(law, model=model, **{key: value})


def test_a_table_past_its_bound_is_refused_not_allocated() -> None:
    with pytest.raises(ParameterError, match=r"control_period_s.*at most 5000000"):
        build_law(ControllerConfig.of("pd", phases=100, control_period_s=1e-6))
