"""The plant node: publishes sim time and joint states, steps in lockstep with the controller.

Topics (all reliable, keep-last 1000):
  /clock                      rosgraph_msgs/Clock       sim time t_k, published before each state
  /reference                  sensor_msgs/JointState    what to track at t_k, before each state:
                                                        position q0, velocity qd0, effort the
                                                        nominal u0 (inverse dynamics of the
                                                        plant's model without friction, or the
                                                        gait's own inputs; zero where nothing
                                                        acts), every coordinate
  /joint_states               sensor_msgs/JointState    measured q (with sensor noise), qd, and
                                                        the effort applied over the last period
  /ground_truth/joint_states  sensor_msgs/JointState    the true q, qd (for scoring)
  /diagnostics                diagnostic_msgs/DiagnosticArray  rejected or missing commands
  /ground_reaction            geometry_msgs/WrenchStamped  prosthesis3: the belt's force on the
                                                        foot, N (force.x forward, force.z up)
  /capacitor                  sensor_msgs/BatteryState  prosthesis3: the knee's ultracapacitor
                                                        (voltage V, current A into it, charge
                                                        and capacity Ah, percentage of the
                                                        initial energy); both before /joint_states
  /skeleton                   visualization_msgs/MarkerArray  the model's skeleton at the true
                                                        state in frame ``world``, every
                                                        ``skeleton_period_s`` of sim time, after
                                                        the state (exo_plant.skeleton,
                                                        nodes/skeleton_markers.py)
  /joint_commands  (sub)      sensor_msgs/JointState    name + effort, stamp = the state answered
  /hip_force       (sub)      geometry_msgs/WrenchStamped  force.x fore-aft, N, held from its stamp;
                                                        an open input: taken from any node (the
                                                        perturbation node, a script of one's own)
  /controller_switch (sub)    std_msgs/String           the controller to hand control to

Controller switching (like ros2_control's switch_controller, with standard interfaces only):
several controller nodes may run at once; the plant addresses each state to the active one by
its node name in ``header.frame_id`` and only that controller answers (each answer carries the
answering controller's name in its own ``frame_id``, so the bag records who answered every
step). The active controller is the live parameter ``controller`` (by default the model's own,
``exo run`` and the launch file set the scenario's; "" addresses any; answers signed by
another node are refused as ``wrong_sender``, and step 0 waits for it by name):
``ros2 param set /plant controller NAME`` is accepted only when NAME runs (takes
``/joint_states``) and is active (publishes ``/joint_commands``; the project's lifecycle
controllers hold that publisher only while active), else refused with the reason, and an
accepted one takes effect at the next state the plant publishes, so no step goes unanswered or
is answered twice. A name on ``/controller_switch`` sets the same parameter; its refusal goes to
``/diagnostics`` (``plant/controller``), as a topic cannot answer.

Parameters: every field of ``exo_plant.config.PlantConfig`` (what is simulated; read-only)
and of ``exo_plant.config.PlantNodeOptions`` (how the node runs); ``ros2 param describe
/plant NAME`` gives each one's description from those docstrings. ``command_timeout_s``,
``real_time_factor``, ``wait_for_subscribers`` and ``controller`` are live: ``ros2 param set``
takes effect at once (``controller`` at the next step). The defaults of ``PlantConfig`` are
the model's own policy (``exo_plant.policy``: prosthesis3 at 20 kHz with exact sensors,
walker9's cycles over ``duration_s``), under the params file and ``-p``, as every other entry
point has them.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSCompatibility, QoSProfile, qos_check_compatible
from rclpy.topic_endpoint_info import TopicEndpointInfo
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import BatteryState, JointState
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from exo_core.config import TAPS_SUFFIX, shown
from exo_core.errors import CommandError, ParameterError
from exo_core.joint_state_cdr import (
    CdrError,
    EffortReader,
    JointStateEncoder,
    decode_joint_state,
)
from exo_core.ros.entry import run_node
from exo_core.ros.messages import (
    LOCKSTEP_QOS,
    REPORT_QOS,
    diagnostic,
    ns_from_stamp,
    raw_publish,
)
from exo_core.ros.params import declare_config, follow_config
from exo_core.ros.quiet import QuietAtShutdown
from exo_core.ros.throttle import Throttle, Throttles
from exo_core.sensor_cdr import (
    BatteryReading,
    BatteryStateEncoder,
    WrenchStampedEncoder,
    encode_clock,
)
from exo_core.units import NS_PER_S
from exo_plant.config import PlantConfig, PlantNodeOptions, check_node_name
from exo_plant.connection import GraphView, matched_counts, reporters, unmatched
from exo_plant.nodes.policy_defaults import PolicyDefaults
from exo_plant.nodes.skeleton_markers import SkeletonMarkers
from exo_plant.plant_core import FAULT_KEY_PREFIX, SUMMARY_STATUS, Measurement, PlantCore
from exo_plant.policy import ModelPolicy, model_policy
from exo_plant.skeleton import next_due_ns

ACK_TIMEOUT_S = 10.0  # s, at exit: how long subscribers get to acknowledge the last messages
COMMAND_STATUS = "plant/command"
HIP_FORCE_STATUS = "plant/hip_force"
CONTROLLER_STATUS = "plant/controller"
FALL_STATUS = "plant/fall"
DIVERGED_STATUS = "plant/diverged"
BACKUP_STATUS = "plant/knee_backup"
PACE_STATUS = "plant/pace"
PACE_LAG_S = 1.0
"""Wall s a paced run may fall behind its pace before the plant says so (once)."""
LIVE_OPTIONS = ("command_timeout_s", "real_time_factor", "wait_for_subscribers", "controller")
"""The ``PlantNodeOptions`` that ``ros2 param set`` may change during a run."""


class PlantNode(QuietAtShutdown, Node):
    """Thin adapter around ``PlantCore``."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__("plant", **kwargs)  # type: ignore[arg-type]
        policy = PolicyDefaults(self, ModelPolicy.plant_defaults)
        self.config: PlantConfig = declare_config(self, PlantConfig, defaults=policy)
        # The controller asked by default is the model's own, as a scenario's (ModelPolicy).
        own = model_policy(self.config.model).plant_node_defaults()
        self.options: PlantNodeOptions = declare_config(
            self, PlantNodeOptions, defaults=own, live=LIVE_OPTIONS
        )
        self.active_controller = self.options.controller
        self._pending_switch: str | None = None
        self.core = PlantCore(self.config)
        # /reference goes out with every state: tabulate it now, not inside step 0's wait.
        self.core.reference_table  # noqa: B018 - built on first access
        if (note := self.core.past_reference) is not None:
            self.get_logger().warning(note)
        self.finished = False
        self.verdict: str | None = None  # why the run failed (PlantCore.verdict), once finished
        self.summary = ""  # the run's last word on /diagnostics, once finished
        self.on_finished: Callable[[], None] | None = None
        # Whoever runs the plant in its own loop (the in-process graph) may hold it: asked
        # before each step, True leaves the step untaken and calls on_held (once).
        self.hold_requested: Callable[[], bool] | None = None
        self.on_held: Callable[[], None] | None = None
        self.held = False
        self.published = 0
        self.commands_received = 0  # every message on /joint_commands, used or not
        self.final_answered = False  # the addressed controller answered the final state
        self.faults: dict[str, int] = {}
        self._fault_reported: dict[str, int] = {}  # reason: the step it was last reported at
        # One log throttle per fault reason: a flood of one kind must not hide the others (a
        # new user's trial, 2026-12-24: a shared one logged the first fault of the run only).
        self._fault_logs = Throttles(1.0)
        self.switches_refused = 0  # /controller_switch requests refused (_controller_status)
        self._switch_log = Throttle(1.0)
        self._switch_logged = 0
        self._switch_reported: int | None = None
        self.diagnostics_published = 0
        self._names = list(self.core.joint_names)
        # JointStates go out as CDR built here (see joint_state_cdr: 2x faster than rclpy).
        self._encoder = JointStateEncoder(self._names)
        self._answers = EffortReader(self.core.command_names)  # the asked controller's answers
        self._clock_pub = self.create_publisher(ClockMsg, "/clock", LOCKSTEP_QOS)
        self._ref_pub = self.create_publisher(JointState, "/reference", LOCKSTEP_QOS)
        self._state_pub = self.create_publisher(JointState, "/joint_states", LOCKSTEP_QOS)
        self._truth_pub = self.create_publisher(
            JointState, "/ground_truth/joint_states", LOCKSTEP_QOS
        )
        self._diag_pub = self.create_publisher(
            DiagnosticArray,
            "/diagnostics",
            LOCKSTEP_QOS,
        )
        # Every step's messages are serialized here and go straight to rclpy's handle.
        self._send_clock = raw_publish(self._clock_pub)
        self._send_reference = raw_publish(self._ref_pub)
        self._send_state = raw_publish(self._state_pub)
        self._send_truth = raw_publish(self._truth_pub)
        # Models with sensors of their own (prosthesis3): the belt force and the capacitor.
        self._grf_pub = self._cap_pub = None
        self._backup_reported = False
        if self.core.measure().ground_reaction is not None:
            self._grf_pub = self.create_publisher(WrenchStamped, "/ground_reaction", LOCKSTEP_QOS)
            self._cap_pub = self.create_publisher(BatteryState, "/capacitor", LOCKSTEP_QOS)
            self._send_ground = raw_publish(self._grf_pub)
            self._send_capacitor = raw_publish(self._cap_pub)
            # Serialized in place (exo_core.sensor_cdr): rclpy's conversion of the two cost
            # about 28 us a step.
            self._grf_encoder = WrenchStampedEncoder("treadmill")
            self._cap_encoder = BatteryStateEncoder(
                technology=BatteryState.POWER_SUPPLY_TECHNOLOGY_UNKNOWN, present=True
            )
            self._cap_prev: tuple[int, float] | None = None
        # The skeleton, every skeleton_period_s of sim time (none for a model without one).
        self.skeletons_published = 0
        self._skeleton_pub = None
        self._skeleton_period_ns = self.options.skeleton_period_ns
        self._skeleton_due_ns = 0
        skeleton = self.core.skeleton if self._skeleton_period_ns else None
        if skeleton is not None:
            self._skeleton_markers = SkeletonMarkers(skeleton.layout)
            self._skeleton_pub = self.create_publisher(MarkerArray, "/skeleton", LOCKSTEP_QOS)
        self.create_subscription(
            JointState, "/joint_commands", self._on_command, LOCKSTEP_QOS, raw=True
        )
        self.create_subscription(WrenchStamped, "/hip_force", self._on_hip_force, LOCKSTEP_QOS)
        self.create_subscription(String, "/controller_switch", self._on_switch, LOCKSTEP_QOS)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._started = False
        self._created = time.monotonic()
        self._waiting_log = Throttle(5.0)
        # The matches reported by each waited node with a helper (exo_plant.connection).
        self._reports: dict[str, dict[str, int]] = {}
        self._report_subs: set[str] = set()
        self.start_failure: str | None = None  # why step 0 never came (start_timeout_s)
        self._waiting_since = 0.0
        self._pending: object | None = None  # effort accepted for the current step (paced mode)
        self._behind_reported = False  # the run said it cannot keep its pace (_report_behind)
        self._wall0 = 0.0
        self._watchdog = self.create_timer(
            self._watchdog_period_s(), self._on_watchdog, clock=steady
        )
        # Paced runs step on this timer; it is stopped while the run is unpaced (rtf 0).
        self._pacer = self.create_timer(
            self.config.control_period_s / (self.rtf or 1.0),
            self._on_pace,
            clock=steady,
            autostart=self.rtf > 0.0,
        )
        follow_config(self, lambda: self.options, self._apply_options)
        self.add_on_set_parameters_callback(self._check_switch)  # runs before follow_config's

    # -- options ------------------------------------------------------------------------------
    @property
    def timeout_s(self) -> float:
        """``command_timeout_s``, wall s."""
        return self.options.command_timeout_s

    @property
    def rtf(self) -> float:
        """``real_time_factor`` (0: unpaced)."""
        return self.options.real_time_factor

    @property
    def wait_for(self) -> int:
        """``wait_for_subscribers``."""
        return self.options.wait_for_subscribers

    @property
    def autostart(self) -> bool:
        """``autostart``."""
        return self.options.autostart

    @property
    def exit_when_done(self) -> bool:
        """``exit_when_done``."""
        return self.options.exit_when_done

    @property
    def waited_nodes(self) -> tuple[str, ...]:
        """The nodes step 0 waits for: ``wait_for_nodes`` and the controller it asks.

        A plant started by hand asks its model's own controller (or ``controller``) and so
        waits for it by name, not for whichever node takes ``/joint_states`` first; with
        ``wait_for_subscribers`` 0 (start at once) it waits for none but ``wait_for_nodes``.
        """
        waited = self.options.wait_for_nodes
        asked = self.active_controller
        if not asked or asked in waited or self.wait_for == 0:
            return waited
        return (*waited, asked)

    def _watchdog_period_s(self) -> float:
        return min(0.05, self.timeout_s / 4)

    def _apply_options(self, options: PlantNodeOptions) -> None:
        """Make the live options take effect (after ``ros2 param set``)."""
        old, self.options = self.options, options
        if options.command_timeout_s != old.command_timeout_s:
            self._watchdog.timer_period_ns = round(self._watchdog_period_s() * NS_PER_S)
            self._watchdog.reset()
        if options.real_time_factor != old.real_time_factor:
            self._repace()
        if options.controller != old.controller:  # _check_switch accepted it
            self._pending_switch = options.controller

    def _check_switch(self, parameters: list[Parameter]) -> SetParametersResult:
        """Accept a new ``controller`` only if it names a running, active controller."""
        for parameter in parameters:
            if parameter.name == "controller" and parameter.value != self.options.controller:
                refusal = self._switch_refusal(parameter.value)
                if refusal is not None:
                    return SetParametersResult(successful=False, reason=refusal)
        return SetParametersResult(successful=True)

    def _repace(self) -> None:
        """Pace the run at the current ``real_time_factor`` from the current step on."""
        self._behind_reported = False  # a new pace: say again if it cannot be kept
        if self.rtf > 0.0:
            self._wall0 = time.monotonic() - self.core.t_ns * 1e-9 / self.rtf  # due now
            self._pacer.timer_period_ns = round(self.config.control_period_ns / self.rtf)
            self._pacer.reset()
            return
        self._pacer.cancel()
        if self._pending is not None and not self.finished:  # answered, waiting for its tick
            effort, self._pending = self._pending, None
            self._step(None if effort is False else effort)

    # -- lockstep -----------------------------------------------------------------------------
    def start(self) -> None:
        """Publish step 0 (the watchdog calls it once the subscribers are there)."""
        if self._started:
            return
        self._started = True
        self._wall0 = time.monotonic()
        self._publish_state()

    def _publish_state(self) -> None:
        m = self.core.measure()
        self._send_clock(encode_clock(m.t_ns))  # serialized here (sensor_cdr)
        if self._pending_switch is not None:  # a switch takes effect at the next control step
            self.active_controller, self._pending_switch = self._pending_switch, None
            self._controller_status(
                DiagnosticStatus.OK, f"active controller: {self.active_controller}", m.t_ns
            )
        if self._grf_pub is not None:
            self._publish_sensors(m)
        encode = self._encoder.encode  # float64 arrays are written as they are
        q0, qd0, u0 = self.core.reference_at(m.t_ns)
        self._send_reference(encode(m.t_ns, q0, qd0, self.core.on_every_coordinate(u0), ""))
        qd, effort = m.qd, m.effort_applied
        # header.frame_id addresses the state to the active controller ("": any controller).
        self._send_state(encode(m.t_ns, m.q_measured, qd, effort, self.active_controller))
        self._send_truth(encode(m.t_ns, m.q_true, qd, effort))
        if self._skeleton_pub is not None and m.t_ns >= self._skeleton_due_ns:
            self._publish_skeleton(m.t_ns)
        self.published += 1
        self._waiting_since = time.monotonic()
        if self.core.done:
            if self.core.fallen_ns is not None:
                self.diagnostics_published += 1
                self._diag_pub.publish(
                    diagnostic(
                        FALL_STATUS,
                        DiagnosticStatus.ERROR,
                        f"the model fell at t={self.core.fallen_ns} ns; run ended",
                        self.core.fallen_ns,
                        [("t_ns", str(self.core.fallen_ns))],
                    )
                )
            self._finish()

    def _publish_skeleton(self, t_ns: int) -> None:
        """``/skeleton`` at the current state; the next one is due a period later."""
        pose = self.core.skeleton_pose()
        if pose is None:
            return
        # Serialized in place (skeleton_markers): rclpy's own conversion costs as much as a step.
        self._skeleton_pub.publish(self._skeleton_markers.encode(pose, t_ns))  # type: ignore[union-attr]
        self.skeletons_published += 1
        self._skeleton_due_ns = next_due_ns(t_ns, self._skeleton_period_ns)

    def _publish_sensors(self, m: Measurement) -> None:
        """``/ground_reaction`` and ``/capacitor`` of the current step."""
        ground, knee, t_ns = m.ground_reaction, m.knee_energy, m.t_ns
        if ground is None or knee is None:  # a model without sensors of its own
            return
        self._send_ground(
            self._grf_encoder.encode(t_ns, (ground.fx_n, 0.0, ground.fz_n), (0.0, 0.0, 0.0))
        )
        charge_c = knee.capacitor_c
        # Current into the capacitor over the last period (BatteryState: negative discharging).
        current = 0.0
        if self._cap_prev is not None and t_ns > self._cap_prev[0]:
            current = (charge_c - self._cap_prev[1]) * NS_PER_S / (t_ns - self._cap_prev[0])
        self._cap_prev = (t_ns, charge_c)
        drive = self.core.model.drive  # type: ignore[attr-defined]
        capacity_ah = drive.initial_charge_c / 3600.0
        reading = BatteryReading(
            voltage=knee.capacitor_v,
            current=current,
            charge=charge_c / 3600.0,  # Ah
            capacity=capacity_ah,
            design_capacity=capacity_ah,
            percentage=knee.capacitor_j / drive.energy_j(drive.initial_charge_c),
            status=BatteryState.POWER_SUPPLY_STATUS_CHARGING
            if current > 0.0
            else BatteryState.POWER_SUPPLY_STATUS_DISCHARGING,
        )
        self._send_capacitor(self._cap_encoder.encode(t_ns, reading))
        if m.drive is not None and m.drive.backup and not self._backup_reported:
            self._backup_reported = True
            self.diagnostics_published += 1
            message = (
                f"capacitor at {knee.capacitor_v:.3f} V is discharged: the knee runs on the "
                "backup supply, the capacitor is bypassed for the rest of the run"
            )
            self.get_logger().warning(message)
            self._diag_pub.publish(
                diagnostic(
                    BACKUP_STATUS,
                    DiagnosticStatus.WARN,
                    message,
                    t_ns,
                    [("since_ns", str(self.core.backup_since_ns)), ("mode", "backup")],
                )
            )

    def _step(self, effort: object | None) -> None:
        if self.held or (self.hold_requested is not None and self.hold_requested()):
            if not self.held:  # the graph stops here: this step is not taken, nor published
                self.held = True
                if self.on_held is not None:
                    self.on_held()
            return
        self.core.advance(effort)  # type: ignore[arg-type]
        diverged_ns = self.core.diverged_ns
        if diverged_ns is None:
            self._publish_state()
            return
        # No state is published past the last usable one; the verdict says why the run ended.
        self.diagnostics_published += 1
        self._diag_pub.publish(
            diagnostic(
                DIVERGED_STATUS,
                DiagnosticStatus.ERROR,
                f"the model diverged at t={diverged_ns} ns; run ended at the last usable state",
                self.core.t_ns,
                [("t_ns", str(diverged_ns)), ("last_step", str(self.core.step_index))],
            )
        )
        self._finish()

    def _on_command(self, data: bytes) -> None:
        self.commands_received += 1
        if self.finished:
            self._note_final_answer(data)
            return
        if not self._started:
            return
        now = self.core.t_ns
        # Only a decodable answer, signed by the addressed controller, for this step is the
        # step's answer; anything else is counted by reason and the step keeps waiting.
        addressed = self.active_controller
        # The addressed controller's answer as its encoder writes it is read in place (one
        # layout); anything else is decoded in full.
        fast = self._answers.read(data, addressed) if addressed else None
        names: tuple[str, ...]
        efforts: Sequence[float]
        if fast is not None:
            t_ns, efforts = fast
            names = self.core.command_names
        else:
            try:
                msg = decode_joint_state(data)
            except CdrError as err:
                self._fault("malformed", f"undecodable command: {err}", now)
                return
            if addressed and msg.frame_id != addressed:
                self._fault(
                    "wrong_sender",
                    f"command signed {shown(msg.frame_id)!r}; the step is addressed to "
                    f"{addressed!r}",
                    now,
                )
                return
            t_ns, names, efforts = msg.t_ns, msg.names, msg.effort.tolist()
        if t_ns < now:
            self._fault("late", f"command for t={t_ns} ns arrived at t={now} ns", now)
            return
        if t_ns > now:
            self._fault("stale", f"command stamped t={t_ns} ns for step t={now} ns", now)
            return
        if self._pending is not None:
            return  # already answered (paced mode waits for the tick)
        try:
            effort = self.core.check_command(names, efforts)
        except CommandError as err:
            self._fault(err.reason, str(err), now)
            self._answer(None)
            return
        self._answer(effort)

    def _note_final_answer(self, data: bytes) -> None:
        """Note an answer to the final state.

        The plant ignores it (the run is over); the graph waits for it, so that every bag of a
        scenario holds the same messages.
        """
        try:
            msg = decode_joint_state(data)
        except CdrError:
            return
        addressed = self.active_controller
        if msg.t_ns == self.core.t_ns and (not addressed or msg.frame_id == addressed):
            self.final_answered = True

    def _answer(self, effort: object | None) -> None:
        if self.rtf == 0.0:
            self._step(effort)
        else:
            self._pending = effort if effort is not None else False

    def _on_pace(self) -> None:
        if self._pending is None or self.finished or self.rtf == 0.0:
            return
        due = self._wall0 + self.core.t_ns * 1e-9 / self.rtf
        if time.monotonic() < due:
            return
        effort, self._pending = self._pending, None
        lag_s = time.monotonic() - due
        if not self._behind_reported and lag_s > PACE_LAG_S:
            self._report_behind(lag_s)
        self._step(None if effort is False else effort)

    def _report_behind(self, lag_s: float) -> None:
        """Say once (per pace set) that the run cannot keep its ``real_time_factor``.

        A paced step waits for its time and for its answer; when the answers come later than
        the pace by more than ``PACE_LAG_S`` of wall time (``lag_s``), the run goes as fast as
        they come. The pace itself changes neither sim time nor the results (a timeout that
        made a step late does, and is reported as one); the pace a user asked for is not
        kept. At step 0 (its answer late, or timed out) no speed has been achieved yet: the
        message gives the lag alone, not "0x real time".
        """
        self._behind_reported = True
        elapsed = max(time.monotonic() - self._wall0, 1e-9)
        achieved = self.core.t_ns * 1e-9 / elapsed
        so_far = (
            f"{achieved:.2g}x real time instead of real_time_factor {self.rtf:g}"
            if self.core.t_ns > 0
            else f"step 0 taken {lag_s:.3g} s after it was due at real_time_factor {self.rtf:g}"
        )
        message = (
            f"behind its pace: {so_far} (the controller or this machine cannot keep up; the "
            "pace itself changes neither sim time nor the results)"
        )
        self.get_logger().warning(message)
        self.diagnostics_published += 1
        self._diag_pub.publish(
            diagnostic(
                PACE_STATUS,
                DiagnosticStatus.WARN,
                message,
                self.core.t_ns,
                [("achieved_rtf", f"{achieved:.3g}"), ("real_time_factor", f"{self.rtf:g}")],
            )
        )

    def _on_watchdog(self) -> None:
        if self.finished:
            return
        if not self._started:
            if self.autostart:
                self._start_when_connected()
            return
        if self._pending is None and time.monotonic() - self._waiting_since > self.timeout_s:
            # Why, when the addressed controller no longer answers (deactivated, gone).
            why = self._not_answering(self.active_controller) if self.active_controller else None
            self._fault(
                "timeout",
                f"controller timeout: no command within {self.timeout_s} s"
                + (f" ({why})" if why else ""),
                self.core.t_ns,
            )
            if why is not None and self._failed_whatever_follows():
                self._end_early(why)
                return
            self._answer(None)

    def _missing_with_this_step(self) -> int:
        """The steps without a valid command so far, this step's (unanswered, untaken) with them."""
        return self.core.stats["unanswered"] + 1

    def _failed_whatever_follows(self) -> bool:
        """Whether this step's missing answer fails the run, however many of the rest come.

        More than ``max_unanswered_share`` of the run's steps without a valid command fails it
        (``run_verdict``); counted with this one, over every step the run would take.
        """
        missing = self._missing_with_this_step()
        return missing > self.options.max_unanswered_share * self.core.n_steps

    def _end_early(self, why: str) -> None:
        """End a run that has failed for good because its controller no longer answers.

        A controller that died (or was deactivated, or lost its topics) leaves a plant started
        alone waiting ``command_timeout_s`` at every step: hours for a long run. Once the
        unanswered steps fail the run whatever follows, the plant ends it here, the step
        untaken, with the verdict and why (status 3); a run that could still pass goes on.
        """
        step, total = self.core.step_index, self.core.n_steps
        missing = self._missing_with_this_step()
        text = (
            f"ended at step {step} of {total}: controller {self.active_controller!r} no longer "
            f"answers ({why}), and the run has failed whatever follows (its {missing} missing "
            f"commands, this step's with them, are more than "
            f"{self.options.max_unanswered_share:.0%} of {total} steps)"
        )
        self.diagnostics_published += 1
        self._diag_pub.publish(
            diagnostic(
                CONTROLLER_STATUS,
                DiagnosticStatus.ERROR,
                text,
                self.core.t_ns,
                [("step", str(step)), ("n_steps", str(total))],
            )
        )
        self._finish()
        self.verdict = f"{text}; {self.verdict}" if self.verdict else text

    def graph_view(self) -> GraphView:
        """What this node sees of the graph: nodes, endpoints by topic, its own matches.

        Seeing a waited node's helper (``<name>_taps``) for the first time, it subscribes to
        that node's ``<name>/status``, whose reports say what the helper matched.
        """
        nodes = frozenset(self.get_node_names())
        for name in reporters(nodes, self.waited_nodes):
            if name not in self._report_subs:
                self._report_subs.add(name)
                self.create_subscription(
                    DiagnosticArray,
                    f"{name}/status",
                    lambda msg, name=name: self._on_report(name, msg),
                    REPORT_QOS,
                )
        own_pubs = {p.topic_name: p for p in self.publishers}
        own_subs = {s.topic_name: s for s in self.subscriptions}
        reports = {name: dict(report) for name, report in self._reports.items()}
        topics = sorted(set(own_pubs) | set(own_subs) | {t for r in reports.values() for t in r})
        subs = {t: self.get_subscriptions_info_by_topic(t) for t in topics}
        pubs = {t: self.get_publishers_info_by_topic(t) for t in topics}

        me = self.get_name()
        by_plant = {t: _never(s.qos_profile, pubs[t]) for t, s in own_subs.items()}
        by_taps = {
            name: {
                t: _never(taps[0].qos_profile, pubs[t])
                for t in report
                if (taps := [i for i in subs[t] if i.node_name == f"{name}{TAPS_SUFFIX}"])
            }
            for name, report in reports.items()
        }
        return GraphView(
            nodes=nodes,
            reports=reports,
            subscribers={t: [i.node_name for i in subs[t]] for t in topics},
            publishers={t: [i.node_name for i in pubs[t]] for t in topics},
            matched_subscriptions={t: p.get_subscription_count() for t, p in own_pubs.items()},
            matched_publishers={t: s.get_publisher_count() for t, s in own_subs.items()},
            unmatchable_subscriptions={
                t: _never(p.qos_profile, subs[t], publishing=True) for t, p in own_pubs.items()
            },
            unmatchable_publishers={me: by_plant, **by_taps},
        )

    def _on_report(self, name: str, msg: DiagnosticArray) -> None:
        """A status report of the waited node ``name``: keep what its helper matched."""
        if self._started:
            return
        for status in msg.status:
            counts = matched_counts([(kv.key, kv.value) for kv in status.values])
            if counts:
                self._reports[name] = counts

    def unconnected(self) -> list[str]:
        """What keeps step 0 back (``exo_plant.connection``); empty when all is connected."""
        missing = unmatched(
            self.graph_view(), self.waited_nodes, self.active_controller, self.get_name()
        )
        have = self._state_pub.get_subscription_count()
        if have < self.wait_for:
            missing.append(f"/joint_states: {have} of {self.wait_for} subscribers")
        return missing

    def _start_when_connected(self) -> None:
        """Start once everything is connected; say what is missing, and give up on time."""
        missing = self.unconnected()
        if not missing:
            if self.waited_nodes:
                self.get_logger().info(f"connected: {', '.join(self.waited_nodes)}; step 0 at t=0")
            self.start()
            return
        waited = time.monotonic() - self._created
        limit = self.options.start_timeout_s
        if limit > 0.0 and waited > limit:
            what = "; ".join(missing)
            self.start_failure = f"not started after {limit:g} s: waiting for: {what}"
            self.finished = True
            rclpy.try_shutdown(context=self.context)
            return
        if self._waiting_log.due():
            self.get_logger().info(f"waiting for: {'; '.join(missing)}")

    def _on_switch(self, msg: String) -> None:
        """``/controller_switch``: set the ``controller`` parameter to ``msg.data``.

        The same check and the same hand-over as ``ros2 param set /plant controller NAME``; a
        topic cannot answer, so a refusal goes to ``/diagnostics`` and the log only.
        """
        target = msg.data.strip()
        result = self.set_parameters([Parameter("controller", value=target)])[0]
        if not result.successful:
            self._controller_status(DiagnosticStatus.ERROR, result.reason, self.core.t_ns)

    def _switch_refusal(self, target: object) -> str | None:
        """Why control cannot go to ``target`` now (None: it can).

        A controller is running when its node takes ``/joint_states`` and active when it also
        publishes ``/joint_commands``: the project's controllers are lifecycle nodes that take
        the states once configured and hold that publisher only while active
        (``exo_controllers.nodes.controller_node``), and a controller of the user's own answers
        as long as it runs. "" (any controller) is a start-up value only: handed over to
        mid-run, every controller running would answer.
        """
        keeps = f"{self.active_controller or 'any controller'} keeps control"
        name = shown(str(target))
        if not isinstance(target, str) or not target:
            return (
                f"switch to {name!r} refused: name the controller to hand control to ('' "
                f"addresses any controller, at start-up only); {keeps}"
            )
        try:
            check_node_name("controller", target)
        except ParameterError as err:
            return f"switch to {name!r} refused: {err.rule}; {keeps}"
        why = self._not_answering(target)
        return None if why is None else f"switch to {name!r} refused: {why}; {keeps}"

    def _not_answering(self, target: str) -> str | None:
        """Why the controller ``target`` does not answer states now (None: it does)."""
        takes = {info.node_name for info in self.get_subscriptions_info_by_topic("/joint_states")}
        answers = {info.node_name for info in self.get_publishers_info_by_topic("/joint_commands")}
        running = takes & answers
        if target in running:
            return None
        name = shown(target)
        if target not in self.get_node_names():
            return (
                f"no such controller is running (running: {', '.join(sorted(running)) or 'none'})"
            )
        if not self._is_lifecycle_node(target):
            what = "takes the states but does not answer" if target in takes else "takes no states"
            return f"{name} {what}: not a controller"
        if target in takes:
            return (
                f"{name} is running but not active (activate it: ros2 lifecycle set /{name} "
                "activate)"
            )
        return f"{name} is not configured (ros2 lifecycle set /{name} configure, then activate)"

    def _is_lifecycle_node(self, name: str) -> bool:
        """Whether the node ``name`` (in this namespace) offers the lifecycle services."""
        try:
            services = self.get_service_names_and_types_by_node(name, self.get_namespace())
        except RuntimeError:  # rclpy's NodeNameNonExistentError: it left meanwhile
            return False
        return any(s.endswith(f"/{name}/change_state") for s, _ in services)

    def _controller_status(self, level: bytes, message: str, t_ns: int) -> None:
        """A switch's outcome on ``/diagnostics`` (and the log, for a refusal).

        Refusals come from ``/controller_switch``, which anyone can flood: they are counted
        (``switches_refused``), logged at most once a second and reported once per control step,
        as command faults are (``_fault``). An accepted switch is always said.
        """
        if level != DiagnosticStatus.OK:
            self.switches_refused += 1
            if self._switch_log.due():
                more = self.switches_refused - self._switch_logged
                self._switch_logged = self.switches_refused
                tail = f" ({more} refusals since the last line)" if more > 1 else ""
                self.get_logger().error(message + tail)
            if self._switch_reported == t_ns:
                return
            self._switch_reported = t_ns
        self.diagnostics_published += 1
        self._diag_pub.publish(
            diagnostic(
                CONTROLLER_STATUS,
                level,
                message,
                t_ns,
                [("active", self._pending_switch or self.active_controller)],
            )
        )

    def _on_hip_force(self, msg: WrenchStamped) -> None:
        try:
            self.core.set_hip_force(ns_from_stamp(msg.header.stamp), float(msg.wrench.force.x))
        except CommandError as err:
            self._fault(err.reason, f"hip force rejected: {err}", self.core.t_ns, HIP_FORCE_STATUS)

    def _fault(self, reason: str, detail: str, t_ns: int, status: str = COMMAND_STATUS) -> None:
        """Count a fault; log it (throttled) and report it on ``/diagnostics``.

        The report goes out once per reason and control step, with the count so far: a flood of
        bad messages cannot flood ``/diagnostics`` too (and slow the plant until good answers
        time out), and which reports a run has depends on sim time only.
        """
        count = self.faults[reason] = self.faults.get(reason, 0) + 1
        if self._fault_logs.due(reason):  # once a second per reason, decided cheaply
            self.get_logger().warning(f"step t={t_ns} ns: {detail} ({count} {reason} so far)")
        if self._fault_reported.get(reason) == t_ns:
            return
        self._fault_reported[reason] = t_ns
        self.diagnostics_published += 1
        self._diag_pub.publish(
            diagnostic(
                status,
                DiagnosticStatus.WARN,
                detail,
                t_ns,
                [("reason", reason), ("stamp_ns", str(t_ns)), ("count", str(self.faults[reason]))],
            )
        )

    def wait_for_delivery(self, timeout_s: float) -> bool:
        """Block until every reliable subscriber acknowledged everything published (or timeout)."""
        timeout = Duration(seconds=timeout_s)
        pubs = [self._clock_pub, self._ref_pub, self._state_pub, self._truth_pub, self._diag_pub]
        if self._grf_pub is not None and self._cap_pub is not None:
            pubs += [self._grf_pub, self._cap_pub]
        if self._skeleton_pub is not None:
            pubs.append(self._skeleton_pub)
        return all(pub.wait_for_all_acked(timeout) for pub in pubs)

    def _finish(self) -> None:
        self.finished = True
        # Said once, by whoever ran the plant: its process at exit (``main``), ``exo run`` after
        # the bag is scored; /diagnostics has each fault as it happened.
        self.verdict = self.core.verdict(self.options.max_unanswered_share)
        self.diagnostics_published += 1
        stats = self.core.stats
        # A run with faults (refused, late or missing answers) says so in its last word too.
        faults = ", ".join(f"{k} {v}" for k, v in sorted(self.faults.items()))
        self.summary = f"run complete; faults: {faults}" if faults else "run complete"
        self._diag_pub.publish(
            diagnostic(
                SUMMARY_STATUS,
                DiagnosticStatus.WARN if faults else DiagnosticStatus.OK,
                self.summary,
                self.core.t_ns,
                [(k, str(v)) for k, v in stats.items()]
                + [(f"{FAULT_KEY_PREFIX}{k}", str(v)) for k, v in self.faults.items()],
            )
        )
        if self.on_finished is not None:
            self.on_finished()


