"""The controllers are lifecycle nodes: configure designs, activate answers, deactivate stops.

Driven as ``ros2 lifecycle set /pd configure`` drives them: through the node's
``change_state`` service, from another node. What the graph shows follows the state: an
unconfigured controller has no endpoints, a configured one takes ``/joint_states``, an active
one also publishes ``/joint_commands`` (what the plant's switch checks).
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import rclpy
from graph_helpers import spin_until
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.experimental import EventsExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter

from exo_bringup.graph import make_controller_node
from exo_controllers.config import ControllerConfig
from exo_controllers.nodes.controller_node import ControllerNode
from exo_core.errors import ExoError


@pytest.fixture
def context() -> Iterator[rclpy.Context]:
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    context.try_shutdown()


def _endpoints(node: ControllerNode) -> tuple[list[str], list[str]]:
    subs = sorted(s.topic_name for s in node.subscriptions if not s.topic_name.endswith("clock"))
    pubs = sorted(
        p.topic_name for p in node.publishers if p.topic_name in ("/joint_commands", "/diagnostics")
    )
    return subs, pubs


def test_transitions_by_service_as_ros2_lifecycle_set_makes_them(context: rclpy.Context) -> None:
    pd = make_controller_node(context, ControllerConfig.of("pd", model="ssp4"), autostart=False)
    user = rclpy.create_node("lifecycle_user", context=context)
    executor = EventsExecutor(context=context)
    for node in (pd, user):
        executor.add_node(node)
    change = user.create_client(ChangeState, "/pd/change_state")
    get = user.create_client(GetState, "/pd/get_state")
    spin_until(executor, lambda: change.service_is_ready() and get.service_is_ready())

    def call(client: rclpy.client.Client, request: object) -> object:
        future = client.call_async(request)
        spin_until(executor, future.done)
        return future.result()

    def state() -> str:
        return call(get, GetState.Request()).current_state.label  # type: ignore[attr-defined, no-any-return]

    def transition(transition_id: int) -> bool:
        request = ChangeState.Request(transition=Transition(id=transition_id))
        return bool(call(change, request).success)  # type: ignore[attr-defined]

    try:
        assert state() == "unconfigured" and _endpoints(pd) == ([], ["/diagnostics"])
        assert transition(Transition.TRANSITION_CONFIGURE)
        assert state() == "inactive" and not pd.active
        assert _endpoints(pd) == (["/joint_states"], ["/diagnostics"])
        assert pd.law.joint_names[0] == "phi_stance_leg"
        assert transition(Transition.TRANSITION_ACTIVATE)
        assert state() == "active" and pd.active
        assert _endpoints(pd) == (["/joint_states"], ["/diagnostics", "/joint_commands"])
        assert transition(Transition.TRANSITION_DEACTIVATE)
        assert state() == "inactive" and not pd.active
        assert _endpoints(pd) == (["/joint_states"], ["/diagnostics"])
        assert transition(Transition.TRANSITION_CLEANUP)
        assert state() == "unconfigured" and _endpoints(pd) == ([], ["/diagnostics"])
        with pytest.raises(RuntimeError, match="pd is not configured"):
            pd.law  # noqa: B018 - the property's refusal
    finally:
        executor.shutdown()
        pd.destroy_node()
        user.destroy_node()


BAD_DESIGN = [Parameter("model", value="ssp4"), Parameter("Q", value=[1e13] + [1.0] * 7)]
"""A weight past ``lqr.MAX_WEIGHT``: accepted as a parameter, refused by the design."""


def test_a_design_that_fails_leaves_it_unconfigured_and_says_why(context: rclpy.Context) -> None:
    lqr = ControllerNode(
        "lqr",
        context=context,
        parameter_overrides=[*BAD_DESIGN, Parameter("autostart", value=False)],
    )
    try:
        assert lqr.trigger_configure() == TransitionCallbackReturn.FAILURE
        assert lqr.configure_error is not None and "'Q'" in str(lqr.configure_error)
        assert lqr._state_machine.current_state[1] == "unconfigured"
        assert not lqr.active and _endpoints(lqr) == ([], ["/diagnostics"])
    finally:
        lqr.destroy_node()


def test_with_autostart_the_failed_design_is_the_construction_error(
    context: rclpy.Context,
) -> None:
    """``ros2 run exo_controllers lqr`` then ends with one line and status 2 (``run_node``)."""
    with pytest.raises(ExoError, match="'Q'"):
        ControllerNode("lqr", context=context, parameter_overrides=BAD_DESIGN)
