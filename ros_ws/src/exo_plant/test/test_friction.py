"""The shape of the joint friction model (eqs 44-46)."""

from __future__ import annotations

import numpy as np
import pytest

from exo_core.errors import ParameterError
from exo_plant.friction import StribeckFriction

PEAKS = np.array([100.0, 40.0, 5.0])
F = StribeckFriction.from_peak_torques(PEAKS)  # the paper's f, fractions and w_brk


def test_odd_in_velocity_and_zero_at_rest() -> None:
    w = np.linspace(-2.0, 2.0, 41)[:, np.newaxis] * np.ones(3)
    assert np.allclose(F.torque(w), -F.torque(-w), atol=1e-15)
    assert np.array_equal(F.torque(np.zeros(3)), np.zeros(3))


def test_breakaway_peak_where_the_paper_puts_it() -> None:
    w_brk = 0.01
    assert np.allclose(F.torque(np.full(3, w_brk)), 0.15 * PEAKS + 0.1 * w_brk, rtol=1e-8)
    # ...and it is the maximum of the low-velocity hump
    w = np.linspace(0.0, 0.05, 5001)[:, np.newaxis] * np.ones(3)
    peak_at = w[np.argmax(F.torque(w) - 0.1 * w, axis=0), 0]
    assert np.allclose(peak_at, w_brk, atol=1e-5)


def test_asymptote_is_coulomb_plus_viscous() -> None:
    for w in (0.5, 3.0, -7.0):
        expected = 0.1 * PEAKS * np.sign(w) + 0.1 * w
        assert np.allclose(F.torque(np.full(3, w)), expected, rtol=1e-12, atol=1e-12)


def test_smooth_through_zero() -> None:
    h = 1e-7
    slope = (F.torque(np.full(3, h)) - F.torque(np.full(3, -h))) / (2 * h)
    w_st, w_c = np.sqrt(2) * 0.01, 0.001
    expected = np.sqrt(2 * np.e) * 0.05 * PEAKS / w_st + 0.1 * PEAKS / w_c + 0.1
    assert np.allclose(slope, expected, rtol=1e-6)


@pytest.mark.parametrize(
    "field, kwargs",
    [
        ("breakaway_velocity_rad_s", {"breakaway_velocity_rad_s": 0.0}),
        ("breakaway_n_m", {"breakaway_fraction": 0.05}),
        ("viscous_n_m_s", {"viscous_n_m_s": -1.0}),
    ],
)
def test_invalid_parameters_are_named(field: str, kwargs: dict[str, float]) -> None:
    with pytest.raises(ParameterError, match=field):
        StribeckFriction.from_peak_torques(PEAKS, **kwargs)
