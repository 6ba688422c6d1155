"""Bad input gets a clear error and loses nothing: commands, parameters, bags."""

from __future__ import annotations

import contextlib
import json
import math
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
import rclpy
from graph_helpers import spin_until
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from exo_bag.nodes.recorder_node import RecorderNode
from exo_bag.reader import read_messages, read_metadata
from exo_controllers.nodes.controller_node import ControllerNode
from exo_core.errors import ParameterError
from exo_core.joint_state_cdr import JointStateEncoder
from exo_core.ros.messages import LOCKSTEP_QOS, ns_from_stamp, stamp_from_ns
from exo_plant.nodes.plant_node import PlantNode, _verdict_status
from exo_scoring.from_bag import run_data_from_bag

ROOT = Path(__file__).resolve().parents[1]
NAMES = ["phi_stance_leg", "theta1_swing_thigh", "theta2_swing_shank", "thetaA_swing_foot"]
STEP_NS = 1_000_000


class BadController(Node):
    """Answers with zero effort, except: NaN at step 3, 3 joints at 6, a wrong name at 9, silence
    at 12 (then a late answer for 12 along with 13), a future stamp at 15 and bytes that are no
    JointState at 17."""

    def __init__(self, context: rclpy.Context) -> None:
        super().__init__("bad_controller", context=context)
        self.pub = self.create_publisher(JointState, "/joint_commands", LOCKSTEP_QOS)
        self.create_subscription(JointState, "/joint_states", self._on_state, LOCKSTEP_QOS)

    def _send(self, t_ns: int, names: list[str], effort: list[float]) -> None:
        msg = JointState(name=names, effort=effort)
        msg.header.stamp = stamp_from_ns(t_ns)
        msg.header.frame_id = "bad_controller"  # signed: the plant asks this node
        self.pub.publish(msg)

    def _on_state(self, msg: JointState) -> None:
        t_ns = ns_from_stamp(msg.header.stamp)
        k = t_ns // STEP_NS
        if k == 3:
            self._send(t_ns, NAMES, [0.0, math.nan, 0.0, 0.0])
        elif k == 6:
            self._send(t_ns, NAMES[:3], [0.0, 0.0, 0.0])
        elif k == 9:
            self._send(t_ns, [*NAMES[:3], "ankle"], [0.0] * 4)
        elif k == 12:
            pass
        elif k == 15:
            self._send(t_ns + 5 * STEP_NS, NAMES, [0.0] * 4)
        elif k == 17:
            self.pub.publish(b"\x00\x01\x00\x00 not a joint state")
        else:
            if k == 13:
                self._send(12 * STEP_NS, NAMES, [0.0] * 4)
            self._send(t_ns, NAMES, [0.0] * 4)


