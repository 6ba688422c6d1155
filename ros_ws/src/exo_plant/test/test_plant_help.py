"""``plant --help`` says how to run the node (``exo_core.ros.entry.usage``) and starts none."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest


@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_help_prints_how_to_run_the_node_and_starts_none(flag: str) -> None:
    """``plant --help`` used to start a plant and wait; now it says how to run one, status 0."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(1 + os.getpid() % 100)}
    result = subprocess.run(
        [sys.executable, "-m", "exo_plant.nodes.plant_node", flag],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("usage: plant [--ros-args")
    assert "/joint_commands" in result.stdout  # the node's own description follows
    assert "DDS discovery" not in result.stderr  # rclpy was never started


def test_help_after_ros_args_is_one_line() -> None:
    """rcl refuses ``--ros-args --help``; that was a traceback (UnknownROSArgsError)."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(1 + os.getpid() % 100)}
    result = subprocess.run(
        [sys.executable, "-m", "exo_plant.nodes.plant_node", "--ros-args", "--help"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    lines = [line for line in result.stderr.splitlines() if "DDS discovery" not in line]
    assert lines == [
        "plant: not ROS arguments after --ros-args: ['--help'] (options such as --help go "
        "before --ros-args)"
    ]
