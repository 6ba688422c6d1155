"""One exostack run from a scenario: plant, controller, recorder and the optional perturbation.

    ros2 launch exo_bringup exo.launch.py scenario:=walker9_type1 bag:=bags/walker9.mcap
    ros2 launch exo_bringup exo.launch.py model:=leg7 controller:=pid

Arguments: ``scenario`` (an installed scenario's name or a parameter file; empty: the
defaults), ``model``, ``controller`` and ``duration`` (s; over the scenario), ``bag`` (record
to this bag: a ``.mcap`` file, or any other path a rosbag2 folder; empty: the scenario's
``recorder: bag_path``, else no recording). The nodes
and their parameters are ``exo_bringup.composition.compose`` of the scenario, the function
``exo run`` uses in-process. The run ends when the plant is done: its exit shuts the launch
down, and the recorder, on SIGINT, finishes the bag.
"""

from __future__ import annotations

from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from exo_bringup.composition import compose_from_arguments

ARGUMENTS = {
    "scenario": "an installed scenario's name or a parameter file (empty: the defaults)",
    "model": "the plant model, over the scenario's (empty: the scenario's)",
    "controller": "the controller, over the scenario's (empty: the scenario's)",
    "bag": "record to this bag: a .mcap file, else a rosbag2 folder (empty: the scenario's "
    "recorder bag_path, else none)",
    "duration": "simulated seconds, over the scenario's (empty: the scenario's)",
}


def _nodes(context: LaunchContext) -> list[object]:
    values = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    actions: list[object] = []
    plant = None
    for spec in compose_from_arguments(**values):
        node = Node(
            package=spec.package,
            executable=spec.executable,
            name=spec.name,
            parameters=[dict(spec.parameters)],
            output="screen",
        )
        if spec.name == "plant":
            plant = node
        actions.append(node)
    actions.append(
        RegisterEventHandler(
            OnProcessExit(
                target_action=plant,
                on_exit=[EmitEvent(event=Shutdown(reason="the plant is done"))],
            )
        )
    )
    return actions


def generate_launch_description() -> LaunchDescription:
    """The launch description: the arguments, then the scenario's nodes."""
    return LaunchDescription(
        [
            *(
                DeclareLaunchArgument(n, default_value="", description=d)
                for n, d in ARGUMENTS.items()
            ),
            OpaqueFunction(function=_nodes),
        ]
    )