def test_bad_commands_and_timeout_are_survived_counted_and_recorded(tmp_path: Path) -> None:
    bag = tmp_path / "bad.mcap"
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        plant = PlantNode(
            context=context,
            parameter_overrides=[
                Parameter("duration_s", value=0.02),
                Parameter("command_timeout_s", value=1.0),
                Parameter("controller", value="bad_controller"),
                Parameter("autostart", value=False),
                Parameter("exit_when_done", value=False),
            ],
        )
        bad = BadController(context)
        recorder = RecorderNode(
            context=context,
            parameter_overrides=[
                Parameter("bag_path", value=str(bag)),
                Parameter("metadata_json", value=json.dumps({"test": "bad input"})),
            ],
        )
        executor = EventsExecutor(context=context)
        for node in (plant, bad, recorder):
            executor.add_node(node)
        spin_until(
            executor,
            lambda: (
                plant._state_pub.get_subscription_count() >= 2
                and bad.pub.get_subscription_count() >= 2
                and plant._diag_pub.get_subscription_count() >= 1
                and plant._truth_pub.get_subscription_count() >= 1
            ),
        )
        plant.start()
        spin_until(executor, lambda: plant.finished)
        assert plant.core.step_index == 20  # the run went on to the end
        # A rejected answer from the controller is the step's (zero effort); undecodable bytes
        # (17) and a future stamp (15) are not answers: the step waits on and times out.
        assert plant.faults == {
            "nan": 1,
            "joint_count": 1,
            "unknown_joint": 1,
            "timeout": 3,
            "late": 1,
            "stale": 1,
            "malformed": 1,
        }
        assert plant.core.stats["unanswered"] == 6
        assert plant.verdict is not None and plant.verdict.startswith("6 of 20 steps")
        # The nine faults' reports and the plant's summary.
        spin_until(executor, lambda: recorder.received("/diagnostics") >= 10)
        spin_until(executor, lambda: recorder.received("/joint_states") >= 21)
        recorder.close()
        executor.shutdown()
        for node in (plant, bad, recorder):
            node.destroy_node()
    finally:
        context.try_shutdown()
    reasons = [
        kv.value
        for m in read_messages(bag)
        if m.topic == "/diagnostics"
        for s in m.msg.status
        for kv in s.values
        if kv.key == "reason"
    ]
    assert sorted(reasons) == sorted(
        ["nan", "joint_count", "unknown_joint", *["timeout"] * 3, "late", "stale", "malformed"]
    )
    run = run_data_from_bag(bag)
    assert run.steps_unanswered == 6 and run.steps_late == 1
    # What was no answer at all is no step's, and the scores say it was there.
    dropped = [n for n in run.notes if n.startswith("the plant dropped 2 messages")]
    assert dropped and "(malformed 1, stale 1;" in dropped[0]
    (summary,) = [
        s
        for m in read_messages(bag)
        if m.topic == "/diagnostics"
        for s in m.msg.status
        if s.name == "plant/summary"
    ]
    assert summary.level == 1  # WARN: the run had faults
    assert summary.message.startswith("run complete; faults: joint_count 1, late 1, malformed 1")
    # The bytes that were no JointState were kept out of the bag: a standard reader decodes
    # every message in it.
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        decoded = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
    commands = [m for m in read_messages(bag) if m.topic == "/joint_commands"]
    assert decoded and not any(m.data.startswith(b"\x00\x01\x00\x00 not") for m in commands)
    # The unanswered steps applied zero effort (the bad controller sends zeros otherwise too).
    assert all(
        e == 0.0 for m in read_messages(bag) if m.topic == "/joint_states" for e in m.msg.effort
    )


class Intruder(Node):
    """Answers every state at once, correctly stamped, but signed with a name of its own."""

    def __init__(self, context: rclpy.Context) -> None:
        super().__init__("intruder", context=context)
        self.pub = self.create_publisher(JointState, "/joint_commands", LOCKSTEP_QOS)
        self.create_subscription(JointState, "/joint_states", self._on_state, LOCKSTEP_QOS)

    def _on_state(self, msg: JointState) -> None:
        answer = JointState(name=NAMES, effort=[0.0] * 4)
        answer.header.stamp = msg.header.stamp
        answer.header.frame_id = "intruder"
        self.pub.publish(answer)


@contextlib.contextmanager
def _plant_beside_intruder(*asks: Parameter) -> Iterator[tuple[PlantNode, EventsExecutor]]:
    """A 3-step ssp4 plant (``asks``: its ``controller``, if any) and an ``Intruder``, matched."""
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        plant = PlantNode(
            context=context,
            parameter_overrides=[
                Parameter("duration_s", value=0.003),
                Parameter("command_timeout_s", value=0.2),
                *asks,
                Parameter("autostart", value=False),
                Parameter("exit_when_done", value=False),
            ],
        )
        intruder = Intruder(context)
        executor = EventsExecutor(context=context)
        for node in (plant, intruder):
            executor.add_node(node)
        # Matched endpoints, and the intruder's name in the plant's graph: node names come on
        # their own discovery topic and can lag the endpoints (what ``unconnected`` reads).
        spin_until(
            executor,
            lambda: (
                plant._state_pub.get_subscription_count() >= 1
                and intruder.pub.get_subscription_count() >= 1
                and intruder.get_name() in plant.get_node_names()
            ),
        )
        yield plant, executor
        executor.shutdown()
        for node in (plant, intruder):
            node.destroy_node()
    finally:
        context.try_shutdown()


