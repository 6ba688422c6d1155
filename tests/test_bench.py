"""``exo bench`` reports every figure (a smoke test: numbers are measured, never asserted)."""

from __future__ import annotations

import json

import pytest

from exo_bringup.bench import run_bench
from exo_bringup.cli import main
from exo_controllers.config import ControllerConfig
from exo_plant.config import PlantConfig

KEYS = {  # the stable keys of exo bench --json, with their units
    "scenario", "model", "controller", "control_rate_hz", "simulated_s", "steps", "integrator",
    "headless_rtf", "headless_loop_rtf", "headless_compiled_rtf", "batch_size",
    "headless_batched_rtf", "design_ms", "graph_rtf", "graph_recorded_rtf",
    "recorder_overhead_pct", "graph_recorder_process_rtf", "recorder_process_overhead_pct",
    "dynamics_step_us", "law_step_us", "messaging_step_us", "graph_step_us",
    "floor_round_trip_us", "graph_step_floor_multiple", "repeats", "numpy_version",
}  # fmt: skip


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
    figures = run_bench(plant, controller, repeats=1)
    report = {f.key: f.value for f in figures}
    assert set(report) == KEYS and len(figures) == len(KEYS)
    assert isinstance(report["headless_compiled_rtf"], float)
    assert report["headless_compiled_rtf"] > 0.0
    assert isinstance(report["headless_batched_rtf"], float)
    assert isinstance(report["graph_rtf"], float) and report["graph_rtf"] > 0.0
    assert isinstance(report["floor_round_trip_us"], float) and report["floor_round_trip_us"] > 0
    assert report["graph_step_floor_multiple"] > 0.0


def test_bench_json_prints_the_stable_keys(capfd: pytest.CaptureFixture[str]) -> None:
    """``exo bench --json``: one object of the keys above (numbers, strings, null)."""
    assert main(["bench", "--duration", "0.02", "--repeats", "1", "--json"]) == 0
    assert set(json.loads(capfd.readouterr().out)) == KEYS
