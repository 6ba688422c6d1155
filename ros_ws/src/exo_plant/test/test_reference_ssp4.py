"""The ssp4 reference: where the single support phase is, how it maps Winter's data, smoothness."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exo_core.errors import ParameterError
from exo_plant.references import Ssp4Reference, load_winter
from exo_plant.references.winter import STRIDE_S, FourierSeries


def test_single_support_window_from_ground_reaction() -> None:
    ref = Ssp4Reference()
    # Winter's left vertical GRF: 0.034 BW at 12 %, 0.006 at 14 %, 0 at 48 %, 0.065 at 50 %.
    assert 12.0 < ref.toe_off_pct < 14.0
    assert 48.0 < ref.heel_strike_pct < 50.0
    assert ref.duration_s == pytest.approx((ref.heel_strike_pct - ref.toe_off_pct) / 100 * STRIDE_S)


def test_fourier_fit_reproduces_the_data() -> None:
    gait = load_winter()
    names = ("hip_flexion_l_mean", "knee_angle_l_mean", "ankle_angle_l_mean")
    series = gait.series(names)
    y, _, _ = series.evaluate(gait.t_s)
    data = np.column_stack([gait.columns[n] for n in names])
    # 8 harmonics: max residual 0.011 rad (0.65 deg), far inside the between-subject SD (>0.07 rad).
    assert np.abs(y - data).max() < 0.015


def test_fourier_derivatives_closed_form() -> None:
    s = FourierSeries(2.0, np.array([[0.5], [0.0], [1.0]]))  # 0.5 + sin(pi t)
    y, yd, ydd = s.evaluate(0.3)
    assert y[0] == pytest.approx(0.5 + math.sin(math.pi * 0.3))
    assert yd[0] == pytest.approx(math.pi * math.cos(math.pi * 0.3))
    assert ydd[0] == pytest.approx(-(math.pi**2) * math.sin(math.pi * 0.3))


def test_swing_leg_angles_follow_winter_conventions() -> None:
    ref = Ssp4Reference()
    gait = load_winter()
    t_stride = ref.toe_off_pct / 100 * STRIDE_S + 0.2
    series = gait.series(("hip_flexion_l_mean", "knee_angle_l_mean", "ankle_angle_l_mean"))
    (hip, knee, ankle), _, _ = series.evaluate(t_stride)
    q = ref.sample(0.2).q
    assert q[1] == pytest.approx(hip)
    assert q[2] == pytest.approx(hip + knee)
    assert q[3] == pytest.approx(hip + knee + math.pi / 2 + ankle)


def test_stance_leg_goes_from_behind_to_ahead_of_the_ankle() -> None:
    ref = Ssp4Reference()
    assert ref.sample(0.0).q[0] > 0.0  # hip behind the stance ankle after toe-off
    assert ref.sample(ref.duration_s).q[0] < -0.2  # well ahead before heel strike


def test_derivatives_match_finite_differences() -> None:
    ref = Ssp4Reference()
    h = 1e-6
    for t in np.linspace(0.01, ref.duration_s - 0.01, 7):
        a, b, c = ref.sample(t - h), ref.sample(t + h), ref.sample(t)
        assert np.allclose((b.q - a.q) / (2 * h), c.qd, atol=1e-6)
        assert np.allclose((b.qd - a.qd) / (2 * h), c.qdd, atol=1e-4)


def test_phases_repeat_and_jump() -> None:
    one, three = Ssp4Reference(), Ssp4Reference(n_phases=3)
    assert three.duration_s == pytest.approx(3 * one.duration_s)
    t = 0.123
    assert np.array_equal(three.sample(t + 2 * one.duration_s).q, one.sample(t).q)
    dq, _ = one.phase_jump()
    assert np.allclose(dq, one.sample(0.0).q - one.sample(one.duration_s).q)


def test_invalid_reference_parameters() -> None:
    with pytest.raises(ParameterError, match="phases"):
        Ssp4Reference(n_phases=0)
    with pytest.raises(ParameterError, match="harmonics"):
        Ssp4Reference(harmonics=30)
