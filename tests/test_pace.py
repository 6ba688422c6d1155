"""A paced run that cannot keep its real_time_factor says so, once, and runs on unchanged.

The controller here takes 5 ms of wall time for each answer: at real_time_factor 10 a 1 ms step
is due every 0.1 ms, so the run falls behind by about 5 ms a step, past ``PACE_LAG_S`` after some
200 steps whatever the machine (the sleeps alone make it so). The plant warns on ``/diagnostics``
(``plant/pace``) once, and every step is still answered.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from exo_bag.reader import read_messages
from exo_bringup.testing import run_own_controller
from exo_core.ros.messages import LOCKSTEP_QOS


class Slow(Node):
    """Answers every state with zero effort, 5 ms of wall time later."""

    def __init__(self, context: rclpy.Context) -> None:
        super().__init__("slow", context=context)
        self.pub = self.create_publisher(JointState, "/joint_commands", LOCKSTEP_QOS)
        self.create_subscription(JointState, "/joint_states", self.on_state, LOCKSTEP_QOS)

    def delay_s(self, state: JointState) -> float:
        """Wall s to wait before answering ``state``."""
        return 0.005

    def on_state(self, state: JointState) -> None:
        time.sleep(self.delay_s(state))
        answer = JointState(header=state.header, name=list(state.name), effort=[0.0] * 4)
        answer.header.frame_id = self.get_name()
        self.pub.publish(answer)


def _paces(bag: Path) -> list[Any]:
    """The plant's pace warnings (``plant/pace``) in ``bag``."""
    return [
        s
        for m in read_messages(bag)
        if m.topic == "/diagnostics"
        for s in m.msg.status
        if s.name == "plant/pace"
    ]


def test_a_run_behind_its_pace_says_so_once(tmp_path: Path) -> None:
    run = run_own_controller(
        "ssp4_lqr", Slow, tmp_path / "slow.mcap", {"duration_s": 0.3, "real_time_factor": 10.0}
    )
    assert run.scores.overall.steps_unanswered == 0  # slow, but every step answered
    paces = _paces(run.bag)
    assert len(paces) == 1
    assert paces[0].message.startswith("behind its pace: ")
    assert "instead of real_time_factor 10" in paces[0].message
    achieved = float({kv.key: kv.value for kv in paces[0].values}["achieved_rtf"])
    assert 0.0 < achieved < 10.0


class LateStart(Slow):
    """Answers step 0 1.2 s late (past ``PACE_LAG_S``), every other state at once."""

    def delay_s(self, state: JointState) -> float:
        """1.2 s for step 0, none after."""
        return 1.2 if state.header.stamp.sec == 0 and state.header.stamp.nanosec == 0 else 0.0


def test_a_late_step_0_says_how_late_not_0x(tmp_path: Path) -> None:
    """At step 0 no pace has been achieved: the warning gives the lag, not "0x real time"."""
    run = run_own_controller(
        "ssp4_lqr", LateStart, tmp_path / "late.mcap", {"duration_s": 0.01, "real_time_factor": 1.0}
    )
    assert run.scores.overall.steps_unanswered == 0
    paces = _paces(run.bag)
    assert len(paces) == 1
    assert paces[0].message.startswith("behind its pace: step 0 taken ")
    assert "s after it was due at real_time_factor 1 (" in paces[0].message
    assert "0x" not in paces[0].message
