"""A controller from outside this project (``examples/track_reference``) joins the graph.

It imports nothing of exostack: it tracks the plant's ``/reference`` with a PD on its nominal
effort. Started as ``ros2 run`` starts it, beside the plant and the recorder reading one
scenario file, it tracks ssp4 and leg7 within a stated error and its bag scores like any
other.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_share_directory
from graph_helpers import executable, stop_all, wait_for_recorder

from exo_bringup.cli import main
from exo_bringup.scenario import find_scenario

# model: (installed scenario, seconds, the worst joint's RMS error it must stay within, rad)
CASES = {"ssp4": ("ssp4_lqr", 0.39, 0.02), "leg7": ("leg7_compare", 0.5, 0.02)}


ASK_TRACK = ("-p", "controller:=track")  # the plant asks the outside controller


def _processes(scenario: Path, gains: Path, bag: Path) -> None:
    """The plant, the recorder and the outside controller, each a process of its own."""
    args = ["--ros-args", "--params-file", str(scenario), "-p", "use_sim_time:=true"]
    track = [executable("track_reference", "track"), *args, "--params-file", str(gains)]
    track += ["-p", "wait_for_subscribers:=2"]  # its first answer waits for the recorder too
    procs: list[subprocess.Popen[bytes]] = []
    try:
        procs.append(
            subprocess.Popen([executable("exo_bag", "recorder"), *args, "-p", f"bag_path:={bag}"])
        )
        procs.append(subprocess.Popen(track))
        wait_for_recorder(["/joint_commands"], joint_state_subscribers=2)
        plant = subprocess.Popen(
            [executable("exo_plant", "plant"), *args, "-p", "wait_for_subscribers:=2", *ASK_TRACK]
        )
        procs.append(plant)
        assert plant.wait(timeout=300) == 0
        time.sleep(0.5)  # the recorder's last drain
        procs[0].send_signal(signal.SIGINT)
        assert procs[0].wait(timeout=60) == 0
    finally:
        stop_all(procs)


@pytest.mark.parametrize("model", sorted(CASES))
def test_an_outside_controller_tracks_the_reference(
    model: str, tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    name, duration, bound = CASES[model]
    doc = yaml.safe_load(find_scenario(name).read_text())
    doc["/**"]["ros__parameters"]["duration_s"] = duration
    if model == "leg7":  # the example's gains are sized for the raised cosines, not paper_load
        doc["/**"]["ros__parameters"]["gait"] = "out_and_back"
    scenario = tmp_path / f"{name}.yaml"
    scenario.write_text(yaml.safe_dump(doc))
    bag = tmp_path / "track.mcap"
    gains = Path(get_package_share_directory("track_reference")) / "config" / f"{model}.yaml"
    _processes(scenario, gains, bag)
    assert main(["score", str(bag), "--json"]) == 0
    out = json.loads(capfd.readouterr().out)
    assert out["scores"]["overall"]["steps_unanswered"] == 0
    joints = out["scores"]["joints"]
    worst = max(j["rms_error_rad"] for j in joints.values())
    print(f"{model}: worst joint RMS error {worst:.2e} rad over {duration} s", file=sys.stderr)
    assert worst < bound
    # The same law as exostack's own pd with these gains, so the same run, to rounding.
    doc["pd"] = {"ros__parameters": yaml.safe_load(gains.read_text())["track"]["ros__parameters"]}
    own_scenario = tmp_path / "pd.yaml"
    own_scenario.write_text(yaml.safe_dump(doc))
    assert main(["sim", "--scenario", str(own_scenario), "--controller", "pd", "--json"]) == 0
    own = json.loads(capfd.readouterr().out)["scores"]["joints"]
    for name, joint in joints.items():
        assert joint["rms_error_rad"] == pytest.approx(own[name]["rms_error_rad"], rel=1e-6)
