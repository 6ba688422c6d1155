"""A controller node: answers each ``/joint_states`` with ``/joint_commands``.

Every controller executable (``lqr``, ``pd``, ``fl_lqr``, ``pid``, ``ctc``, ``smc``) is this
node with a different law, on the same topics, so controllers swap without touching the plant.
Parameters are the fields of ``exo_controllers.config.ControllerNodeOptions`` (``duration_s``,
the run's length; ``autostart``; ``wait_for_subscribers``, the ``/joint_commands`` subscriptions
to have matched before the first answer goes out: 1, the plant, or 2 with a recorder in another
process), the shared fields of ``ControllerConfig`` and the node's law's own settings
(``exo_controllers.settings``: ``/lqr`` has ``Q``, ``R``, ``nodes``, and no other law's), all
read-only (the law is built from them at start-up) and described from their docstrings;
``controller`` is fixed by the executable. Defaults are
the model's policy (``exo_plant.policy``: prosthesis3's 20 kHz, walker9's cycles over
``duration_s``), as for the plant, so both copies of a scenario agree.

  /joint_states   (sub)  sensor_msgs/JointState  measured q, qd at sim time t_k
  /joint_commands (pub)  sensor_msgs/JointState  name + effort (N m), stamp = t_k of the state

The law tracks its own copy of the reference, on its own model (``mass_scale``): the same
positions and velocities as the plant's ``/reference``, which is what the scores use.

  /ground_reaction (sub) geometry_msgs/WrenchStamped  ``impedance`` only: the measured belt force;
                         a state is answered once the force of its stamp has arrived

A state whose ``header.frame_id`` names another controller is not answered (the plant addresses
the active controller; see ``exo_plant.nodes.plant_node``); answers carry this node's name in
``header.frame_id``. A state that cannot be used (undecodable, names or array lengths that do
not match the model's, a NaN, infinite or out-of-range value: ``exo_controllers.state_check``)
and a law's non-finite answer are not answered: each is counted by reason, logged (at most
once a second for each reason, with its count so far: a flood of one kind hides no other) and
reported on ``/diagnostics`` (at most once a second of wall time, when the counts change), and a
law that gave a non-finite answer is reset, so its memory (PID's integral) never keeps a
non-finite value.

  /diagnostics    (pub)  diagnostic_msgs/DiagnosticArray  refused states and answers by reason

Lifecycle (``rclpy.lifecycle``, as ``ros2 lifecycle`` and lifecycle managers drive it): the node
is created unconfigured with its parameters checked; ``configure`` designs the law and takes
``/joint_states`` (a design that fails leaves it unconfigured, with one line saying why);
``activate`` creates the ``/joint_commands`` publisher, and the node answers; ``deactivate``
removes the publisher, so that the plant sees at once (``ros2 param set /plant controller``)
that it no longer answers; ``cleanup`` drops the law and the subscriptions. With
``autostart`` (the default) the node configures and activates itself at start-up, so that
``ros2 run`` runs a controller as before; a failed design then ends the process with one line
and status 2.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.publisher import Publisher
from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState

from exo_controllers.config import ControllerConfig, ControllerNodeOptions, build_law
from exo_controllers.laws.base import AdvisoryLaw, ControlLaw, GroundReactionLaw, StatefulLaw
from exo_controllers.registry import law_names, law_spec
from exo_controllers.state_check import REASONS, Refusal, finite, usable_state
from exo_core.errors import ExoError, ParameterError
from exo_core.joint_state_cdr import CdrError, JointStateEncoder, decode_joint_state
from exo_core.ros.entry import run_node
from exo_core.ros.held import HeldPublisher
from exo_core.ros.messages import LOCKSTEP_QOS, stamp_from_ns
from exo_core.ros.params import declare_config, declare_fields
from exo_core.ros.quiet import QuietAtShutdown
from exo_core.ros.throttle import Throttles
from exo_core.sensor_cdr import decode_wrench_stamped
from exo_plant.models.base import actuated_indices
from exo_plant.nodes.policy_defaults import PolicyDefaults
from exo_plant.policy import ModelPolicy


class ControllerNode(QuietAtShutdown, LifecycleNode):
    """Thin adapter around a ``ControlLaw``, as a lifecycle node (module docstring)."""

    def __init__(
        self, controller: str | None, node_name: str | None = None, **kwargs: object
    ) -> None:
        super().__init__(node_name or controller or "controller", **kwargs)  # type: ignore[arg-type]
        # The generic executable runs the law its node's name names (-r __node:=NAME).
        if controller is None and self.get_name() not in law_names():
            raise ParameterError(
                "__node",
                self.get_name(),
                "the generic controller runs the law its node is named after: "
                f"--ros-args -r __node:=LAW, LAW one of {', '.join(law_names())}",
            )
        controller = controller or self.get_name()
        self._name = self.get_name()
        self.options: ControllerNodeOptions = declare_config(self, ControllerNodeOptions)
        policy = PolicyDefaults(self, ModelPolicy.controller_defaults, self.options.duration_s)
        spec = law_spec(controller)  # refuses an unknown law before declaring anything
        shared = declare_fields(
            self, ControllerConfig, skip=("controller", "settings"), defaults=policy
        )
        own = declare_fields(self, spec.settings)
        self.config = ControllerConfig.from_mapping({**shared, **own, "controller": controller})
        self._law: ControlLaw | None = None
        self.configure_error: ExoError | None = None  # why the last configure failed
        self._cmd_pub: Publisher | None = None
        self._cmd_out: HeldPublisher | None = None  # _cmd_pub, held until matched
        self._subs: list[Subscription] = []
        self.answered = 0
        self._active = False
        # Laws that feed back the measured ground reaction (impedance) answer a state only with
        # the force of the same stamp; either may arrive first.
        self._grf: dict[int, tuple[float, float]] = {}
        self._waiting: bytes | None = None
        self._waiting_t_ns = -1
        # The sim time of the last state decoded: the stamp of the refusal reports, so that the
        # node reads no clock and needs no use_sim_time (composition.compose gives it none).
        self._last_t_ns = 0
        self._ground: GroundReactionLaw | None = None
        # Refusals by reason (state_check.REASONS, plus "undecodable"), reported on a steady
        # clock: the sim clock stops when the plant does.
        self.refused: Counter[str] = Counter()
        self._refusal_logs = Throttles(1.0)  # one per reason: a flood hides no other kind
        self._reported: Counter[str] = Counter()
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_timer(1.0, self._report, clock=Clock(clock_type=ClockType.STEADY_TIME))
        if self.options.autostart:
            if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                assert self.configure_error is not None
                raise self.configure_error
            self.trigger_activate()

    @property
    def law(self) -> ControlLaw:
        """The law, once configured."""
        if self._law is None:
            raise RuntimeError(f"{self.get_name()} is not configured: it has no law")
        return self._law

    @property
    def active(self) -> bool:
        """Whether the node answers states (lifecycle state ``active``)."""
        return self._cmd_pub is not None

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Design the law and take the states; a design that fails says why in one line."""
        try:
            law = build_law(self.config)
        except ExoError as err:
            self.configure_error = err
            self.get_logger().error(f"configure failed: {err}")
            return TransitionCallbackReturn.FAILURE
        self.configure_error = None
        prepare = getattr(law, "prepare", None)
        if callable(prepare):  # tables made on first use: make them here, not in step 0's wait
            prepare()
        self._law = law
        self._names = tuple(law.joint_names)  # usable_state compares it with a tuple
        # JointStates are taken and sent as CDR handled here (joint_state_cdr: 2-3x faster).
        # Commands name the actuated joints.
        actuated = list(actuated_indices(law.model))  # type: ignore[attr-defined]
        self._cmd_encoder = JointStateEncoder([self._names[i] for i in actuated])
        if isinstance(law, AdvisoryLaw):
            for warning in law.warnings():
                self.get_logger().warning(warning)
        self._ground = law if isinstance(law, GroundReactionLaw) else None
        self._subs = [
            self.create_subscription(
                JointState, "/joint_states", self._on_state, LOCKSTEP_QOS, raw=True
            )
        ]
        if self._ground is not None:
            self._subs.append(
                self.create_subscription(
                    WrenchStamped,
                    "/ground_reaction",
                    self._on_ground_reaction,
                    LOCKSTEP_QOS,
                    raw=True,  # read by exo_core.sensor_cdr: rclpy's message costs 49 us
                )
            )
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Answer states from now on: the command publisher exists while the node is active."""
        self._cmd_pub = self.create_publisher(JointState, "/joint_commands", LOCKSTEP_QOS)
        self._cmd_out = HeldPublisher(self, self._cmd_pub, self.options.wait_for_subscribers)
        self._active = False  # the first state addressed here starts the law afresh
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop answering; the publisher goes, so the graph shows the node no longer answers."""
        if self._cmd_pub is not None:
            self.destroy_publisher(self._cmd_pub)
            self._cmd_pub = None
            self._cmd_out = None
        self._waiting = None
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Drop the law and the subscriptions (back to unconfigured)."""
        for sub in self._subs:
            self.destroy_subscription(sub)
        self._subs = []
        self._law = self._ground = None
        self._grf.clear()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Leave the graph: nothing is answered from here on."""
        self.on_deactivate(state)
        return TransitionCallbackReturn.SUCCESS

    def _reset_law(self) -> None:
        if isinstance(self._law, StatefulLaw):
            self._law.reset()

    def _refuse(self, refusal: Refusal) -> None:
        """Count a refusal and log it, at most once a second for each reason."""
        self.refused[refusal.reason] += 1
        if not self._refusal_logs.due(refusal.reason):  # decided cheaply (throttle.py)
            return
        what = REASONS.get(refusal.reason, refusal.reason)
        self.get_logger().error(
            f"state not answered: {what}: {refusal.detail} ({self.refused[refusal.reason]} so far)"
        )

    def _report(self) -> None:
        """The refusal counts on ``/diagnostics`` when they changed since the last report."""
        if self.refused == self._reported:
            return
        self._reported = Counter(self.refused)
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN,
            name=f"{self.get_name()}: refused states",
            message=", ".join(f"{k}: {v}" for k, v in sorted(self.refused.items())),
            values=[KeyValue(key=k, value=str(v)) for k, v in sorted(self.refused.items())],
        )
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = stamp_from_ns(self._last_t_ns)
        self._diag_pub.publish(msg)

    def _on_ground_reaction(self, data: bytes) -> None:
        try:
            wrench = decode_wrench_stamped(data)
        except CdrError as err:
            self._refuse(Refusal("undecodable", f"ground reaction: {err}"))
            return
        t_ns = wrench.t_ns
        force = (wrench.force[0], wrench.force[2])
        if not finite(np.array(force)):
            self._refuse(Refusal("non_finite_input", f"ground reaction {force} at {t_ns} ns"))
            return
        self._grf[t_ns] = force
        if len(self._grf) > 1000:  # forces of states that were never ours
            for old in sorted(self._grf)[:-100]:
                del self._grf[old]
        if self._waiting is not None and self._waiting_t_ns == t_ns:
            data, self._waiting = self._waiting, None
            self._on_state(data)

    def _on_state(self, data: bytes) -> None:
        pub = self._cmd_out
        if pub is None:
            return  # configured, not active: states are not answered
        try:
            msg = decode_joint_state(data)
        except CdrError as err:
            self._refuse(Refusal("undecodable", str(err)))
            return
        self._last_t_ns = msg.t_ns
        name = self._name  # fixed at start-up (rclpy's get_name() is a call into C each time)
        if msg.frame_id and msg.frame_id != name:
            self._active = False  # addressed to another controller
            return
        if not self._active:
            # Taking over (or starting): laws with memory (PID integral) start afresh.
            self._active = True
            self._reset_law()
        state = usable_state(msg.names, msg.position, msg.velocity, self._names)
        if isinstance(state, Refusal):
            self._refuse(state)
            return
        q, qd = state
        t_ns = msg.t_ns
        if self._ground is not None:
            force = self._grf.pop(t_ns, None)
            if force is None:
                self._waiting, self._waiting_t_ns = data, t_ns  # its force is on the way
                return
            self._ground.set_ground_reaction(*force)
        law = self._law
        assert law is not None  # active implies configured
        u = law.command(t_ns, q, qd)
        if not finite(u):
            self._refuse(Refusal("non_finite_effort", f"{u.tolist()} at {t_ns} ns"))
            self._reset_law()
            return
        pub.publish(self._cmd_encoder.encode(t_ns, (), (), u, name))
        self.answered += 1


def run(controller: str, args: list[str] | None = None) -> None:
    """Entry point shared by the controller executables."""
    run_node(controller, lambda: ControllerNode(controller), args)


def main(args: list[str] | None = None) -> None:
    """``ros2 run exo_controllers controller --ros-args -r __node:=LAW``: any registered law."""
    run_node("controller", lambda: ControllerNode(None), args)