def test_an_answer_signed_by_another_controller_is_not_the_steps() -> None:
    """Addressed to ``pd``, the plant takes no answer signed ``intruder``: each is counted as
    ``wrong_sender`` and the step waits; with no pd running the step times out, which fails the
    run whatever follows (``max_unanswered_share``: 1 of 3 steps), so the plant ends it there,
    naming why (``PlantNode._end_early``)."""
    with _plant_beside_intruder(Parameter("controller", value="pd")) as (plant, executor):
        plant.start()
        spin_until(executor, lambda: plant.finished)
        assert plant.core.step_index == 0  # step 0 untaken: the run ended at its timeout
        assert plant.faults == {"wrong_sender": 1, "timeout": 1}
        assert plant.verdict is not None
        assert plant.verdict.startswith("ended at step 0 of 3: controller 'pd' no longer answers")


def test_a_plant_started_by_hand_asks_its_models_own_controller_and_waits_for_it() -> None:
    """Given no ``controller``, the plant asks its model's own (ssp4: ``lqr``), as ``exo run``
    asks the scenario's: step 0 waits for that node by name, so a stranger that takes the
    states and answers them does not start the run; once started, its answers are refused."""
    with _plant_beside_intruder() as (plant, executor):
        assert plant.get_parameter("controller").value == plant.active_controller == "lqr"
        assert plant.waited_nodes == ("lqr",)
        # It names what runs instead: asking that node is for the user to choose.
        assert plant.unconnected() == [
            "lqr is not running (the controller the plant asks; intruder runs: "
            "-p controller:=intruder asks it)"
        ]
        plant.start()  # started anyway: the stranger's answers are not the step's
        spin_until(executor, lambda: plant.finished)
        assert plant.core.step_index == 0
        assert plant.faults["wrong_sender"] >= 1


@pytest.mark.parametrize(
    "overrides, name",
    [
        ([Parameter("control_period_s", value=0.0)], "control_period_s"),
        ([Parameter("substeps", value=-1)], "substeps"),
        ([Parameter("model", value="quadruped")], "model"),
        ([Parameter("effort_limit_n_m", value=-1.0)], "effort_limit_n_m"),
        (
            [
                Parameter("model", value="leg7"),
                Parameter("reference_amplitudes_deg", value=[0.0, 0.0, 0.0, -150.0, 0.0, 0.0, 0.0]),
            ],
            "reference_amplitudes_deg",
        ),
        ([Parameter("reference_period_s", value=2.0)], "reference_period_s"),
        # The rule a value breaks, not its range's lower bound (">= 0"):
        ([Parameter("control_period_s", value=-1.0)], "control_period_s.*must be > 0$"),
        ([Parameter("control_period_s", value=math.nan)], "control_period_s.*must be > 0$"),
        ([Parameter("command_timeout_s", value=-1.0)], "command_timeout_s.*must be > 0$"),
        ([Parameter("substeps", value=-1)], r"substeps.*must be >= 1 \(0: the model's default\)"),
        # Finite but huge: a step count, the noise's range, an int64 seed.
        ([Parameter("duration_s", value=1e300)], "duration_s.*at most 5000000"),
        ([Parameter("sensor_noise_std_rad", value=1e300)], r"sensor_noise_std_rad.*\[0, 1\] rad"),
        ([Parameter("seed", value=1e20)], r"seed.*must be an integer within \["),
        ([Parameter("controller", value="/pd")], "controller.*did you mean 'pd'"),
        ([Parameter("skeleton_period_s", value=-0.02)], r"skeleton_period_s.*\(0: no skeleton\)$"),
        ([Parameter("skeleton_period_s", value=math.nan)], r"skeleton_period_s.*\[0, 1e\+06\] s"),
    ],
)
def test_invalid_plant_parameters_fail_at_start_up(overrides: list[Parameter], name: str) -> None:
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(ParameterError, match=f"'{name}"):
            PlantNode(context=context, parameter_overrides=overrides)
    finally:
        context.try_shutdown()


