"""PD on the plant's /reference plus its nominal effort; nothing of exostack is imported.

u = u0 + kp (q0 - q) + kd (qd0 - qd) on the actuated joints, where /reference (stamped t_k,
published just before the state of t_k) gives q0, qd0 and u0. Run it as any controller:
``ros2 run track_reference track --ros-args --params-file config/ssp4.yaml``; the gains in
``config/`` are per joint, sized to each model's inertias (at 1 kHz a swing foot of 0.0075 kg m^2
takes no more than kd = 2 N m s/rad).

``wait_for_subscribers`` (1 by default: the plant): the first answers wait until
``/joint_commands`` has matched that many subscriptions, then go out in order. Give 2 when a
recorder runs in another process: DDS discovery is asymmetric, and what a publisher sends before
it has matched the recorder's subscription never reaches the bag. Only the publisher can see its
own matches (``get_subscription_count``).
"""

import os
import sys

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

QOS = QoSProfile(
    depth=1000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE
)


class Track(Node):
    """The controller ``track``: ``kp``, ``kd`` one per actuated joint (``config/MODEL.yaml``)."""

    def __init__(self, **kwargs: object) -> None:  # kwargs: rclpy Node's, as context=
        super().__init__("track", **kwargs)
        self.kp = self.declare_parameter("kp", Parameter.Type.DOUBLE_ARRAY).value
        self.kd = self.declare_parameter("kd", Parameter.Type.DOUBLE_ARRAY).value
        if self.kp is None or self.kd is None:
            raise SystemExit("track: give kp and kd, one per actuated joint (config/MODEL.yaml)")
        self.wait_for = self.declare_parameter("wait_for_subscribers", 1).value
        self.unsent: list[JointState] = []  # answers held until /joint_commands has matched
        self.matched = False
        self.refs: dict[tuple[int, int], JointState] = {}
        self.states: dict[tuple[int, int], JointState] = {}
        self.pub = self.create_publisher(JointState, "/joint_commands", QOS)
        self.create_subscription(JointState, "/reference", self.on_reference, QOS)
        self.create_subscription(JointState, "/joint_states", self.on_state, QOS)
        # Steady time: the sim clock stops while the plant waits for an answer.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.flusher = self.create_timer(0.001, self.flush, clock=steady)

    def on_reference(self, ref: JointState) -> None:
        """Keep the reference until the state of its stamp arrives (topics keep no order)."""
        self.refs[(ref.header.stamp.sec, ref.header.stamp.nanosec)] = ref
        self.answer((ref.header.stamp.sec, ref.header.stamp.nanosec))

    def on_state(self, state: JointState) -> None:
        """Keep a state addressed to this node until its reference is there."""
        if state.header.frame_id in ("", self.get_name()):
            self.states[(state.header.stamp.sec, state.header.stamp.nanosec)] = state
            self.answer((state.header.stamp.sec, state.header.stamp.nanosec))

    def answer(self, stamp: tuple[int, int]) -> None:
        """The PD on the reference, once the state and the reference of ``stamp`` are both in."""
        if stamp not in self.refs or stamp not in self.states:
            return
        ref, state = self.refs.pop(stamp), self.states.pop(stamp)
        cmd = JointState(header=state.header, name=[], effort=[])
        cmd.header.frame_id = self.get_name()
        actuated = [i for i, n in enumerate(state.name) if n not in ("hip_x", "hip_y", "trunk")]
        for i, kp, kd in zip(actuated, self.kp, self.kd, strict=False):  # walker9's base: none
            error, rate = ref.position[i] - state.position[i], ref.velocity[i] - state.velocity[i]
            cmd.name.append(state.name[i])
            cmd.effort.append(ref.effort[i] + kp * error + kd * rate)
        self.unsent.append(cmd)
        self.flush()

    def flush(self) -> None:
        """Send the answers held, once the expected subscriptions have matched."""
        if not self.matched:
            if self.pub.get_subscription_count() < self.wait_for:
                return
            self.matched = True
            self.flusher.cancel()
        for cmd in self.unsent:
            self.pub.publish(cmd)
        self.unsent.clear()


def main() -> None:
    """``ros2 run track_reference track``."""
    if not os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE"):  # DDS stays on this machine
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        print("track: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST", file=sys.stderr)
    rclpy.init()
    try:
        rclpy.spin(Track())
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()
