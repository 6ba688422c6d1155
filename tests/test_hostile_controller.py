"""A controller node refuses states it cannot use and never publishes a non-finite effort.

Issue 14, "Controllers": states with arrays that do not match their names, wrong names, NaN,
infinite or absurd values, and undecodable bytes are each refused (counted by reason, logged,
reported on ``/diagnostics``) while the node goes on answering good states; a law's non-finite
answer is not sent and the law is reset; SIGTERM and SIGINT end a node promptly even while its
law is being designed.
"""

from __future__ import annotations

import ctypes
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from graph_helpers import spin_until
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from exo_controllers.nodes.controller_node import ControllerNode
from exo_controllers.state_check import REASONS
from exo_core.ros.messages import LOCKSTEP_QOS, stamp_from_ns

NAMES = ["phi_stance_leg", "theta1_swing_thigh", "theta2_swing_shank", "thetaA_swing_foot"]
Q = [0.0, 0.1, 0.2, 0.3]

# (names, positions, velocities) -> the reason it is refused
BAD_STATES = [
    (NAMES, Q[:3], Q, "lengths"),
    (NAMES, [], Q, "lengths"),
    (NAMES, Q + Q[:2], Q, "lengths"),
    (NAMES[1::-1], Q[:2], Q[:2], "names"),
    ([*NAMES[:3], "ankle"], Q, Q, "names"),
    (NAMES, [0.0, math.nan, 0.0, 0.0], Q, "non_finite"),
    (NAMES, Q, [0.0, 0.0, math.inf, 0.0], "non_finite"),
    (NAMES, [1e300, 0.0, 0.0, 0.0], Q, "out_of_range"),
]


class Hostile(Node):
    """Publishes bad states, bytes that are no JointState, then one good state; records answers."""

    def __init__(self, context: rclpy.Context) -> None:
        super().__init__("hostile", context=context)
        self.states = self.create_publisher(JointState, "/joint_states", LOCKSTEP_QOS)
        self.commands: list[JointState] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.create_subscription(JointState, "/joint_commands", self.commands.append, LOCKSTEP_QOS)
        self.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, 10)

    def send(self, k: int, names: list[str], q: list[float], qd: list[float]) -> None:
        msg = JointState(name=names, position=q, velocity=qd)
        msg.header.stamp = stamp_from_ns(k * 1_000_000)
        self.states.publish(msg)


@pytest.fixture
def graph() -> tuple[rclpy.Context, SingleThreadedExecutor, ControllerNode, Hostile]:
    context = rclpy.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    pid = ControllerNode("pid", context=context)
    hostile = Hostile(context)
    for node in (pid, hostile):
        executor.add_node(node)
    spin_until(executor, lambda: hostile.states.get_subscription_count() >= 1)
    spin_until(executor, lambda: pid.count_publishers("/joint_states") >= 1)
    yield context, executor, pid, hostile
    executor.shutdown()
    pid.destroy_node()
    hostile.destroy_node()
    rclpy.shutdown(context=context)


def test_bad_states_are_refused_by_reason_and_good_ones_answered(graph) -> None:  # type: ignore[no-untyped-def]
    _, executor, pid, hostile = graph
    for k, (names, q, qd, _) in enumerate(BAD_STATES):
        hostile.send(k, names, q, qd)
    hostile.states.publish(b"\x00\x01\x00\x00 not a joint state")
    hostile.send(len(BAD_STATES), NAMES, Q, [0.0] * 4)
    spin_until(executor, lambda: pid.answered == 1 and sum(pid.refused.values()) == 9)
    expected: dict[str, int] = {}
    for *_, reason in BAD_STATES:
        expected[reason] = expected.get(reason, 0) + 1
    assert pid.refused == {**expected, "undecodable": 1}
    spin_until(executor, lambda: len(hostile.commands) == 1 and hostile.diagnostics)
    assert all(np.isfinite(np.array(c.effort)).all() for c in hostile.commands)
    report = hostile.diagnostics[-1].status[0]
    assert report.name == "pid: refused states"
    assert {kv.key: int(kv.value) for kv in report.values} == pid.refused
    # The law's memory stayed finite: the next good state is answered with a finite effort.
    hostile.send(len(BAD_STATES) + 1, NAMES, Q, [0.0] * 4)
    spin_until(executor, lambda: len(hostile.commands) == 2)
    assert np.isfinite(np.array(hostile.commands[1].effort)).all()


