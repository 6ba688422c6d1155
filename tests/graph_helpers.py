"""Small helpers for tests that spin nodes in-process or run the graph's processes."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from ament_index_python.packages import get_package_prefix
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.experimental import EventsExecutor


def spin_until(executor: Any, condition: Callable[[], bool], timeout_s: float = 60.0) -> None:
    """Spin until ``condition()``; fail (not assert on time) if it never holds."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached while spinning")
        executor.spin_once(timeout_sec=0.01)


def stop_all(procs: list[subprocess.Popen[Any]]) -> None:
    """SIGINT each process still running, as Ctrl-C would; kill what does not end in 20 s."""
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def executable(package: str, name: str) -> str:
    """What ``ros2 run PACKAGE NAME`` executes: ``<prefix>/lib/<package>/<name>``."""
    path = Path(get_package_prefix(package)) / "lib" / package / name
    assert os.access(path, os.X_OK), f"{path} is not an executable"
    return str(path)


def wait_for_recorder(topics: list[str], joint_state_subscribers: int = 0) -> None:
    """Until the recorder reports a publisher matched on each of ``topics`` (and
    ``/joint_states`` has that many subscribers), as a user starts ``ros2 run exo_plant plant``
    once the others are up.
    """
    context = rclpy.Context()
    rclpy.init(context=context)
    seen: dict[str, str] = {}
    try:
        probe = rclpy.create_node("recorder_probe", context=context)
        probe.create_subscription(
            DiagnosticArray,
            "/recorder/status",
            lambda m: seen.update({kv.key: kv.value for s in m.status for kv in s.values}),
            10,
        )
        executor = EventsExecutor(context=context)
        executor.add_node(probe)
        deadline = time.monotonic() + 120.0
        while not (
            all(int(seen.get(f"matched {t}", "0")) >= 1 for t in topics)
            and probe.count_subscribers("/joint_states") >= joint_state_subscribers
        ):
            assert time.monotonic() < deadline, f"the recorder never met {topics}: {seen}"
            executor.spin_once(timeout_sec=0.05)
        executor.shutdown()
        probe.destroy_node()
    finally:
        context.try_shutdown()


EXO = Path(__file__).resolve().parents[1] / "exo"
HANG_S = 300.0  # bounds a hang only, never asserted on


def start_exo_run(bag: Path, *args: str) -> subprocess.Popen[str]:
    """``./exo run --bag BAG ARGS`` in the background, its output piped (text)."""
    return subprocess.Popen(
        [str(EXO), "run", "--bag", str(bag), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_until_bag_holds(proc: subprocess.Popen[str], bag: Path, size: int) -> None:
    """Until ``bag`` has ``size`` bytes on disk (the run is stepping); fail if ``proc`` ends."""
    deadline = time.monotonic() + HANG_S
    while not (bag.exists() and bag.stat().st_size >= size):
        if proc.poll() is not None:
            raise AssertionError(f"exo run ended ({proc.returncode}) before its bag grew")
        if time.monotonic() > deadline:
            raise AssertionError("the bag never grew")
        time.sleep(0.02)


def writer_of(pid: int) -> int:
    """The bag writer process that the recorder in process ``pid`` started (its only child)."""
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    assert len(children) == 1, children
    return int(children[0])
