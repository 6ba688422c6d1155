"""A plant started alone whose controller stops mid-run ends once the run has failed for good.

Before, it waited ``command_timeout_s`` at every remaining step (hours for a long run). Now it
goes on while the run could still pass, and ends, status 3, with one line naming the controller,
once the steps without an answer fail the run whatever follows (``PlantNode._end_early``).
"""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

from graph_helpers import HANG_S, executable, stop_all

from exo_bringup.scenario import find_scenario


def test_a_plant_whose_controller_stopped_ends_once_the_run_has_failed(tmp_path: Path) -> None:
    scenario = str(find_scenario("ssp4_lqr"))
    # 20 000 steps: at 0.05 s a timeout, 17 min of waiting.
    args = ["--ros-args", "--params-file", scenario, "-p", "duration_s:=20.0"]
    plant_args = [
        "-p", "real_time_factor:=1.0",  # paced, so that the controller stops mid-run
        "-p", "command_timeout_s:=0.05",
        "-p", "max_unanswered_share:=0.002",  # 40 steps
        "-p", "wait_for_nodes:=[lqr]",
        "-p", "controller:=lqr",
    ]  # fmt: skip
    procs: list[subprocess.Popen[str]] = []
    try:
        plant = subprocess.Popen(
            [executable("exo_plant", "plant"), *args, *plant_args],
            stderr=subprocess.PIPE,
            text=True,
        )
        procs.append(plant)
        lqr = subprocess.Popen([executable("exo_controllers", "lqr"), *args])
        procs.append(lqr)
        assert plant.stderr is not None
        for line in plant.stderr:  # until step 0
            if "connected: lqr" in line:
                break
        time.sleep(1.0)  # some 1000 steps answered (paced at real time)
        lqr.send_signal(signal.SIGTERM)
        assert lqr.wait(timeout=HANG_S) in (0, -signal.SIGTERM, 143)
        stderr = plant.communicate(timeout=HANG_S)[1]
    finally:
        stop_all(procs)
    assert plant.returncode == 3, stderr
    assert "Traceback" not in stderr
    [last] = [line for line in stderr.splitlines() if line.startswith("plant: ")]
    assert "plant: ended at step " in last and " of 20000: controller 'lqr' no longer" in last
    assert "the run has failed whatever follows" in last