@pytest.mark.parametrize(
    "controller, overrides, pattern",
    [
        ("lqr", [Parameter("R", value=[1.0, 1.0, -1.0, 1.0])], "'R'.*leading minor 3"),
        ("lqr", [Parameter("Q", value=[1.0] * 7 + [-1.0])], "'Q'.*principal minor"),
        ("lqr", [Parameter("mass_scale", value=-2.0)], "'mass_scale'"),
        ("lqr", [Parameter("mass_scale", value=1e300)], r"'mass_scale'.*within \[0.01, 100\]"),
        ("lqr", [Parameter("Q", value=[1e308] + [1.0] * 7)], r"'Q'.*within \+-1e\+12"),
        ("pd", [Parameter("kd", value=[1.0, -1.0, 1.0, 1.0])], "'kd'"),
        ("pd", [Parameter("kp", value=["1", "2", "3", "4"])], "'kp'.*list of numbers"),
        (
            "smc",
            [
                Parameter("model", value="leg7"),
                Parameter("boundary_layer", value=[0.0] * 7),
            ],
            "'boundary_layer'",
        ),
        (
            "fl_lqr",
            [
                Parameter("model", value="leg7"),
                Parameter("reference_amplitudes_deg", value=[0.0, 0.0, 0.0, 0.0, 20.0, 0.0, 0.0]),
            ],
            r"'reference_amplitudes_deg'.*joint 5",
        ),
    ],
)
def test_invalid_controller_parameters_fail_at_start_up(
    controller: str, overrides: list[Parameter], pattern: str
) -> None:
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(ParameterError, match=pattern):
            ControllerNode(controller, context=context, parameter_overrides=overrides)
    finally:
        context.try_shutdown()


def _plant(*ros_args: str) -> subprocess.CompletedProcess[str]:
    """``ros2 run exo_plant plant --ros-args ROS_ARGS`` to its end, its output captured."""
    from graph_helpers import executable

    return subprocess.run(
        [executable("exo_plant", "plant"), "--ros-args", *ros_args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def _exo(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(ROOT / "exo"), *args], capture_output=True, text=True, timeout=300, check=False
    )


def _assert_one_line_error(proc: subprocess.CompletedProcess[str]) -> None:
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_score_bad_files_one_line_error(tmp_path: Path) -> None:
    _assert_one_line_error(_exo("score", str(tmp_path / "missing.mcap")))
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"this is not an mcap file at all" * 10)
    _assert_one_line_error(_exo("score", str(junk)))
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    _assert_one_line_error(_exo("score", str(empty)))