def test_each_reason_of_refusal_gets_its_log_line(graph, capfd: pytest.CaptureFixture[str]) -> None:  # type: ignore[no-untyped-def]
    """Refusals of several reasons within a second: one log line each, with its count; a second
    one of a reason within the second is counted, not logged (as the plant's faults are)."""
    _, executor, pid, hostile = graph
    for k, (names, q, qd, _) in enumerate(BAD_STATES):
        hostile.send(k, names, q, qd)
    spin_until(executor, lambda: sum(pid.refused.values()) == len(BAD_STATES))
    logged = [line for line in capfd.readouterr().err.splitlines() if "so far)" in line]
    reasons = sorted({reason for *_, reason in BAD_STATES})
    assert len(logged) == len(reasons), logged
    for reason in reasons:  # each line names its reason in words, and the count
        assert sum(f"{REASONS[reason]}:" in line and "(1 so far)" in line for line in logged) == 1


def test_a_non_finite_answer_is_not_sent_and_resets_the_law(graph) -> None:  # type: ignore[no-untyped-def]
    _, executor, pid, hostile = graph
    command = pid.law.command
    resets: list[int] = []
    reset = pid.law.reset

    def counted_reset() -> None:
        resets.append(1)
        reset()

    pid.law.reset = counted_reset  # type: ignore[method-assign]
    pid.law.command = lambda t, q, qd: np.full(4, math.nan)  # type: ignore[method-assign]
    hostile.send(0, NAMES, Q, [0.0] * 4)
    spin_until(executor, lambda: pid.refused["non_finite_effort"] == 1)
    before = len(resets)
    pid.law.command = command  # type: ignore[method-assign]
    hostile.send(1, NAMES, Q, [0.0] * 4)
    spin_until(executor, lambda: pid.answered == 1 and len(hostile.commands) == 1)
    assert before >= 2  # on taking over, and after the non-finite answer
    assert len(hostile.commands) == 1 and np.isfinite(np.array(hostile.commands[0].effort)).all()


SLOW_START = textwrap.dedent(
    """
    import sys
    from exo_core.ros.entry import run_node

    def make():
        print("building", flush=True)
        while True:  # a law's design that takes long: computing, as a design does
            sum(range(1000))

    run_node("slow", make, sys.argv[1:])
    """
)