def _never(
    mine: QoSProfile, others: list[TopicEndpointInfo], publishing: bool = False
) -> list[str]:
    """The nodes of ``others`` whose endpoint can never match one of QoS ``mine``.

    ``mine`` is a publisher's when ``publishing``, else a subscription's; never means that
    ``qos_check_compatible`` says ERROR (a warning may still match).
    """
    never = []
    for other in others:
        pub, sub = (mine, other.qos_profile) if publishing else (other.qos_profile, mine)
        if qos_check_compatible(pub, sub)[0] == QoSCompatibility.ERROR:
            never.append(other.node_name)
    return never


def _exit_when_done(node: PlantNode) -> None:
    """With ``exit_when_done``, shut down after the last step, once it was delivered."""
    if not node.exit_when_done:
        return

    def finish() -> None:
        # Discovery is asymmetric: a subscriber this node counts may not have matched us yet.
        # Reliable writers resend until acknowledged, so wait for that before exiting.
        if not node.wait_for_delivery(ACK_TIMEOUT_S):
            node.get_logger().warning("some subscribers did not acknowledge every message")
        rclpy.try_shutdown(context=node.context)

    node.on_finished = finish


def _verdict_status(node: PlantNode) -> int:
    """The plant process's exit status and its last line.

    3 and the verdict when the run failed; 4 and what was missing when it never started
    (``start_timeout_s``).
    """
    if node.start_failure is not None:
        print(f"plant: {node.start_failure}", file=sys.stderr)
        return 4
    if node.verdict is None:
        if node.faults:  # a run that passed with faults says so as its last line too
            print(f"plant: {node.summary}", file=sys.stderr)
        return 0
    print(f"plant: {node.verdict}", file=sys.stderr)
    return 3


def main(args: list[str] | None = None) -> None:
    """``ros2 run exo_plant plant``.

    Status 3 when the run failed (``max_unanswered_share``); 4 when the scenario's nodes never
    all connected (``start_timeout_s``); 130 or 143 when SIGINT or SIGTERM
    stopped it before its last step.
    """
    run_node(
        "plant",
        PlantNode,
        args,
        prepare=_exit_when_done,
        status=_verdict_status,
        done=lambda node: node.finished,
    )


if __name__ == "__main__":
    main()
