"""Switching by parameter across processes, as ``ros2 param set`` and ``ros2 lifecycle set`` do.

The plant, ``pd`` and ``pid`` run as processes of their own (``ros2 run``); ``pid``
starts unconfigured (``autostart:=false``). From this process, through the same services the
ros2 CLI calls: a switch to ``pid`` is refused as not configured, then, once configured, as not
active;
once activated it is accepted, and pid answers; a name nothing runs under is refused as such.
"""

from __future__ import annotations

import subprocess
import time
from collections.abc import Callable
from typing import Any

import rclpy
from graph_helpers import executable, spin_until, stop_all
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from exo_core.ros.messages import LOCKSTEP_QOS


def test_param_set_switches_and_refuses_with_reasons_across_processes() -> None:
    sim = ["-p", "use_sim_time:=true", "-p", "model:=leg7"]
    procs: list[subprocess.Popen[bytes]] = []
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        procs.append(subprocess.Popen([executable("exo_controllers", "pd"), "--ros-args", *sim]))
        fl = [executable("exo_controllers", "pid"), "--ros-args", *sim, "-p", "autostart:=false"]
        procs.append(subprocess.Popen(fl))
        plant_args = ["-p", "duration_s:=600.0", "-p", "real_time_factor:=1.0"]  # stopped below
        plant_args += ["-p", "controller:=pd", "-p", "wait_for_nodes:=[pd]"]
        plant = subprocess.Popen(
            [executable("exo_plant", "plant"), "--ros-args", *sim, *plant_args]
        )
        procs.append(plant)
        user = rclpy.create_node("user", context=context)
        executor = EventsExecutor(context=context)
        executor.add_node(user)
        params = AsyncParameterClient(user, "plant")
        change = user.create_client(ChangeState, "/pid/change_state")
        ticks: list[object] = []
        user.create_subscription(Clock, "/clock", ticks.append, 10)
        signed: set[str] = set()
        user.create_subscription(
            JointState, "/joint_commands", lambda m: signed.add(m.header.frame_id), LOCKSTEP_QOS
        )
        spin_until(executor, lambda: params.services_are_ready() and change.service_is_ready())
        spin_until(executor, lambda: bool(ticks))  # the plant has started: pd is connected

        def call(future: Any) -> Any:
            spin_until(executor, future.done, timeout_s=300.0)  # a design may take a while
            return future.result()

        def switch(name: str) -> Any:
            return call(params.set_parameters([Parameter("controller", value=name)])).results[0]

        def retry(ask: Callable[[], Any], settled: Callable[[Any], bool]) -> Any:
            """Ask until the answer no longer reflects a graph the plant has not seen yet."""
            deadline = time.monotonic() + 120.0  # bounds a hang only
            answer = ask()
            while not settled(answer):
                assert time.monotonic() < deadline, answer.reason
                time.sleep(0.05)
                answer = ask()
            return answer

        def lifecycle(transition: int) -> bool:
            request = ChangeState.Request(transition=Transition(id=transition))
            return bool(call(change.call_async(request)).success)

        refused = switch("mpc")
        assert not refused.successful
        assert "no such controller is running (running: pd)" in refused.reason
        # The plant sees pid and its endpoints once DDS discovery brings them (a few ms here), in
        # parts: its name can come before its lifecycle services, and until they do the plant
        # rightly finds a node that is not a controller (seen on CI's 2-core machine).
        unconfigured = retry(
            lambda: switch("pid"),
            lambda r: "no such" not in r.reason and "not a controller" not in r.reason,
        )
        assert not unconfigured.successful and "pid is not configured" in unconfigured.reason
        assert lifecycle(Transition.TRANSITION_CONFIGURE)
        inactive = retry(lambda: switch("pid"), lambda r: "not configured" not in r.reason)
        assert not inactive.successful and "pid is running but not active" in inactive.reason
        assert lifecycle(Transition.TRANSITION_ACTIVATE)
        accepted = retry(lambda: switch("pid"), lambda r: "not active" not in r.reason)
        assert accepted.successful, accepted.reason
        got = call(params.get_parameters(["controller"])).values[0].string_value
        assert got == "pid"
        spin_until(executor, lambda: "pid" in signed)  # pid answers from the next step
        executor.shutdown()
        user.destroy_node()
    finally:
        stop_all(procs)
        context.try_shutdown()
