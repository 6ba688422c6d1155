"""The optimal gaits (the project's, the original) as walker9 references: symmetry, periodicity,
smoothness."""

from __future__ import annotations

import numpy as np
import pytest

from exo_core.errors import ParameterError
from exo_plant.gaits import GAIT_NAMES
from exo_plant.models.walker9 import Walker9Model
from exo_plant.references.walker9 import HALF_CYCLE_S, SPEED_M_S, Walker9Reference, _half_cycle

GAITS = pytest.mark.parametrize("gait", GAIT_NAMES)


@GAITS
def test_passes_through_the_published_nodes(gait: str) -> None:
    q_half, qd_half, _ = _half_cycle(gait)
    ref = Walker9Reference(gait=gait)
    t = np.arange(len(q_half)) * (HALF_CYCLE_S / len(q_half))
    sample = ref.sample_many(t)
    assert np.abs(sample.q - q_half).max() < 1e-12
    # The stored reading is at the collocation's states, rates included; the spline reading's
    # rates are the spline's slope, which differs from them (issue 16: up to 10.2 rad/s on the
    # project's 50 nodes; less on the original's 400).
    gap = np.abs(sample.qd - qd_half).max()
    if not gait.endswith("_spline"):
        assert gap < 1e-9
    else:
        assert gap > (10.0 if gait == "project_spline" else 1e-3)


@pytest.mark.parametrize("gait", ["project", "project_spline"])
def test_only_the_stored_states_satisfy_the_dynamics(gait: str) -> None:
    """The collocation's backward Euler residual, ``(qd_i - qd_(i-1)) / h - qdd(q_i, qd_i,
    u_i)``, at the reference's node states: the solver's tolerance for the stored reading; tens
    of rad/s^2 for the spline's, whose rates are not the gait's (Nataraj eq. 4 holds at the
    stored states only). The rates are the positions' backward differences in both files."""
    q_half, qd_half, _ = _half_cycle(gait)
    n = len(q_half)
    h = HALF_CYCLE_S / n
    assert np.abs((q_half[1:] - q_half[:-1]) / h - qd_half[1:]).max() < 1e-9
    ref = Walker9Reference(gait=gait)
    model = Walker9Model()
    t = np.arange(2 * n + 1) * h
    s = ref.sample_many(t)
    u = ref.feedforward_many(t)
    worst = max(
        float(np.abs((s.qd[i] - s.qd[i - 1]) / h - model.acceleration(s.q[i], s.qd[i], u[i])).max())
        for i in range(1, 2 * n + 1)
    )
    if gait.endswith("_spline"):
        assert worst > 10.0
    else:
        assert worst < 1e-6


@GAITS
def test_the_rate_is_the_derivative_of_the_position_between_nodes(gait: str) -> None:
    ref = Walker9Reference(gait=gait)
    h = 1e-6
    t = np.linspace(0.003, 1.13, 29)  # between nodes, across both halves
    a, b, c = ref.sample_many(t - h), ref.sample_many(t + h), ref.sample_many(t)
    assert np.allclose((b.q - a.q) / (2 * h), c.qd, atol=1e-5)


@GAITS
def test_second_half_is_the_mirror_image(gait: str) -> None:
    ref = Walker9Reference(gait=gait)
    t = np.linspace(0.0, HALF_CYCLE_S, 37)
    a, b = ref.sample_many(t).q, ref.sample_many(t + HALF_CYCLE_S).q
    assert np.allclose(b[:, 3:6], a[:, 6:9], atol=1e-9) and np.allclose(
        b[:, 6:9], a[:, 3:6], atol=1e-9
    )
    assert np.allclose(b[:, 0] - a[:, 0], SPEED_M_S * HALF_CYCLE_S, atol=1e-9)


@GAITS
def test_continuous_and_walking_forward_across_cycles(gait: str) -> None:
    ref = Walker9Reference(n_phases=2, gait=gait)
    period = ref.phase_duration_s
    eps = 1e-7
    before, after = ref.sample(period - eps), ref.sample(period + eps)
    assert np.allclose(before.q, after.q, atol=1e-5) and np.allclose(before.qd, after.qd, atol=1e-4)
    forward = ref.sample(period).q[0] - ref.sample(0.0).q[0]
    assert forward == pytest.approx(SPEED_M_S * period, abs=1e-9)
    h = 1e-6
    for t in (0.1, 0.7, 1.5):
        a, b, c = ref.sample(t - h), ref.sample(t + h), ref.sample(t)
        assert np.allclose((b.q - a.q) / (2 * h), c.qd, atol=1e-5)


@GAITS
def test_feet_on_the_ground_and_torques_mirrored(gait: str) -> None:
    ref = Walker9Reference(gait=gait)
    model = Walker9Model()
    s = ref.sample(0.0)
    heights = model.contact_point_positions(s.q)[:, 1]
    assert heights.min() > -0.03  # the soft contact: 2.5 cm at the toe carries most of the weight
    grf = model.ground_reaction(s.q, s.qd)
    weight = model.total_mass_kg * 9.81
    assert 0.5 * weight < grf[1] + grf[4] < 2.0 * weight
    u = ref.feedforward_many(np.array([0.2, 0.2 + HALF_CYCLE_S]))
    assert np.allclose(u[1, :3], u[0, 3:], atol=1e-6)


def test_invalid_phases() -> None:
    with pytest.raises(ParameterError, match="phases"):
        Walker9Reference(n_phases=0)
    with pytest.raises(ParameterError, match="gait"):
        Walker9Reference(gait="mine")
