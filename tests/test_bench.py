"""``exo bench`` reports every figure (a smoke test: numbers are measured, never asserted)."""

from __future__ import annotations

import pytest

from exo_bringup.bench import run_bench
from exo_controllers.config import ControllerConfig
from exo_plant.config import PlantConfig

COMPILED = "headless compiled (the tuners' kernels), one scenario"


@pytest.mark.parametrize(
    ("plant", "controller"),
    [
        (PlantConfig(duration_s=0.02), ControllerConfig.of()),
        (
            PlantConfig(model="prosthesis3", control_period_s=5e-5, duration_s=0.005),
            ControllerConfig.of(controller="impedance", model="prosthesis3", control_period_s=5e-5),
        ),
    ],
)
def test_bench_reports_the_compiled_paths(plant: PlantConfig, controller: ControllerConfig) -> None:
    report = run_bench(plant, controller, repeats=1)
    assert isinstance(report[COMPILED], float) and report[COMPILED] > 0.0
    batched = [k for k in report if k.startswith("headless batched")]
    assert len(batched) == 1 and isinstance(report[batched[0]], float)
    assert report["graph real-time factor, no recorder"] > 0.0
