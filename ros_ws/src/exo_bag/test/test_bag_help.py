"""``recorder --help`` and ``replay --help`` say how to run them and start nothing (they refused
the missing ``bag_path`` instead, a new user's trial of 2026-12-23)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest


@pytest.mark.parametrize(
    ("module", "label"),
    [("exo_bag.nodes.recorder_node", "recorder"), ("exo_bag.nodes.replay_node", "replay")],
)
def test_help_prints_usage_and_the_nodes_description(module: str, label: str) -> None:
    env = {**os.environ, "ROS_DOMAIN_ID": str(1 + os.getpid() % 100)}
    result = subprocess.run(
        [sys.executable, "-m", module, "--help"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"usage: {label} [--ros-args")
    assert "bag_path" in result.stdout  # the parameters, from the module's docstring
    assert "DDS discovery" not in result.stderr  # rclpy was never started
