"""The plant starts only once every node of the scenario is connected (issue 13, item 4).

As a user starts them by hand, in any order: here the plant comes first, told which nodes the
run needs (``wait_for_nodes``), and the recorder and an outside controller come after it. No
step may be lost: the bag holds every state and every answer. Started with nodes that never
come, the plant gives up after ``start_timeout_s`` with one line naming them, status 4.
"""

from __future__ import annotations

import signal
import subprocess
from collections import Counter
from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from graph_helpers import executable, stop_all

from exo_bag.reader import read_messages
from exo_bringup.scenario import find_scenario


def test_plant_started_first_waits_for_the_recorder_and_the_controller(tmp_path: Path) -> None:
    scenario = find_scenario("ssp4_lqr")
    gains = Path(get_package_share_directory("track_reference")) / "config" / "ssp4.yaml"
    args = ["--ros-args", "--params-file", str(scenario), "-p", "use_sim_time:=true"]
    bag = tmp_path / "first.mcap"
    procs: list[subprocess.Popen[bytes]] = []
    try:
        plant = subprocess.Popen(
            [
                executable("exo_plant", "plant"),
                *args,
                "-p",
                "duration_s:=0.1",
                "-p",
                "wait_for_nodes:=[track, recorder]",
                "-p",
                "controller:=track",
            ]
        )
        procs.append(plant)
        procs.append(
            subprocess.Popen([executable("exo_bag", "recorder"), *args, "-p", f"bag_path:={bag}"])
        )
        track = [executable("track_reference", "track"), *args, "--params-file", str(gains)]
        track += ["-p", "wait_for_subscribers:=2"]  # the plant and the recorder
        procs.append(subprocess.Popen(track))
        assert plant.wait(timeout=300) == 0
        procs[1].send_signal(signal.SIGINT)
        assert procs[1].wait(timeout=60) == 0
    finally:
        stop_all(procs)
    counts = Counter(m.topic for m in read_messages(bag))
    assert counts["/joint_states"] == 101  # t = 0 .. 0.1 s
    assert counts["/reference"] == 101
    # Every state answered, the final one too (the plant ignores it), all of them recorded.
    assert counts["/joint_commands"] == 101


def test_nodes_that_never_come_are_named_in_one_line_and_status_4() -> None:
    proc = subprocess.run(
        [
            executable("exo_plant", "plant"),
            "--ros-args",
            "-p",
            "wait_for_nodes:=[my_controller, recorder]",
            "-p",
            "start_timeout_s:=1.0",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 4, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("plant: not started after 1 s: waiting for: ")
    assert "my_controller is not running" in last and "recorder is not running" in last
    assert "Traceback" not in proc.stderr


def test_a_wrong_list_of_nodes_is_refused_in_one_line() -> None:
    for value, rule in [
        ("[ns/pd]", "must be a node's name"),
        ("['']", "has an empty name"),
        ("[1, 2]", "list of strings"),
    ]:
        proc = subprocess.run(
            [executable("exo_plant", "plant"), "--ros-args", "-p", f"wait_for_nodes:={value}"],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 2, (value, proc.stderr)
        assert rule in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
