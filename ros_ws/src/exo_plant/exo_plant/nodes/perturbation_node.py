"""The perturbation node: publishes a seeded fore-aft hip-force schedule, each force ahead of time.

``ros2 run exo_plant perturbation --ros-args -p kind:=type1 -p seed:=3 -p duration_s:=30.0``

Parameters: the fields of ``exo_plant.perturbation.PerturbationConfig`` (``kind``, ``seed``,
``interval_s``, ...) and of ``PerturbationNodeOptions`` (``duration_s``, ``lead_s``), all
read-only; ``ros2 param describe`` gives each one's entry in those docstrings. The first
forces wait until ``/hip_force`` has matched ``wait_for_subscribers`` subscriptions
(``exo_core.ros.held``). Each
``geometry_msgs/WrenchStamped`` on ``/hip_force`` carries the sim time from which it holds in
``header.stamp`` and the force in ``wrench.force.x`` (N, + forward). The first ``lead_s`` of the
schedule goes out at ``start()`` (or with the first ``/clock``), the rest as ``/clock`` advances.
"""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from exo_core.ros.entry import run_node
from exo_core.ros.held import HeldPublisher
from exo_core.ros.messages import LOCKSTEP_QOS, ns_from_stamp, stamp_from_ns
from exo_core.ros.params import declare_config
from exo_core.ros.quiet import QuietAtShutdown
from exo_core.units import NS_PER_S
from exo_plant.perturbation import PerturbationConfig, PerturbationNodeOptions, schedule


class PerturbationNode(QuietAtShutdown, Node):
    """Thin adapter around ``exo_plant.perturbation.schedule``."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__("perturbation", **kwargs)  # type: ignore[arg-type]
        self.config: PerturbationConfig = declare_config(self, PerturbationConfig)
        self.options: PerturbationNodeOptions = declare_config(self, PerturbationNodeOptions)
        self.entries: list[tuple[int, float]] = []
        self._made_ns = 0  # the schedule is made up to here
        if self.options.duration_s > 0.0:
            self.entries = schedule(self.config, self.options.duration_s)
        self.published = 0
        self._lead_ns = round(self.options.lead_s * NS_PER_S)
        self._pub = HeldPublisher(
            self,
            self.create_publisher(WrenchStamped, "/hip_force", LOCKSTEP_QOS),
            self.options.wait_for_subscribers,
        )
        self.create_subscription(Clock, "/clock", self._on_clock, LOCKSTEP_QOS)

    def start(self) -> None:
        """Publish the forces of the first ``lead_s``."""
        self._publish_until(self._lead_ns)

    def _on_clock(self, msg: Clock) -> None:
        self._publish_until(ns_from_stamp(msg.clock) + self._lead_ns)

    def _publish_until(self, horizon_ns: int) -> None:
        if self.options.duration_s == 0.0 and horizon_ns > self._made_ns:
            # Follow /clock: a longer schedule begins with the shorter one (same seed, same
            # draws in the same order), so making more of it changes no force already out.
            self._made_ns = max(horizon_ns, 2 * self._made_ns, 10 * NS_PER_S)
            self.entries = schedule(self.config, self._made_ns / NS_PER_S)
        while self.published < len(self.entries) and self.entries[self.published][0] <= horizon_ns:
            stamp_ns, force = self.entries[self.published]
            msg = WrenchStamped()
            msg.header.stamp = stamp_from_ns(stamp_ns)
            msg.header.frame_id = "world"
            msg.wrench.force.x = force
            self._pub.publish(msg)
            self.published += 1


def main(args: list[str] | None = None) -> None:
    """``ros2 run exo_plant perturbation``."""
    run_node("perturbation", PerturbationNode, args)


if __name__ == "__main__":
    main()