def _building() -> subprocess.Popen[str]:
    """A process of ``SLOW_START``, once it is building its node (rclpy initialised)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", SLOW_START],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None and proc.stdout.readline() == "building\n"
    return proc


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_while_the_node_is_built_ends_it_with_one_line(sig: signal.Signals) -> None:
    proc = _building()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig
    assert err.strip().splitlines() == [f"slow: {sig.name} while starting; stopped"]


TGKILL = {"x86_64": 234, "aarch64": 131}.get(os.uname().machine)


def _takers(pid: int, sig: signal.Signals) -> list[int]:
    """The threads of process ``pid`` other than its main one that do not block ``sig``."""
    takers = []
    for tid in sorted(int(t) for t in os.listdir(f"/proc/{pid}/task")):
        status = Path(f"/proc/{pid}/task/{tid}/status").read_text()
        blocked = int(status.split("SigBlk:")[1].split()[0], 16)
        if tid != pid and not blocked & (1 << (int(sig) - 1)):
            takers.append(tid)
    return takers


def _takers_at_least(pid: int, sig: signal.Signals, n: int) -> list[int]:
    """``_takers`` once there are ``n`` of them (the bound only ends a hang: 60 s)."""
    for _ in range(1200):
        takers = _takers(pid, sig)
        if len(takers) >= n:
            return takers
        time.sleep(0.05)
    raise AssertionError(f"process {pid} has {len(takers)} threads taking {sig.name}, not {n}")


@pytest.mark.skipif(
    TGKILL is None, reason="tgkill's system call number is known for x86_64 and aarch64"
)
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_taken_by_another_thread_ends_the_build_too(sig: signal.Signals) -> None:
    """A signal the kernel gives to another thread than the main one (rmw's; the case that
    lost four signals of five under load, ``exo_core.ros.signal_wake``), while the main thread
    computes in Python: sent with ``tgkill`` to each thread that could take it, one process
    each, the first signal ends the build."""
    libc = ctypes.CDLL(None, use_errno=True)
    index, count = 0, 2  # rmw's threads, not only the helper's: at least 2 take signals
    while index < count:
        proc = _building()
        # Fast DDS starts some of its threads after rclpy.init returns: wait for them (on a
        # loaded machine the first look found one taker, and the test ended short).
        takers = _takers_at_least(proc.pid, sig, max(index + 1, 2))
        count = max(count, len(takers)) if index == 0 else count
        assert libc.syscall(TGKILL, proc.pid, takers[index], int(sig)) == 0
        try:
            _, err = proc.communicate(timeout=60)  # bounds a hang only: it ends at once
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            raise AssertionError(f"{sig.name} taken by thread {index} did not end it") from None
        assert proc.returncode == 128 + sig
        assert err.strip().splitlines() == [f"slow: {sig.name} while starting; stopped"]
        index += 1


def test_a_ground_reaction_it_cannot_use_is_refused() -> None:
    """prosthesis3's impedance controller reads ``/ground_reaction`` from its bytes
    (``exo_core.sensor_cdr``): bytes that are no WrenchStamped and a non-finite force are each
    refused and counted, and a good force is kept for its state's stamp."""
    from exo_core.sensor_cdr import WrenchStampedEncoder

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        model = Parameter("model", value="prosthesis3")
        node = ControllerNode("impedance", context=context, parameter_overrides=[model])
        encoder = WrenchStampedEncoder("treadmill")
        node._on_ground_reaction(b"\x00\x01\x00\x00 not a wrench")
        node._on_ground_reaction(encoder.encode(5, (math.nan, 0.0, 400.0), (0.0, 0.0, 0.0)))
        node._on_ground_reaction(encoder.encode(7, (30.0, 0.0, 400.0), (0.0, 0.0, 0.0)))
        assert node.refused["undecodable"] == 1 and node.refused["non_finite_input"] == 1
        assert node._grf == {7: (30.0, 400.0)}
        node.destroy_node()
    finally:
        context.try_shutdown()


def test_the_first_answer_waits_for_every_expected_subscription() -> None:
    """``wait_for_subscribers`` 2 (a recorder records): the answer goes out once both have matched.

    It is held, not dropped, so the subscription that matched first gets it too, and it holds
    from activation on, so a controller activated mid-run (a switch) waits the same way.
    """
    context = rclpy.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    pid = ControllerNode(
        "pid", context=context, parameter_overrides=[Parameter("wait_for_subscribers", value=2)]
    )
    hostile = Hostile(context)
    late = Node("late_recorder", context=context)
    taken: list[JointState] = []
    try:
        for node in (pid, hostile, late):
            executor.add_node(node)
        spin_until(executor, lambda: hostile.states.get_subscription_count() >= 1)
        spin_until(executor, lambda: pid.count_publishers("/joint_states") >= 1)
        hostile.send(0, NAMES, Q, Q)
        spin_until(executor, lambda: pid.answered == 1)
        for _ in range(20):  # the one subscription it has: the answer is held
            executor.spin_once(timeout_sec=0.01)
        assert hostile.commands == []
        late.create_subscription(JointState, "/joint_commands", taken.append, LOCKSTEP_QOS)
        spin_until(executor, lambda: len(hostile.commands) == 1 and len(taken) == 1)
        assert hostile.commands[0].header.stamp == taken[0].header.stamp == stamp_from_ns(0)
    finally:
        executor.shutdown()
        for node in (pid, hostile, late):
            node.destroy_node()
        rclpy.shutdown(context=context)
