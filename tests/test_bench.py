"""``exo bench`` reports every figure (a smoke test: numbers are measured, never asserted)."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pytest

from exo_bag.reader import read_messages
from exo_bringup.bench import contract_messages, run_bench
from exo_bringup.cli import main
from exo_bringup.graph import run_graph
from exo_controllers.config import ControllerConfig
from exo_plant.config import PlantConfig

KEYS = {  # the stable keys of exo bench --json, with their units
    "scenario", "model", "controller", "control_rate_hz", "simulated_s", "steps", "integrator",
    "headless_rtf", "headless_loop_rtf", "headless_compiled_rtf", "batch_size",
    "headless_batched_rtf", "design_ms", "graph_rtf", "graph_recorded_rtf",
    "recorder_overhead_pct", "graph_recorder_process_rtf", "recorder_process_overhead_pct",
    "dynamics_step_us", "law_step_us", "messaging_step_us", "graph_step_us",
    "floor_round_trip_us", "graph_step_floor_multiple", "floor_loop_round_trip_us",
    "graph_step_loop_floor_multiple", "contract_floor_round_trip_us",
    "graph_step_contract_floor_multiple", "graph_recorded_step_us",
    "graph_recorded_step_floor_multiple", "graph_recorded_step_loop_floor_multiple", "repeats",
    "numpy_version", "numpy_disabled_cpu_features", "cpu",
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
    assert isinstance(report["floor_loop_round_trip_us"], float)
    assert report["floor_loop_round_trip_us"] > 0.0
    assert report["graph_recorded_step_loop_floor_multiple"] > 0.0
    assert isinstance(report["contract_floor_round_trip_us"], float)
    assert report["graph_step_contract_floor_multiple"] > 0.0
    assert report["numpy_disabled_cpu_features"] == "X86_V4 AVX512_ICL AVX512_SPR"  # conftest's
    assert isinstance(report["cpu"], str) and report["cpu"]


@pytest.mark.parametrize(
    ("plant", "controller"),
    [
        (PlantConfig(duration_s=0.01), ControllerConfig.of()),
        (
            PlantConfig(model="prosthesis3", control_period_s=5e-5, duration_s=0.001),
            ControllerConfig.of(controller="impedance", model="prosthesis3", control_period_s=5e-5),
        ),
    ],
    ids=["ssp4", "prosthesis3"],
)
def test_the_contract_floor_publishes_what_the_plant_publishes_every_step(
    tmp_path: Path, plant: PlantConfig, controller: ControllerConfig
) -> None:
    """The floor's other messages are the plant's other topics of every step, of their types:
    in a recorded run, the topics with one message per state besides the state and the
    command. The impedance law's controller takes ``/ground_reaction``, and so does the
    floor's."""
    bag = tmp_path / "run.mcap"
    run_graph(plant, controller, bag)
    counts = Counter(m.topic for m in read_messages(bag))
    types = {m.topic: type(m.msg).__name__ for m in read_messages(bag)}
    steps = counts["/joint_states"]
    every_step = {t for t, n in counts.items() if n == steps} - {"/joint_states", "/joint_commands"}
    messages = contract_messages(plant, controller)
    assert {m.topic for m in messages} == every_step and len(messages) == len(every_step)
    assert all(m.message_type.__name__ == types[m.topic] for m in messages)
    assert [m.topic for m in messages if m.taken] == (
        ["/ground_reaction"] if plant.model == "prosthesis3" else []
    )


def test_bench_json_prints_the_stable_keys(capfd: pytest.CaptureFixture[str]) -> None:
    """``exo bench --json``: one object of the keys above (numbers, strings, null)."""
    assert main(["bench", "--duration", "0.02", "--repeats", "1", "--json"]) == 0
    assert set(json.loads(capfd.readouterr().out)) == KEYS


def test_bench_mujoco_refuses_another_model_and_a_missing_mujoco_in_one_line(
    capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """mujoco is not a dependency: without it ``--mujoco`` is one line before any timing."""
    import sys

    assert main(["bench", "--model", "ssp4", "--mujoco"]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert err == ["exo bench: --mujoco times walker9's segments in MuJoCo, not ssp4"]
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    assert main(["bench", "--model", "walker9", "--mujoco"]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mujoco is not importable" in err[0], err


def test_the_mujoco_walker_has_walker9s_segments_and_contact_points() -> None:
    """The MJCF (read as XML, no mujoco needed): 75 kg in 7 bodies, 10 point contacts."""
    import xml.etree.ElementTree as ET

    from exo_bringup.bench_mujoco import walker9_mjcf
    from exo_plant.models.walker9 import CONTACT_POINT_NAMES, JOINT_NAMES, Walker9Params

    root = ET.fromstring(walker9_mjcf())
    masses = [float(i.get("mass", 0)) for i in root.iter("inertial")]
    assert len(masses) == 7
    p = Walker9Params.from_yaml()
    total = p.trunk.mass_kg + 2.0 * (p.thigh.mass_kg + p.shank.mass_kg + p.foot.mass_kg)
    assert sum(masses) == pytest.approx(total, rel=1e-12)
    spheres = [g.get("name") for g in root.iter("geom") if g.get("type") == "sphere"]
    assert sorted(spheres) == sorted(CONTACT_POINT_NAMES)
    assert [j.get("name") for j in root.iter("joint")] == [
        "hip_x", "hip_y", "trunk", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l"
    ] == list(JOINT_NAMES)  # fmt: skip
    assert root.find("option").get("integrator") == "implicitfast"  # type: ignore[union-attr]