def test_score_truncated_bag(tmp_path: Path) -> None:
    """A bag cut short still scores if its complete chunks hold data, else fails in one line."""
    from exo_bringup.graph import run_graph
    from exo_controllers.config import ControllerConfig
    from exo_plant.config import PlantConfig

    bag = tmp_path / "full.mcap"
    run_graph(PlantConfig(duration_s=0.3), ControllerConfig.of(), bag)
    data = bag.read_bytes()
    head = tmp_path / "head.mcap"
    head.write_bytes(data[:40])
    _assert_one_line_error(_exo("score", str(head)))
    half = tmp_path / "half.mcap"
    half.write_bytes(data[: len(data) // 2])
    proc = _exo("score", "--json", str(half))
    if proc.returncode == 0:
        assert json.loads(proc.stdout)["scores"]
    else:
        _assert_one_line_error(proc)


def test_cli_invalid_parameter_one_line(tmp_path: Path) -> None:
    proc = _exo("sim", "--control-period", "0")
    _assert_one_line_error(proc)
    assert "control_period_s" in proc.stderr
    params = tmp_path / "p.yaml"
    params.write_text("lqr:\n  ros__parameters:\n    R: [1.0, 1.0, -1.0, 1.0]\n")
    proc = _exo("sim", "--params", str(params))
    _assert_one_line_error(proc)
    assert "leading minor 3" in proc.stderr


def test_a_crash_mid_run_keeps_the_recording(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A controller that raises mid-run ends the run with the error, and the bag is complete."""
    from exo_bringup.graph import run_graph
    from exo_controllers.config import ControllerConfig
    from exo_controllers.laws.lqr import GainScheduledLqr
    from exo_plant.config import PlantConfig

    original = GainScheduledLqr.command

    def crashing(self: GainScheduledLqr, t_ns: int, q: object, qd: object) -> object:
        if t_ns >= 30 * STEP_NS:
            raise RuntimeError("controller bug")
        return original(self, t_ns, q, qd)  # type: ignore[arg-type]

    monkeypatch.setattr(GainScheduledLqr, "command", crashing)
    bag = tmp_path / "crash.mcap"
    with pytest.raises(RuntimeError, match="controller bug"):
        run_graph(PlantConfig(duration_s=0.1), ControllerConfig.of(), bag)
    counts: dict[str, int] = {}
    for m in read_messages(bag):
        counts[m.topic] = counts.get(m.topic, 0) + 1
    assert counts["/joint_commands"] == 30  # every step answered before the crash
    assert counts["/joint_states"] == 31  # ... and the state the controller crashed on
    assert read_metadata(bag)["controller"] == "lqr"  # the file was finished, summary and all


def test_cli_reference_outside_the_joint_limits(tmp_path: Path) -> None:
    params = tmp_path / "leg.yaml"
    params.write_text(
        "/**:\n  ros__parameters:\n"
        "    reference_amplitudes_deg: [0.0, 140.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n"
    )
    proc = _exo("sim", "--model", "leg7", "--params", str(params))
    _assert_one_line_error(proc)
    assert "reference_amplitudes_deg" in proc.stderr and "joint 2" in proc.stderr


def test_each_kind_of_fault_gets_its_log_line(capfd: pytest.CaptureFixture[str]) -> None:
    """Faults of several kinds within a second: one log line each, naming the reason and its
    count; a second one of a kind within the second is counted, not logged. (One throttle for
    all reasons logged a run's first fault only: a new user's trial, 2026-12-24.)"""
    encoder = JointStateEncoder(NAMES)
    with _plant_beside_intruder(Parameter("controller", value="pd")) as (plant, _):
        plant.start()
        plant._on_command(b"\x00\x01\x00\x00garbage")
        plant._on_command(encoder.encode(0, (), (), [0.0] * 4, "stranger"))
        plant._on_command(encoder.encode(5_000_000, (), (), [0.0] * 4, "pd"))
        plant._on_command(b"\x00\x01\x00\x00more garbage")
        assert plant.faults == {"malformed": 2, "wrong_sender": 1, "stale": 1}
    err = capfd.readouterr().err
    logged = [line for line in err.splitlines() if "so far)" in line]
    assert len(logged) == 3, err
    for reason in ("malformed", "wrong_sender", "stale"):
        assert sum(f"(1 {reason} so far)" in line for line in logged) == 1, err


def test_a_run_that_passed_with_faults_says_so_as_its_last_line(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The plant process's closing line: none for a clean run, the summary for one with faults."""
    clean = SimpleNamespace(start_failure=None, verdict=None, faults={}, summary="run complete")
    assert _verdict_status(clean) == 0  # type: ignore[arg-type]
    assert capsys.readouterr().err == ""
    faults = {"late": 2, "wrong_sender": 1}
    faulty = SimpleNamespace(
        start_failure=None, verdict=None, faults=faults, summary="run complete; faults: late 2"
    )
    assert _verdict_status(faulty) == 0  # type: ignore[arg-type]
    assert capsys.readouterr().err == "plant: run complete; faults: late 2\n"


@pytest.mark.parametrize(
    ("asks", "verdict"),
    [
        # The model's own (lqr), not running: the run has failed at step 0's timeout.
        # (Why it does not answer depends on what else runs in the domain: not asserted.)
        ([], "ended at step 0 of 2: controller 'lqr' no longer answers ("),
        (["-p", "controller:=''"], "steps had no valid command"),  # any: every step times out
    ],
)
def test_a_plant_process_whose_run_failed_exits_3(asks: list[str], verdict: str) -> None:
    """No controller at all: the steps time out, and the plant says so and exits with 3."""
    result = _plant(
        "-p",
        "duration_s:=0.002",
        "-p",
        "command_timeout_s:=0.05",
        "-p",
        "wait_for_subscribers:=0",
        *asks,
    )
    assert result.returncode == 3, result.stderr
    assert verdict in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize(
    "how",
    [
        ["-p", "durration_s:=0.01"],
        ["-p", "plant:durration_s:=0.01"],
        ["--params-file", "OWN"],
    ],
)
def test_a_node_refuses_a_mistyped_parameter_given_to_it(tmp_path: Path, how: list[str]) -> None:
    """ROS ignores a parameter a node does not declare; exostack's nodes refuse it by name."""
    own = tmp_path / "own.yaml"
    own.write_text("plant:\n  ros__parameters: {durration_s: 0.01}\n")
    args = [str(own) if a == "OWN" else a for a in how]
    result = _plant(*args, "-p", "wait_for_subscribers:=0")
    assert result.returncode == 2, result.stderr
    line = result.stderr.strip().splitlines()[-1]
    assert line.startswith("plant: invalid parameter 'durration_s'")
    assert "(did you mean 'duration_s'?)" in line and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (None, "No such file or directory"),
        (b"plant: {ros__parameters: [1, 2\n", "not valid YAML at line 2"),
        (b"- just\n- a list\n", "must map node names to their sections"),
        (b"plant:\n  ros__parameters: {duration_s: 0.01}\n# \xff\n", "not UTF-8 text"),
    ],
    ids=["missing", "malformed", "list", "not-utf8"],
)
def test_a_params_file_that_cannot_be_read_is_one_line(
    tmp_path: Path, content: bytes | None, expected: str
) -> None:
    """rcl printed its own "Failed to parse global arguments" before the node's line: the file
    is now checked before rcl reads it, and refused in one line naming it (status 2)."""
    path = tmp_path / "p.yaml"
    if content is not None:
        path.write_bytes(content)
    result = _plant("--params-file", str(path))
    assert result.returncode == 2, result.stderr
    _assert_one_line_error(result)
    assert result.stderr.startswith(f"plant: cannot read --params-file {path}")
    assert expected in result.stderr


def test_a_shared_section_may_hold_other_nodes_keys(tmp_path: Path) -> None:
    """``/**`` is read by every node of a scenario: a key another node takes is no typo here."""
    shared = tmp_path / "shared.yaml"
    shared.write_text("/**:\n  ros__parameters: {nodes: 10, duration_s: 0.002}\n")
    result = _plant(
        "--params-file",
        str(shared),
        "-p",
        "wait_for_subscribers:=0",
        "-p",
        "command_timeout_s:=0.05",
        "-p",
        "max_unanswered_share:=1.0",
    )
    assert result.returncode == 0, result.stderr


def _copy(src: Path, dst: Path, keep: Callable[[str], bool], edit: Any = None) -> Path:
    """``src`` rewritten to ``dst`` with only the topics ``keep`` accepts (``edit`` may change
    the bytes of a message, or drop it with None: ``edit(topic, index, data) -> data``)."""
    from exo_bag.writer import BagWriter

    seen: dict[str, int] = {}
    with BagWriter(dst, {"test": "copy"}) as writer:
        for m in read_messages(src):
            if not keep(m.topic):
                continue
            if m.topic not in seen:
                writer.add_topic(m.topic, m.type_name)
                seen[m.topic] = 0
            data = m.data if edit is None else edit(m.topic, seen[m.topic], m.data)
            seen[m.topic] += 1
            if data is not None:
                writer.write(m.topic, data, m.log_time_ns)
    return dst


def test_exo_score_says_what_it_found_in_the_bag(tmp_path: Path) -> None:
    """Issue 14, bags and scoring: each finding is a note; no reference exits 4."""
    from exo_bringup.graph import run_graph
    from exo_controllers.config import ControllerConfig
    from exo_plant.config import PlantConfig

    full = tmp_path / "full.mcap"
    run_graph(PlantConfig(duration_s=0.1), ControllerConfig.of(), full)
    whole = json.loads(_exo("score", "--json", str(full)).stdout)
    assert "notes" not in whole

    cut = tmp_path / "cut.mcap"
    cut.write_bytes(full.read_bytes()[: int(full.stat().st_size * 0.9)])
    proc = _exo("score", "--json", str(cut))
    if proc.returncode == 0:  # the cut left complete chunks
        assert any("cut off" in n for n in json.loads(proc.stdout)["notes"])

    no_ref = _copy(full, tmp_path / "no_ref.mcap", lambda t: t != "/reference")
    proc = _exo("score", "--json", str(no_ref))
    assert proc.returncode == 4, proc.stderr
    assert "note: no /reference: tracking errors cannot be computed" in proc.stderr
    assert "the tracking scores cannot be computed" in proc.stderr

    no_truth = _copy(full, tmp_path / "no_truth.mcap", lambda t: not t.startswith("/ground"))
    proc = _exo("score", "--json", str(no_truth))
    assert proc.returncode == 0
    assert any(
        "measured states are taken as the true" in n for n in json.loads(proc.stdout)["notes"]
    )

    no_cmd = _copy(full, tmp_path / "no_cmd.mcap", lambda t: t != "/joint_commands")
    notes = json.loads(_exo("score", "--json", str(no_cmd)).stdout)["notes"]
    assert any(n.startswith("no /joint_commands") for n in notes)

    # A run stopped by a signal leaves a whole file without the plant's plant/summary.
    stopped = _copy(full, tmp_path / "stopped.mcap", lambda t: t != "/diagnostics")
    notes = json.loads(_exo("score", "--json", str(stopped)).stdout)["notes"]
    assert any(n.startswith("the run did not finish (no plant/summary") for n in notes), notes

    def nan_at_5(topic: str, index: int, data: bytes) -> bytes:
        if topic != "/ground_truth/joint_states" or index != 5:
            return data
        from exo_core.joint_state_cdr import JointStateEncoder, decode_joint_state

        msg = decode_joint_state(data)
        q = msg.position.tolist()
        q[1] = float("nan")
        return JointStateEncoder(list(msg.names)).encode(
            msg.t_ns, q, msg.velocity.tolist(), msg.effort.tolist(), msg.frame_id
        )

    def refused(topic: str, index: int, data: bytes) -> bytes | None:
        """No /reference for states 10-12, as in a bag of a controller that published it."""
        return None if topic == "/reference" and index in (10, 11, 12) else data

    gaps = _copy(full, tmp_path / "gaps.mcap", lambda t: True, refused)
    proc = _exo("score", "--json", str(gaps))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert any(
        n.startswith("3 of 101 states have no /reference sample (first at 0.010000 s")
        and n.endswith("those steps are left out of the scores")
        for n in out["notes"]
    ), out["notes"]

    nan = _copy(full, tmp_path / "nan.mcap", lambda t: True, nan_at_5)
    out = json.loads(_exo("score", "--json", str(nan)).stdout)
    assert any(n.startswith("1 of 101 samples dropped") for n in out["notes"])
    assert all(
        v is not None and math.isfinite(v)
        for joint in out["scores"]["joints"].values()
        for v in joint.values()
    )


def test_replay_of_a_topic_the_bag_lacks_is_one_line(tmp_path: Path) -> None:
    from exo_bringup.graph import run_graph
    from exo_controllers.config import ControllerConfig
    from exo_plant.config import PlantConfig

    bag = tmp_path / "r.mcap"
    run_graph(PlantConfig(duration_s=0.01), ControllerConfig.of(), bag)
    proc = _exo("replay", str(bag), "--topics", "/nosuch")
    _assert_one_line_error(proc)
    assert "/nosuch: not in" in proc.stderr


def test_a_bag_under_an_existing_file_is_one_line(tmp_path: Path) -> None:
    (tmp_path / "afile").write_text("")
    proc = _exo("run", "--duration", "0.01", "--bag", str(tmp_path / "afile" / "x.mcap"))
    _assert_one_line_error(proc)
    assert "cannot use" in proc.stderr and "afile" in proc.stderr


def test_a_plant_stopped_before_its_last_step_says_so() -> None:
    """SIGTERM mid-run: one line and status 143, never the 0 of a finished run."""
    import signal

    from graph_helpers import executable

    proc = subprocess.Popen(
        [
            executable("exo_plant", "plant"),
            "--ros-args",
            "-p",
            "duration_s:=100.0",
            "-p",
            "wait_for_subscribers:=0",
            "-p",
            "command_timeout_s:=0.05",
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stderr is not None
    for line in proc.stderr:  # stepping: each step times out (no controller)
        if "controller timeout" in line:
            break
    proc.send_signal(signal.SIGTERM)
    rest = proc.communicate(timeout=60)[1]
    assert proc.returncode == 128 + signal.SIGTERM, rest[-2000:]
    assert "plant: SIGTERM; stopped" in rest and "Traceback" not in rest


def test_a_diverging_model_ends_the_run_at_its_last_usable_state(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """A control period ssp4 cannot follow: the run stops and fails, no NaN state is sent.

    The same verdict from ``exo sim`` and ``exo run`` (the plant node's), status 3, and the
    bag ends at the last usable state.
    """
    from exo_bringup.cli import main

    flags = ["--control-period", "0.05", "--duration", "0.3", "--controller", "lqr"]
    assert main(["sim", *flags]) == 3
    sim_err = capfd.readouterr().err
    assert "exo sim: the model diverged at t=0.15 s" in sim_err, sim_err
    bag = tmp_path / "diverged.mcap"
    assert main(["run", *flags, "--bag", str(bag)]) == 3
    run_err = capfd.readouterr().err
    assert "exo run: the model diverged at t=0.15 s" in run_err, run_err
    assert "Traceback" not in sim_err + run_err
    states = [m.msg for m in read_messages(bag, ["/joint_states"])]
    assert [ns_from_stamp(s.header.stamp) for s in states] == [0, 50_000_000, 100_000_000]
    assert all(math.isfinite(v) for s in states for v in (*s.position, *s.velocity))
    diagnostics = [m.msg for m in read_messages(bag, ["/diagnostics"])]
    assert any(s.name == "plant/diverged" for d in diagnostics for s in d.status)


_EMPTY_SENDER = """
import pathlib, sys
import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from exo_core.ros.messages import LOCKSTEP_QOS

here = pathlib.Path(sys.argv[1])
ready, go, sent, stop = (here / name for name in ("ready", "go", "sent", "stop"))
rclpy.init()
node = Node("empty_sender")
topics = ("/joint_commands", "/joint_states")
pubs = [node.create_publisher(JointState, t, LOCKSTEP_QOS) for t in topics]
while min(p.get_subscription_count() for p in pubs) < 1:
    rclpy.spin_once(node, timeout_sec=0.05)
ready.write_text("")
while not go.exists():
    rclpy.spin_once(node, timeout_sec=0.05)
for p in pubs:
    p.publish(b"")  # a zero-length message: no CDR header at all
sent.write_text("")
while not stop.exists():
    rclpy.spin_once(node, timeout_sec=0.05)
"""


def test_an_empty_message_from_another_process_disturbs_no_run(tmp_path: Path) -> None:
    """A zero-length message on the lockstep topics in the middle of a run loses nothing.

    Across processes Fast DDS delivers neither the empty message nor anything after it from
    that publisher (measured, see docs/architecture.md): the sender silences itself. Were it
    delivered, the plant would count it ``malformed`` and the controller refuse it. The sender
    sends once the plant has sent its first state, and the controller joins the executor only
    after that, so the empty messages go out mid-run on any machine.
    """
    import sys

    from exo_bringup.graph import make_controller_node, make_plant_node
    from exo_controllers.config import ControllerConfig
    from exo_plant.config import PlantConfig

    script = tmp_path / "empty_sender.py"
    script.write_text(_EMPTY_SENDER)
    sender = subprocess.Popen([sys.executable, str(script), str(tmp_path)])
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        plant = make_plant_node(context, PlantConfig(duration_s=0.05), command_timeout_s=600.0)
        controller = make_controller_node(context, ControllerConfig.of())
        executor = EventsExecutor(context=context)
        executor.add_node(plant)
        spin_until(
            executor,
            lambda: (
                (tmp_path / "ready").exists()  # the sender's publishers are matched
                and plant._state_pub.get_subscription_count() >= 1
                and controller._cmd_pub.get_subscription_count() >= 1
                and plant.count_publishers("/joint_commands") >= 2  # with the sender's
                and controller.count_publishers("/joint_states") >= 2
            ),
        )
        plant.start()
        (tmp_path / "go").write_text("")
        spin_until(executor, lambda: (tmp_path / "sent").exists())
        executor.add_node(controller)
        spin_until(executor, lambda: plant.finished)
        assert plant.core.stats == {"answered": 50, "unanswered": 0, "saturated": 0}
        assert set(plant.faults) <= {"malformed"} and sum(plant.faults.values()) <= 1
        assert set(controller.refused) <= {"undecodable"} and controller.refused.total() <= 1
        assert plant.verdict is None
        executor.shutdown()
        for node in (plant, controller):
            node.destroy_node()
    finally:
        (tmp_path / "stop").write_text("")
        sender.wait(timeout=30)
        context.try_shutdown()
