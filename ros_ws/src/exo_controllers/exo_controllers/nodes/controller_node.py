"""A controller node: answers each ``/joint_states`` with ``/joint_commands`` and ``/reference``.

Every controller executable (``lqr``, ``pd``, ``fl_lqr``, ``pid``, ``ctc``, ``smc``) is this
node with a different law, on the same topics, so controllers swap without touching the plant.
Parameters are the fields of ``exo_controllers.config.ControllerNodeOptions`` (``duration_s``,
the run's length), the shared fields of ``ControllerConfig`` and the node's law's own settings
(``exo_controllers.settings``: ``/lqr`` has ``Q``, ``R``, ``nodes``, and no other law's), all
read-only (the law is built from them at start-up) and described from their docstrings;
``controller`` is fixed by the executable. Defaults are
the model's policy (``exo_plant.policy``: prosthesis3's 20 kHz, walker9's cycles over
``duration_s``), as for the plant, so both copies of a scenario agree.

  /joint_states   (sub)  sensor_msgs/JointState  measured q, qd at sim time t_k
  /joint_commands (pub)  sensor_msgs/JointState  name + effort (N m), stamp = t_k of the state
  /reference      (pub)  sensor_msgs/JointState  desired q, qd and feedforward effort at t_k

  /ground_reaction (sub) geometry_msgs/WrenchStamped  ``impedance`` only: the measured belt force;
                         a state is answered once the force of its stamp has arrived

A state whose ``header.frame_id`` names another controller is not answered (the plant addresses
the active controller; see ``exo_plant.nodes.plant_node``); answers carry this node's name in
``header.frame_id``.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from exo_controllers.config import ControllerConfig, ControllerNodeOptions, build_law
from exo_controllers.laws.base import GroundReactionLaw
from exo_controllers.registry import law_spec
from exo_core.joint_state_cdr import CdrError, JointStateEncoder, decode_joint_state
from exo_core.ros.entry import run_node
from exo_core.ros.messages import LOCKSTEP_QOS, ns_from_stamp
from exo_core.ros.params import declare_config, declare_fields
from exo_plant.models.base import actuated_indices
from exo_plant.nodes.policy_defaults import PolicyDefaults
from exo_plant.policy import ModelPolicy


class ControllerNode(Node):
    """Thin adapter around a ``ControlLaw``."""

    def __init__(
        self, controller: str | None, node_name: str | None = None, **kwargs: object
    ) -> None:
        super().__init__(node_name or controller or "controller", **kwargs)  # type: ignore[arg-type]
        # The generic executable runs the law its node's name names (-r __node:=NAME).
        controller = controller or self.get_name()
        self.options: ControllerNodeOptions = declare_config(self, ControllerNodeOptions)
        policy = PolicyDefaults(self, ModelPolicy.controller_defaults, self.options.duration_s)
        spec = law_spec(controller)  # refuses an unknown law before declaring anything
        shared = declare_fields(
            self, ControllerConfig, skip=("controller", "settings"), defaults=policy
        )
        own = declare_fields(self, spec.settings)
        self.config = ControllerConfig.from_mapping({**shared, **own, "controller": controller})
        self.law = build_law(self.config)
        self._names = list(self.law.joint_names)
        self._index = {n: i for i, n in enumerate(self._names)}
        self.answered = 0
        self._active = False
        # JointStates are taken and sent as CDR handled here (joint_state_cdr: 2-3x faster).
        self._encoder = JointStateEncoder(self._names)
        # Commands name the actuated joints; /reference carries every coordinate, with the
        # feedforward effort zero where nothing acts.
        actuated = list(actuated_indices(self.law.model))  # type: ignore[attr-defined]
        self._cmd_encoder = JointStateEncoder([self._names[i] for i in actuated])
        self._act = None if len(actuated) == len(self._names) else actuated
        self._cmd_pub = self.create_publisher(JointState, "/joint_commands", LOCKSTEP_QOS)
        self._ref_pub = self.create_publisher(JointState, "/reference", LOCKSTEP_QOS)
        self.create_subscription(
            JointState, "/joint_states", self._on_state, LOCKSTEP_QOS, raw=True
        )
        for warning in getattr(self.law, "warnings", list)():
            self.get_logger().warning(warning)
        # Laws that feed back the measured ground reaction (impedance) answer a state only with
        # the force of the same stamp; either may arrive first.
        self._grf: dict[int, tuple[float, float]] = {}
        self._waiting: bytes | None = None
        self._waiting_t_ns = -1
        self._ground = self.law if isinstance(self.law, GroundReactionLaw) else None
        if self._ground is not None:
            self.create_subscription(
                WrenchStamped, "/ground_reaction", self._on_ground_reaction, LOCKSTEP_QOS
            )

    def _on_ground_reaction(self, msg: WrenchStamped) -> None:
        t_ns = ns_from_stamp(msg.header.stamp)
        self._grf[t_ns] = (float(msg.wrench.force.x), float(msg.wrench.force.z))
        if len(self._grf) > 1000:  # forces of states that were never ours
            for old in sorted(self._grf)[:-100]:
                del self._grf[old]
        if self._waiting is not None and self._waiting_t_ns == t_ns:
            data, self._waiting = self._waiting, None
            self._on_state(data)

    def _on_state(self, data: bytes) -> None:
        try:
            msg = decode_joint_state(data)
        except CdrError as err:
            self.get_logger().error(f"undecodable joint state: {err}", throttle_duration_sec=1.0)
            return
        name = self.get_name()
        if msg.frame_id and msg.frame_id != name:
            self._active = False  # addressed to another controller
            return
        if not self._active:
            # Taking over (or starting): laws with memory (PID integral) start afresh.
            self._active = True
            reset = getattr(self.law, "reset", None)
            if callable(reset):
                reset()
        if list(msg.names) == self._names:
            q, qd = msg.position, msg.velocity
        else:
            try:
                order = [msg.names.index(n) for n in self._names]
            except ValueError:
                self.get_logger().error(
                    f"joint names {list(msg.names)} do not match the model's {self._names}; "
                    "not answering",
                    throttle_duration_sec=1.0,
                )
                return
            q, qd = msg.position[order], msg.velocity[order]
        t_ns = msg.t_ns
        if self._ground is not None:
            force = self._grf.pop(t_ns, None)
            if force is None:
                self._waiting, self._waiting_t_ns = data, t_ns  # its force is on the way
                return
            self._ground.set_ground_reaction(*force)
        u = self.law.command(t_ns, q, qd)
        q0, qd0, u0 = self.law.reference_at(t_ns)
        encode = self._encoder.encode
        ff = u0
        if self._act is not None:
            ff = np.zeros(len(self._names))
            ff[self._act] = u0
        self._ref_pub.publish(encode(t_ns, q0.tolist(), qd0.tolist(), ff.tolist(), name))
        self._cmd_pub.publish(self._cmd_encoder.encode(t_ns, (), (), u.tolist(), name))
        self.answered += 1


def run(controller: str, args: list[str] | None = None) -> None:
    """Entry point shared by the controller executables."""
    run_node(controller, lambda: ControllerNode(controller), args)


def main(args: list[str] | None = None) -> None:
    """``ros2 run exo_controllers controller --ros-args -r __node:=LAW``: any registered law."""
    run_node("controller", lambda: ControllerNode(None), args)
