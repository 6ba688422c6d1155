"""The nodes as separate processes, found the way ``ros2 run`` finds them (ament index)."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

from graph_helpers import executable, stop_all, wait_for_recorder

from exo_bag.reader import read_messages


def test_every_console_script_is_where_ros2_run_looks() -> None:
    for package, name in [
        ("exo_plant", "plant"),
        ("exo_plant", "perturbation"),
        ("exo_controllers", "lqr"),
        ("exo_controllers", "pd"),
        ("exo_controllers", "fl_lqr"),
        ("exo_controllers", "pid"),
        ("exo_controllers", "ctc"),
        ("exo_controllers", "smc"),
        ("exo_controllers", "impedance"),
        ("exo_controllers", "periodic_lqr"),
        ("exo_bag", "recorder"),
        ("exo_bag", "replay"),
        ("exo_bringup", "exo"),
    ]:
        executable(package, name)


def test_three_processes_in_lockstep(tmp_path: Path) -> None:
    bag = tmp_path / "multi.mcap"
    sim = ["-p", "use_sim_time:=true"]
    procs: list[subprocess.Popen[bytes]] = []
    try:
        recorder = subprocess.Popen(
            [executable("exo_bag", "recorder"), "--ros-args", "-p", f"bag_path:={bag}", *sim]
        )
        procs.append(recorder)
        procs.append(subprocess.Popen([executable("exo_controllers", "pd"), "--ros-args", *sim]))
        wait_for_recorder(["/joint_commands"], joint_state_subscribers=2)
        plant = subprocess.Popen(
            [
                executable("exo_plant", "plant"),
                "--ros-args",
                *sim,
                "-p",
                "duration_s:=0.05",
                "-p",
                "wait_for_subscribers:=2",
                "-p",
                "controller:=pd",  # it asks pd, not ssp4's own lqr
            ]
        )
        procs.append(plant)
        # The plant exits once every subscriber acknowledged its last message.
        assert plant.wait(timeout=120) == 0
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:  # the recorder may still be writing the last ones
            time.sleep(0.2)
            if recorder.poll() is not None:
                break
            recorder.send_signal(signal.SIGINT)
            break
        assert recorder.wait(timeout=60) == 0
    finally:
        stop_all(procs)
    counts: dict[str, int] = {}
    for m in read_messages(bag):
        counts[m.topic] = counts.get(m.topic, 0) + 1
    assert counts["/joint_states"] == 51
    assert counts["/joint_commands"] >= 50


def test_a_bad_parameter_stops_an_executable_with_one_line() -> None:
    for package, name, param in [
        ("exo_plant", "plant", "substeps:=-1"),
        ("exo_controllers", "smc", "boundary_layer:=[0.0, 0.0, 0.0, 0.0]"),
        ("exo_plant", "perturbation", "kind:=type9"),
        ("exo_plant", "plant", "command_timeout_s:=soon"),
        ("exo_controllers", "lqr", "Q:=[true]"),
        ("exo_bag", "recorder", "chunk_size:=big"),
    ]:
        proc = subprocess.run(
            [executable(package, name), "--ros-args", "-p", param],
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        assert proc.returncode == 2, (name, proc.stderr)
        assert "Traceback" not in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        assert param.split(":=")[0] in proc.stderr or "perturbation" in proc.stderr


def test_a_wrong_type_names_the_type_and_a_malformed_params_file_is_one_line(
    tmp_path: Path,
) -> None:
    proc = subprocess.run(
        [executable("exo_plant", "plant"), "--ros-args", "-p", "command_timeout_s:=soon"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.stderr.strip() == (
        "plant: invalid parameter 'command_timeout_s' = 'soon': must be a number"
    )
    params = tmp_path / "mixed.yaml"
    params.write_text("lqr:\n  ros__parameters:\n    Q: [1.0, 2]\n")
    proc = subprocess.run(
        [executable("exo_controllers", "lqr"), "--ros-args", "--params-file", str(params)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    last = proc.stderr.strip().splitlines()[-1]  # after rcl's own log line
    assert last.startswith("lqr: failed to initialize rcl: Couldn't parse params file")
    assert "Sequence should be of same type" in last
