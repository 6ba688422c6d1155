"""Swapping controllers while the plant runs: addressed states, one answer per step."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import rclpy
from graph_helpers import spin_until
from rcl_interfaces.msg import SetParametersResult
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.task import Future
from std_msgs.msg import String

from exo_bag.nodes.recorder_node import RecorderNode
from exo_bag.reader import read_messages
from exo_bringup.graph import make_controller_node, make_plant_node
from exo_controllers.config import ControllerConfig
from exo_core.ros.messages import LOCKSTEP_QOS
from exo_plant.config import PlantConfig

SWITCH_AT_NS = 300_000_000
PLANT = PlantConfig(model="leg7", duration_s=0.6, sensor_noise_std_rad=0.0, seed=4)


class Switcher(Node):
    """Asks for ``target`` once the plant's clock passes ``at_ns`` (as a user would).

    ``via``: "parameter" sets the plant's ``controller`` (``ros2 param set /plant controller
    NAME``, through the same service) and keeps the answer; "topic" publishes the name on
    ``/controller_switch``.
    """

    def __init__(
        self, context: rclpy.Context, target: str, at_ns: int, via: str, repeat: int = 1
    ) -> None:
        super().__init__("switcher", context=context)
        self.repeat = repeat  # topic: how many times the name is published at once (a flood)
        self.plant_refused = 0  # the plant's count of refused switches, at the end
        self.pub = self.create_publisher(String, "/controller_switch", LOCKSTEP_QOS)
        self.client = AsyncParameterClient(self, "plant")
        self.target, self.at_ns, self.via, self.sent = target, at_ns, via, False
        self.answer: Future | None = None
        from rosgraph_msgs.msg import Clock

        self.create_subscription(Clock, "/clock", self._on_clock, LOCKSTEP_QOS)

    def _on_clock(self, msg: object) -> None:
        t = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec  # type: ignore[attr-defined]
        if not self.sent and t >= self.at_ns:
            if self.via == "parameter":
                self.answer = self.client.set_parameters(
                    [Parameter("controller", value=self.target)]
                )
            else:
                for _ in range(self.repeat):
                    self.pub.publish(String(data=self.target))
            self.sent = True

    def result(self) -> SetParametersResult:
        """The plant's answer to the parameter set."""
        assert self.answer is not None and self.answer.done()
        return self.answer.result().results[0]  # type: ignore[no-any-return, union-attr]


def _run(
    tmp_path: Path, target: str, via: str = "topic", lqr_state: str = "active", repeat: int = 1
) -> tuple[Path, Switcher]:
    """A leg7 run under pd, asked at 0.3 s to hand control to ``target``.

    ``lqr_state``: the lifecycle state ``fl_lqr`` is left in: "inactive" takes the states and
    does not answer them, "unconfigured" has no endpoints.
    """
    inactive = lqr_state != "active"
    bag = tmp_path / "switch.mcap"  # one run a test
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        plant = make_plant_node(context, PLANT, controller="pd")
        # A deliberately soft pd (it lets the unmodelled friction pull the leg off the
        # reference), so that the hand-over has something to recover.
        soft = ControllerConfig.of(controller="pd", model="leg7", kp=(5.0,) * 7, kd=(0.5,) * 7)
        pd = make_controller_node(context, soft)
        lqr_config = ControllerConfig.of(controller="fl_lqr", model="leg7")
        lqr = make_controller_node(context, lqr_config, autostart=not inactive)
        if lqr_state == "inactive":
            lqr.trigger_configure()
        switcher = Switcher(context, target, SWITCH_AT_NS, via, repeat)
        recorder = RecorderNode(
            context=context,
            parameter_overrides=[
                Parameter("bag_path", value=str(bag)),
                Parameter("metadata_json", value=json.dumps({"test": "switch"})),
            ],
        )
        nodes = (plant, pd, lqr, switcher, recorder)
        executor = EventsExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        spin_until(
            executor,
            lambda: (
                plant._state_pub.get_subscription_count()
                >= (2 if lqr_state == "unconfigured" else 3)
                and pd._cmd_pub is not None
                and pd._cmd_pub.get_subscription_count() >= 2
                and (inactive or (lqr._cmd_pub and lqr._cmd_pub.get_subscription_count() >= 2))
                and switcher.pub.get_subscription_count() >= 2
                and switcher.client.services_are_ready()
                and plant._diag_pub.get_subscription_count() >= 1
            ),
        )
        plant.start()
        spin_until(executor, lambda: plant.finished)
        if via == "parameter":
            spin_until(executor, lambda: switcher.answer is not None and switcher.answer.done())
        n = plant.published
        spin_until(executor, lambda: recorder.received("/joint_commands") >= n)
        spin_until(executor, lambda: recorder.received("/joint_states") >= n)
        assert plant.core.stats["unanswered"] == 0
        switcher.plant_refused = plant.switches_refused
        recorder.close()
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
    finally:
        context.try_shutdown()
    return bag, switcher


def _commands(bag: Path) -> dict[int, tuple[str, np.ndarray]]:
    out: dict[int, tuple[str, np.ndarray]] = {}
    for m in read_messages(bag):
        if m.topic == "/joint_commands":
            t = m.msg.header.stamp.sec * 1_000_000_000 + m.msg.header.stamp.nanosec
            assert t not in out, f"step {t} answered twice"
            out[t] = (m.msg.header.frame_id, np.array(m.msg.effort))
    return out


