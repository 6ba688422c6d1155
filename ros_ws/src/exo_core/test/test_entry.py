"""Every exostack process keeps DDS discovery on this machine unless the user chose otherwise."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

PROBE = (
    "import os; from exo_core.ros.entry import init_or_exit; import rclpy; "
    "init_or_exit('probe', None); print(os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']); "
    "rclpy.shutdown()"
)


def _probe(env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    env = {**env, "ROS_DOMAIN_ID": env.get("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))}
    return subprocess.run(
        [sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True
    )


@pytest.mark.parametrize("unset", [None, "", "  "])
def test_unset_means_localhost_and_it_is_said_once(unset: str | None) -> None:
    """Unset, or empty (which rcl reads as the network default), is LOCALHOST."""
    env = {k: v for k, v in os.environ.items() if k != "ROS_AUTOMATIC_DISCOVERY_RANGE"}
    if unset is not None:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = unset
    result = _probe(env)
    assert result.stdout.strip() == "LOCALHOST"
    lines = [line for line in result.stderr.splitlines() if "DDS discovery" in line]
    assert lines == [
        "probe: DDS discovery stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; "
        "set the variable to choose otherwise)"
    ]


@pytest.mark.parametrize("chosen", ["LOCALHOST", "OFF"])  # never SUBNET: tests stay local
def test_a_users_choice_is_kept_silently(chosen: str) -> None:
    result = _probe({**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": chosen})
    assert result.stdout.strip() == chosen and "DDS discovery" not in result.stderr
