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
that they matched each other. That was not enough: discovery of the two sides is asymmetric, and
with the recorder in a process of its own the bag lost the first commands (all of them in about
one short run in seven, measured), the controller's writer matching the recorder's reader only
after step 0.

So a node that takes its messages through a helper node named ``<name>_taps`` (the recorder,
``exo_bag.nodes.recorder_node``) owns that node's endpoints, and reports on ``<name>/status``
how many publishers the helper has matched on each topic (``exo_core.config.MATCHED_KEY_PREFIX``).
The plant waits for a report in which each topic's matches are at least the publishers it sees
on the topic.

A match count says how many, not whose. So every endpoint seen on a topic counts, a stranger's
too (a ``ros2 topic echo``, an outside tool): had only the waited nodes' counted, a stranger that
matched first would stand in for a controller that had not, and step 0 went out before the
controller could take it (found by a new user's trial, 2026-12-24: 3 runs of 5 lost step 0 with
an echo on ``/joint_states``). An endpoint whose QoS can never match the counting one (a
transient-local subscription on a volatile publisher; ``GraphView.unmatchable_subscriptions``
and ``unmatchable_publishers``) is not waited for.

Every rclpy node has endpoints on ``/rosout`` and ``/parameter_events`` from its first moment, as
the plant does: those say only that the node exists, not that it is ready (a recorder's come
0.3 s before its taps subscribe, while its writer process starts), so they never count.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from exo_core.config import MATCHED_KEY_PREFIX, TAPS_SUFFIX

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
        reports: Per node with a helper (``<name>_taps``) that has reported, the publishers
            the helper has matched on each topic it takes; a node missing here has not reported.
        unmatchable_subscriptions: Per topic the plant publishes, the node of each subscription
            there whose QoS can never match the plant's publisher (one entry per endpoint).
        unmatchable_publishers: Per counting node (the plant, or a node of ``reports``) and
            topic it takes, the node of each publisher there whose QoS can never match that
            node's subscription (its helper's). Neither kind is waited for.
    """

    nodes: frozenset[str]
    subscribers: Mapping[str, Sequence[str]] = field(default_factory=dict)
    publishers: Mapping[str, Sequence[str]] = field(default_factory=dict)
    matched_subscriptions: Mapping[str, int] = field(default_factory=dict)
    matched_publishers: Mapping[str, int] = field(default_factory=dict)
    reports: Mapping[str, Mapping[str, int]] = field(default_factory=dict)
    unmatchable_subscriptions: Mapping[str, Sequence[str]] = field(default_factory=dict)
    unmatchable_publishers: Mapping[str, Mapping[str, Sequence[str]]] = field(default_factory=dict)


def reporters(nodes: frozenset[str], waited: Sequence[str]) -> list[str]:
    """The waited nodes that run a helper (``<name>_taps``): each must report its matches."""
    return [name for name in waited if f"{name}{TAPS_SUFFIX}" in nodes]


def matched_counts(values: Sequence[tuple[str, str]]) -> dict[str, int]:
    """The ``matched TOPIC`` entries of a status report's key/value pairs, by topic.

    A value that is not a count is left out (that topic then counts as not matched yet).
    """
    counts: dict[str, int] = {}
    for key, value in values:
        if key.startswith(MATCHED_KEY_PREFIX) and value.isdigit():
            counts[key[len(MATCHED_KEY_PREFIX) :]] = int(value)
    return counts


def _owner(node: str, waited: Sequence[str], plant: str) -> str | None:
    """The waited node (or the plant) that an endpoint's node stands for; None: neither."""
    if node == plant or node in waited:
        return node
    if node.endswith(TAPS_SUFFIX) and node[: -len(TAPS_SUFFIX)] in waited:
        return node[: -len(TAPS_SUFFIX)]
    return None


def _matchable(endpoints: Sequence[str], never: Sequence[str]) -> list[str]:
    """The nodes of ``endpoints`` less one entry for each of ``never`` (those cannot match)."""
    return list((Counter(endpoints) - Counter(never)).elements())


UNNAMED_NODE = "_NODE_NAME_UNKNOWN_"
"""rmw's name for the node of an endpoint that discovery has seen before the node's name."""


def _asked_hint(
    view: GraphView, asked: str, plant: str, state_topic: str, command_topic: str
) -> str:
    """Why the asked controller is waited for, and the nodes that would answer in its place.

    A plant started by hand asks its model's own controller: a user who started another one
    sees which, and how to ask it (a new user's trial, 2026-12-24).
    """
    takers = set(view.subscribers.get(state_topic, ()))
    # An endpoint whose node discovery has not named yet is not a node to ask (it was named
    # "_NODE_NAME_UNKNOWN_" in a hint of a new user's trial, 2026-12-24).
    others = sorted(
        (takers & set(view.publishers.get(command_topic, ()))) - {plant, asked, UNNAMED_NODE}
    )
    if len(others) == 1:
        other = others[0]
        return f" (the controller the plant asks; {other} runs: -p controller:={other} asks it)"
    if others:
        return (
            f" (the controller the plant asks; running: {', '.join(others)}: "
            "-p controller:=NAME asks one)"
        )
    return " (the controller the plant asks; -p controller:=NAME asks another)"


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
    every endpoint it sees on its topic (a stranger's too, see the module's text), and each
    waited node with a helper must have reported matching, on every topic it takes, at least
    the publishers seen there (``view.publishers``); endpoints whose QoS can never match are
    left out (``view.unmatchable_subscriptions``, ``view.unmatchable_publishers``).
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
            asked = name == controller
            hint = _asked_hint(view, name, plant, state_topic, command_topic) if asked else ""
            missing.append(f"{name} is not running{hint}")
        elif name not in touching:
            missing.append(f"{name} has no endpoint on the plant's topics yet")
    if controller and controller in waited and controller in view.nodes:
        takers = {_owner(n, waited, plant) for n in view.subscribers.get(state_topic, ())}
        answerers = {_owner(n, waited, plant) for n in view.publishers.get(command_topic, ())}
        if controller not in takers:
            missing.append(f"{controller} does not take {state_topic}")
        if controller not in answerers:
            missing.append(f"{controller} does not publish {command_topic}")
    for kind, endpoints, matched, never in (
        (
            "subscription",
            view.subscribers,
            view.matched_subscriptions,
            view.unmatchable_subscriptions,
        ),
        (
            "publisher",
            view.publishers,
            view.matched_publishers,
            view.unmatchable_publishers.get(plant, {}),
        ),
    ):
        for topic in sorted(set(matched) - INFRASTRUCTURE_TOPICS):
            present = _matchable(endpoints.get(topic, ()), never.get(topic, ()))
            if matched[topic] < len(present):
                shown = sorted({_owner(n, waited, plant) or n for n in present})
                missing.append(
                    f"{topic}: {matched[topic]} of {len(present)} {kind}s matched "
                    f"({', '.join(shown)})"
                )
    for name in reporters(view.nodes, waited):
        report = view.reports.get(name)
        if report is None:
            missing.append(f"{name} has not reported its matches yet ({name}/status)")
            continue
        cannot = view.unmatchable_publishers.get(name, {})
        for topic in sorted(report):
            present = _matchable(view.publishers.get(topic, ()), cannot.get(topic, ()))
            if report[topic] < len(present):
                missing.append(
                    f"{name} matched {report[topic]} of {len(present)} publishers on {topic}"
                )
    return missing
