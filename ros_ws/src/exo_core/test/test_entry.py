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


def test_writers_ask_for_acknowledgements_every_50_ms_unless_the_user_has_a_profile(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``prompt_acknowledgements``: the shipped profile, a user's own, another middleware."""
    import xml.etree.ElementTree as ET

    from exo_core.ros.entry import FASTDDS_PROFILE, PROFILE_VARIABLES, prompt_acknowledgements

    for name in (*PROFILE_VARIABLES, "RMW_IMPLEMENTATION"):
        monkeypatch.delenv(name, raising=False)
    prompt_acknowledgements()
    assert os.environ[PROFILE_VARIABLES[0]] == str(FASTDDS_PROFILE)
    ns = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    writer = ET.parse(FASTDDS_PROFILE).getroot().find("f:data_writer", ns)
    assert writer is not None and writer.get("is_default_profile") == "true"
    period = writer.find("f:times/f:heartbeatPeriod", ns)
    assert period is not None
    assert [period.findtext(f"f:{k}", namespaces=ns) for k in ("sec", "nanosec")] == [
        "0",
        "50000000",
    ]
    discovery = "f:participant/f:rtps/f:builtin/f:discovery_config"
    root = ET.parse(FASTDDS_PROFILE).getroot()
    assert root.findtext(f"{discovery}/f:leaseDuration/f:sec", namespaces=ns) == "5"
    assert root.findtext(f"{discovery}/f:leaseAnnouncement/f:sec", namespaces=ns) == "1"
    for name in PROFILE_VARIABLES:  # a profile of the user's own is kept
        monkeypatch.delenv(PROFILE_VARIABLES[0], raising=False)
        monkeypatch.setenv(name, "/their/profile.xml")
        prompt_acknowledgements()
        assert os.environ[name] == "/their/profile.xml"
        assert name == PROFILE_VARIABLES[0] or PROFILE_VARIABLES[0] not in os.environ
        monkeypatch.delenv(name)
    monkeypatch.setenv("RMW_IMPLEMENTATION", "rmw_cyclonedds_cpp")
    prompt_acknowledgements()
    assert PROFILE_VARIABLES[0] not in os.environ


def test_the_signal_that_closed_the_context_is_the_one_noted() -> None:
    """``signal_that_closed``: None while the context is up; the noted signal once it is down;
    None (a real error) when it is down and no signal came."""
    import rclpy

    from exo_core.ros.entry import signal_that_closed

    rclpy.init(domain_id=1 + os.getpid() % 100)
    try:
        assert signal_that_closed([2]) is None
    finally:
        rclpy.shutdown()
    assert signal_that_closed([15, 2]) == 15
    assert signal_that_closed([], wait_s=0.05) is None
