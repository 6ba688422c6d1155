"""Whether every node of a scenario is connected to the plant, and what is missing if not.

The plant must not publish step 0 until every node the run needs is there: a controller that
has not matched ``/joint_states`` loses the first state (a timeout), a recorder that has not
matched the plant loses the start of the bag. Which nodes those are, the scenario says
(``wait_for_nodes``; ``exo_bringup.composition`` lists them); this module decides, from what the
plant can see of the graph, whether they are connected, and names what is not.

What the plant can see: which nodes run, each topic's endpoints by node (DDS discovery), and for
its own publishers and subscriptions how many endpoints actually matched. So the check is exact
for every pair with the plant on one side. For two other nodes (the controller's
``/joint_commands`` to the recorder) it can only see that both endpoints were discovered, not
that they matched each other; the controller answers step 0 only after the plant's first state
has gone out, which leaves that pair the time of a round trip more.

A node that takes its messages through a helper node named ``<name>_taps`` (the recorder,
``exo_bag.nodes.recorder_node``) owns that node's endpoints.

Every rclpy node has endpoints on ``/rosout`` and ``/parameter_events`` from its first moment, as
the plant does: those say only that the node exists, not that it is ready (a recorder's come
0.3 s before its taps subscribe, while its writer process starts), so they never count.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from exo_core.config import TAPS_SUFFIX

INFRASTRUCTURE_TOPICS = frozenset({"/rosout", "/parameter_events"})


@dataclass(frozen=True)
class GraphView:
    """What the plant sees of the graph before step 0 (the node gathers it from rclpy).

    Attributes:
        nodes: Names of the running nodes.
        subscribers: Per topic, the node of each subscription on it (one entry per endpoint).
        publishers: Per topic, the node of each publisher on it.
        matched_subscriptions: Per topic the plant publishes, the subscriptions its publisher
            has matched.
        matched_publishers: Per topic the plant takes, the publishers its subscription has
            matched.
    """

    nodes: frozenset[str]
    subscribers: Mapping[str, Sequence[str]] = field(default_factory=dict)
    publishers: Mapping[str, Sequence[str]] = field(default_factory=dict)
    matched_subscriptions: Mapping[str, int] = field(default_factory=dict)
    matched_publishers: Mapping[str, int] = field(default_factory=dict)


def _owner(node: str, waited: Sequence[str], plant: str) -> str | None:
    """The waited node (or the plant) that an endpoint's node stands for; None: neither."""
    if node == plant or node in waited:
        return node
    if node.endswith(TAPS_SUFFIX) and node[: -len(TAPS_SUFFIX)] in waited:
        return node[: -len(TAPS_SUFFIX)]
    return None


def unmatched(
    view: GraphView,
    waited: Sequence[str],
    controller: str = "",
    plant: str = "plant",
    state_topic: str = "/joint_states",
    command_topic: str = "/joint_commands",
) -> list[str]:
    """What keeps the plant from starting: one phrase each; empty when everything is there.

    Every node of ``waited`` must be running and have an endpoint on a topic of the plant's;
    the ``controller`` (when it is waited for) must take ``state_topic`` and publish on
    ``command_topic``; and each of the plant's publishers and subscriptions must have matched
    every endpoint of a waited node (and of the plant itself: its sim-time clock) on its topic.
    """
    missing: list[str] = []
    plant_topics = (
        set(view.matched_subscriptions) | set(view.matched_publishers)
    ) - INFRASTRUCTURE_TOPICS
    touching: set[str] = set()
    for endpoints in (view.subscribers, view.publishers):
        for topic in plant_topics:
            touching.update(
                o for n in endpoints.get(topic, ()) if (o := _owner(n, waited, plant)) is not None
            )
    for name in waited:
        if name not in view.nodes:
            missing.append(f"{name} is not running")
        elif name not in touching:
            missing.append(f"{name} has no endpoint on the plant's topics yet")
    if controller and controller in waited and controller in view.nodes:
        takers = {_owner(n, waited, plant) for n in view.subscribers.get(state_topic, ())}
        answerers = {_owner(n, waited, plant) for n in view.publishers.get(command_topic, ())}
        if controller not in takers:
            missing.append(f"{controller} does not take {state_topic}")
        if controller not in answerers:
            missing.append(f"{controller} does not publish {command_topic}")
    for kind, endpoints, matched in (
        ("subscription", view.subscribers, view.matched_subscriptions),
        ("publisher", view.publishers, view.matched_publishers),
    ):
        for topic in sorted(set(matched) - INFRASTRUCTURE_TOPICS):
            owners = [o for n in endpoints.get(topic, ()) if (o := _owner(n, waited, plant))]
            if matched[topic] < len(owners):
                missing.append(
                    f"{topic}: {matched[topic]} of {len(owners)} {kind}s matched "
                    f"({', '.join(sorted(set(owners)))})"
                )
    return missing
