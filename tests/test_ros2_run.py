"""The nodes as separate processes, found the way ``ros2 run`` finds them (ament index)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_prefix

from exo_tuner.bag.reader import read_messages


def executable(package: str, name: str) -> str:
    """What ``ros2 run PACKAGE NAME`` executes: ``<prefix>/lib/<package>/<name>``."""
    path = Path(get_package_prefix(package)) / "lib" / package / name
    assert os.access(path, os.X_OK), f"{path} is not an executable"
    return str(path)


def test_every_console_script_is_where_ros2_run_looks() -> None:
    for package, name in [
        ("exo_plant", "plant"),
        ("exo_controllers", "lqr"),
        ("exo_controllers", "pd"),
        ("exo_tuner", "recorder"),
        ("exo_tuner", "replay"),
        ("exo_tuner", "exo"),
    ]:
        executable(package, name)


def test_three_processes_in_lockstep(tmp_path: Path) -> None:
    bag = tmp_path / "multi.mcap"
    env = dict(os.environ)
    sim = ["-p", "use_sim_time:=true"]
    recorder = subprocess.Popen(
        [executable("exo_tuner", "recorder"), "--ros-args", "-p", f"bag_path:={bag}", *sim],
        env=env,
    )
    controller = subprocess.Popen(
        [executable("exo_controllers", "pd"), "--ros-args", *sim, "-p", "phases:=1"], env=env
    )
    # Start the plant once the controller and the recorder have met on /joint_commands (as a
    # user would start `ros2 run exo_plant plant` after the others are up).
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        probe = rclpy.create_node("probe", context=context)
        deadline = time.monotonic() + 60.0
        while not (
            probe.count_publishers("/joint_commands") >= 1
            and probe.count_subscribers("/joint_commands") >= 1
            and probe.count_subscribers("/joint_states") >= 2
        ):
            assert time.monotonic() < deadline, "controller and recorder never appeared"
            time.sleep(0.05)
        probe.destroy_node()
    finally:
        context.try_shutdown()
    time.sleep(1.0)  # let the two finish matching each other
    plant = subprocess.Popen(
        [
            executable("exo_plant", "plant"),
            "--ros-args",
            *sim,
            "-p",
            "duration_s:=0.05",
            "-p",
            "wait_for_subscribers:=2",
        ],
        env=env,
    )
    try:
        assert plant.wait(timeout=120) == 0
        # Give the recorder the last messages, then stop it the way a user would.
        time.sleep(2.0)
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(timeout=60) == 0
    finally:
        for proc in (plant, controller, recorder):
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    proc.kill()
    counts: dict[str, int] = {}
    for m in read_messages(bag):
        counts[m.topic] = counts.get(m.topic, 0) + 1
    assert counts["/joint_states"] == 51
    assert counts["/joint_commands"] >= 50