@pytest.mark.parametrize("via", ["parameter", "topic"])
def test_switch_from_pd_to_fl_lqr_mid_run(tmp_path: Path, via: str) -> None:
    bag, switcher = _run(tmp_path, "fl_lqr", via)
    if via == "parameter":
        assert switcher.result().successful
    cmds = _commands(bag)
    states = [m.msg for m in read_messages(bag) if m.topic == "/ground_truth/joint_states"]
    assert sorted(cmds) == [
        s.header.stamp.sec * 1_000_000_000 + s.header.stamp.nanosec for s in states
    ]  # every step answered exactly once
    who = [cmds[t][0] for t in sorted(cmds)]
    first_lqr = who.index("fl_lqr")
    assert set(who[:first_lqr]) == {"pd"} and set(who[first_lqr:]) == {"fl_lqr"}
    assert sorted(cmds)[first_lqr] > SWITCH_AT_NS  # the next control step after the request
    efforts = np.array([cmds[t][1] for t in sorted(cmds)])
    # Continuity of the applied effort: the plant applied every answer, pd's up to the switch
    # and fl_lqr's from the next step on, with no gap (no zero-effort step) and no repeat.
    applied = np.array([s.effort for s in states])
    assert np.array_equal(applied[1:], efforts[:-1])
    assert np.all(np.abs(applied[1:]).max(axis=1) > 0.0)
    refs = {
        m.msg.header.stamp.sec * 1_000_000_000 + m.msg.header.stamp.nanosec: np.array(
            m.msg.position
        )
        for m in read_messages(bag)
        if m.topic == "/reference"
    }
    err = np.array(
        [
            np.abs(np.array(s.position) - refs[s.header.stamp.sec * 10**9 + s.header.stamp.nanosec])
            for s in states
            if s.header.stamp.sec * 10**9 + s.header.stamp.nanosec in refs
        ]
    )
    # Tracking recovers: the error the soft pd left is pulled in after the hand-over.
    at_switch = np.degrees(err[first_lqr - 20 : first_lqr]).max()
    at_end = np.degrees(err[-50:]).max()
    print(f"max error at the switch {at_switch:.2f} deg, at the end {at_end:.2f} deg")
    assert at_switch > 2.0  # the soft pd really was off
    assert at_end < 0.5 * at_switch
    reasons = [
        s.message for m in read_messages(bag) if m.topic == "/diagnostics" for s in m.msg.status
    ]
    assert "active controller: fl_lqr" in reasons


@pytest.mark.parametrize(
    "target", ["mpc", "recorder_taps", "switcher", "/pd", "x" * 100_000], ids=lambda t: t[:8]
)
def test_switch_to_a_controller_not_running_is_refused(tmp_path: Path, target: str) -> None:
    """A name no node answers states under is refused, also one that only listens to them
    (the recorder's taps, the switcher): a running controller takes states and answers them.
    What is no node's name at all (``/pd``, 100 000 characters) is refused as such, and the
    refusal shows at most 64 of its characters."""
    bag, _ = _run(tmp_path, target)
    cmds = _commands(bag)
    assert {who for who, _ in cmds.values()} == {"pd"}  # pd kept control, every step
    messages = [
        s.message for m in read_messages(bag) if m.topic == "/diagnostics" for s in m.msg.status
    ]
    shown = target if len(target) <= 64 else f"{target[:64]}... ({len(target)} characters)"
    assert any(
        f"switch to {shown!r} refused" in msg and "pd keeps control" in msg for msg in messages
    )
    assert max(len(msg) for msg in messages) < 500


def test_a_flood_of_refused_switches_is_counted_not_logged_one_by_one(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """300 refused requests at once (the trial sent 20-40 a second for a minute and got a log
    line each): every one is counted, the log says it at most once a second with the count
    since its last line, and /diagnostics once per control step."""
    bag, switcher = _run(tmp_path, "recorder_taps", repeat=300)
    assert switcher.plant_refused == 300
    assert {who for who, _ in _commands(bag).values()} == {"pd"}
    lines = [line for line in capfd.readouterr().err.splitlines() if "refused" in line]
    # One line a second of wall time: this 0.6 s run would have to take 30 s to reach 30.
    assert 1 <= len(lines) < 30
    stamps = [
        m.msg.header.stamp.sec * 10**9 + m.msg.header.stamp.nanosec
        for m in read_messages(bag)
        if m.topic == "/diagnostics" and any("refused" in s.message for s in m.msg.status)
    ]
    assert stamps and len(stamps) == len(set(stamps))  # once per step at most


@pytest.mark.parametrize(
    ("target", "lqr_state", "reason"),
    [
        ("mpc", "active", "no such controller is running (running: fl_lqr, pd)"),
        ("fl_lqr", "inactive", "fl_lqr is running but not active"),
        ("fl_lqr", "unconfigured", "fl_lqr is not configured (ros2 lifecycle set /fl_lqr"),
        ("recorder_taps", "active", "recorder_taps takes the states but does not answer"),
        ("", "active", "name the controller to hand control to"),
        ("/pd", "active", "no namespace (did you mean 'pd'?)"),
    ],
    ids=["not running", "inactive", "unconfigured", "not a controller", "empty", "namespace"],
)
def test_a_parameter_switch_answers_no_with_the_reason(
    tmp_path: Path, target: str, lqr_state: str, reason: str
) -> None:
    """``ros2 param set /plant controller NAME`` is refused, with why, and pd keeps control."""
    bag, switcher = _run(tmp_path, target, "parameter", lqr_state)
    answer = switcher.result()
    assert not answer.successful
    assert reason in answer.reason and "pd keeps control" in answer.reason
    assert {who for who, _ in _commands(bag).values()} == {"pd"}
