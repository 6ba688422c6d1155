"""One scenario, every entry point, the same run (issue 12, parity).

For each model, a scenario file of the papers' (shortened in ``/**``) is run three ways:
``exo sim`` (headless), ``exo run`` (the in-process graph, recorded) and the installed
executables as separate processes, each given the file with ``--params-file`` as ``ros2 run``
would (plus what a user starting processes by hand adds: sim time, and the plant waiting for
the recorder too). The scores are the same, and so is every recorded message of the two bags.
"""

from __future__ import annotations

import contextlib
import io
import json
import signal
import subprocess
import time
from pathlib import Path

import pytest
import rclpy
import yaml
from graph_helpers import executable, stop_all, wait_for_recorder

from exo_bag.reader import read_messages
from exo_bringup.cli import main
from exo_bringup.scenario import find_scenario

# model: (installed scenario, controller to run, seconds of it)
CASES = {
    "ssp4": ("ssp4_lqr", "lqr", 0.1),
    "leg7": ("leg7_compare", "pid", 0.1),
    "walker9": ("walker9_periodic_lqr", "periodic_lqr", 0.1),
    "prosthesis3": ("prosthesis3_low", "impedance", 0.01),
}


def _shortened(name: str, duration_s: float, tmp_path: Path) -> Path:
    doc = yaml.safe_load(find_scenario(name).read_text())
    doc["/**"]["ros__parameters"]["duration_s"] = duration_s
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _exo(*argv: str) -> dict[str, object]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main([*argv, "--json"]) == 0
    return json.loads(out.getvalue())  # type: ignore[no-any-return]


def _run_processes(scenario: Path, controller: str, bag: Path) -> None:
    """The graph as separate processes, each reading the scenario file."""
    args = ["--ros-args", "--params-file", str(scenario)]
    asks = ("-p", f"controller:={controller}")
    procs: list[subprocess.Popen[bytes]] = []
    try:
        recorder = subprocess.Popen(
            [executable("exo_bag", "recorder"), *args, "-p", f"bag_path:={bag}"]
        )
        procs.append(recorder)
        # No use_sim_time, as the scenario's composition starts them (none reads a ROS clock).
        procs.append(subprocess.Popen([executable("exo_controllers", controller), *args]))
        wait_for_recorder(["/joint_commands"])
        plant = subprocess.Popen(
            # The controller it asks: the file's choice, as exo run's --controller makes it.
            [executable("exo_plant", "plant"), *args, "-p", "wait_for_subscribers:=2", *asks]
        )
        procs.append(plant)
        assert plant.wait(timeout=300) == 0
        time.sleep(0.5)  # the recorder's last drain
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(timeout=60) == 0
    finally:
        stop_all(procs)


def _payload(bag: Path) -> dict[str, list[bytes]]:
    """Every message's CDR bytes, padded to a multiple of 4.

    A sample that crossed a process boundary arrives padded to 4 bytes (RTPS pads the
    serialized payload without saying so in the encapsulation options); one taken in the same
    process keeps its exact length. The content is the same.
    """
    out: dict[str, list[bytes]] = {}
    for m in read_messages(bag):
        data = bytes(m.data)
        out.setdefault(m.topic, []).append(data + b"\0" * (-len(data) % 4))
    return out


@pytest.mark.parametrize("model", sorted(CASES))
def test_sim_run_and_processes_give_the_same_run(model: str, tmp_path: Path) -> None:
    name, controller, duration = CASES[model]
    scenario = _shortened(name, duration, tmp_path)
    flags = ["--scenario", str(scenario), "--controller", controller]
    sim = _exo("sim", *flags)
    run_bag, proc_bag = tmp_path / "run.mcap", tmp_path / "processes.mcap"
    run = _exo("run", *flags, "--bag", str(run_bag))
    _run_processes(scenario, controller, proc_bag)
    processes = _exo("score", str(proc_bag))
    assert sim["controller"] == run["controller"] == controller
    assert sim["scores"] == run["scores"] == processes["scores"]
    for extra in ("prosthesis", "walker9"):
        assert (extra in sim) == (extra in run) == (extra in processes)
    if "walker9" in sim:
        assert sim["walker9"] == run["walker9"]
    if "prosthesis" in sim:
        # A bag's capacitor is a BatteryState, whose voltage and charge are float32: the
        # energy figures from it round where the headless float64 ones do not (the tracking
        # scores above, from the float64 joint states, are equal). Per stride, 10 ms of it.
        assert run["prosthesis"] == pytest.approx(sim["prosthesis"], rel=1e-6, abs=1.0)
    # From the bags alone (``exo score`` knows no controller: no walker9 Table 2), the same.
    run_scored = _exo("score", str(run_bag))
    del run_scored["bag"], processes["bag"]
    assert run_scored == processes
    a, b = _payload(run_bag), _payload(proc_bag)
    assert set(a) == set(b)
    for topic in a:
        assert len(a[topic]) == len(b[topic]), topic
        assert a[topic] == b[topic], topic


@pytest.mark.parametrize(
    "values, controller, expected",
    [
        ({"model": "prosthesis3"}, "impedance", {"control_period_s": 5e-5, "phases": 1}),
        ({"model": "walker9", "duration_s": 2.5}, "periodic_lqr", {"phases": 3}),
        ({"model": "walker9", "duration_s": 2.5, "phases": 2}, "periodic_lqr", {"phases": 2}),
        ({"model": "leg7"}, "pid", {"control_period_s": 1e-3, "phases": 1}),
    ],
)
def test_a_node_alone_takes_the_models_policy(
    values: dict[str, object], controller: str, expected: dict[str, object]
) -> None:
    """``-p model:=...`` alone gives each node the model's defaults, as the scenario does."""
    from rclpy.parameter import Parameter

    from exo_bringup.scenario import load_scenario
    from exo_controllers.nodes.controller_node import ControllerNode
    from exo_plant.nodes.plant_node import PlantNode

    scenario = load_scenario(None, values, controller)
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        overrides = [Parameter(k, value=v) for k, v in values.items()]
        plant = PlantNode(context=context, parameter_overrides=overrides)
        ctrl = ControllerNode(controller, context=context, parameter_overrides=overrides)
        assert plant.config == scenario.plant
        assert ctrl.config == scenario.controller
        for key, value in expected.items():
            assert getattr(plant.config, key) == getattr(ctrl.config, key) == value
        plant.destroy_node()
        ctrl.destroy_node()
    finally:
        context.try_shutdown()
