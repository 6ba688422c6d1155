"""Batched prosthesis walks score as single walks do."""

from __future__ import annotations

from dataclasses import asdict, replace

import pytest

from exo_controllers.config import ControllerConfig
from exo_controllers.settings import IMPEDANCE_PRESETS
from exo_core.errors import EngineError
from exo_plant.config import PlantConfig
from exo_scoring.prosthesis import score_prosthesis, series_from_trajectory
from exo_sim.headless import simulate
from exo_sim.prosthesis_batch import simulate_many

PLANT = PlantConfig(
    model="prosthesis3",
    control_period_s=5e-5,
    duration_s=0.05,
    initial_offset_std_rad=0.0,
    sensor_noise_std_rad=0.0,
)
PRESETS = ("high", "low", "compliant", "p3")


def test_batched_scores_equal_single_walks() -> None:
    # One batch per knot count: low is a spline of 10 knots, the others constants.
    constants = [p for p in PRESETS if len(IMPEDANCE_PRESETS[p].inertia) == 1]
    scores = simulate_many(PLANT, [IMPEDANCE_PRESETS[p] for p in constants])
    many = dict(zip(constants, scores, strict=True))
    many["low"] = simulate_many(PLANT, [IMPEDANCE_PRESETS["low"]])[0]
    for name, batched in many.items():
        ctrl = ControllerConfig.of(
            controller="impedance",
            model="prosthesis3",
            control_period_s=5e-5,
            impedance_preset=name,
        )
        single = score_prosthesis(series_from_trajectory(simulate(PLANT, ctrl)))
        for key, value in asdict(single).items():
            assert asdict(batched)[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_the_batch_refuses_what_it_does_not_model() -> None:
    with pytest.raises(EngineError, match="exact sensors"):
        simulate_many(replace(PLANT, sensor_noise_std_rad=1e-3), [IMPEDANCE_PRESETS["high"]])
    mixed = [IMPEDANCE_PRESETS["high"], replace(IMPEDANCE_PRESETS["p3"], compensator_a=-10.0)]
    with pytest.raises(EngineError, match="Table II"):
        simulate_many(PLANT, mixed)
    with pytest.raises(EngineError, match="prosthesis3"):
        simulate_many(PlantConfig(), [IMPEDANCE_PRESETS["high"]])
    assert simulate_many(PLANT, []) == []


@pytest.mark.parametrize("control_period_s", [5e-5, 2.5e-5])
def test_the_presets_show_the_papers_result_over_a_10_s_walk(control_period_s: float) -> None:
    """High impedance tracks and drains; the low (time-varying) one charges, tracking worse.

    At the paper's 20 kHz and at twice that: the result belongs to the impedance, not to the
    sampling (``rate_converged``).
    """
    walk = replace(PLANT, duration_s=10.0, control_period_s=control_period_s)
    (high,) = simulate_many(walk, [IMPEDANCE_PRESETS["high"]])
    (low,) = simulate_many(walk, [IMPEDANCE_PRESETS["low"]])
    assert high.f1_knee_rms_rad < 5e-4 and high.energy_change_j < -80.0
    assert 0.03 < low.f1_knee_rms_rad < 0.045 and low.energy_change_j > 40.0
    for sc in (high, low):  # a gait, not a collapse: no hyperextension, r3 within its range
        assert sc.f3_hyperextension == 0.0 and sc.r3_saturated_share == 0.0
