"""Batched prosthesis walks score as single walks do."""

from __future__ import annotations

from dataclasses import asdict, replace

import pytest

from exo_controllers.config import IMPEDANCE_PRESETS, ControllerConfig
from exo_plant.scenario import PlantConfig
from exo_tuner.errors import ExoTunerError
from exo_tuner.scoring.prosthesis import score_prosthesis, series_from_trajectory
from exo_tuner.sim.headless import simulate
from exo_tuner.sim.prosthesis_batch import simulate_many

PLANT = PlantConfig(
    model="prosthesis3",
    control_period_s=5e-5,
    duration_s=0.05,
    initial_offset_std_rad=0.0,
    sensor_noise_std_rad=0.0,
)
PRESETS = ("high", "low", "p3")


def test_batched_scores_equal_single_walks() -> None:
    many = simulate_many(PLANT, [IMPEDANCE_PRESETS[p] for p in PRESETS])
    for name, batched in zip(PRESETS, many, strict=True):
        ctrl = ControllerConfig(
            controller="impedance",
            model="prosthesis3",
            control_period_s=5e-5,
            impedance_preset=name,
        )
        single = score_prosthesis(series_from_trajectory(simulate(PLANT, ctrl)))
        for key, value in asdict(single).items():
            assert asdict(batched)[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_the_batch_refuses_what_it_does_not_model() -> None:
    with pytest.raises(ExoTunerError, match="exact sensors"):
        simulate_many(replace(PLANT, sensor_noise_std_rad=1e-3), [IMPEDANCE_PRESETS["high"]])
    mixed = [IMPEDANCE_PRESETS["high"], replace(IMPEDANCE_PRESETS["low"], compensator_a=-10.0)]
    with pytest.raises(ExoTunerError, match="Table II"):
        simulate_many(PLANT, mixed)
    with pytest.raises(ExoTunerError, match="prosthesis3"):
        simulate_many(PlantConfig(), [IMPEDANCE_PRESETS["high"]])
    assert simulate_many(PLANT, []) == []
