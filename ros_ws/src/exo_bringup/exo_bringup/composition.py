"""The graph a scenario makes: which nodes run, from which package, with which parameters.

One pure function, ``compose``, used by every way of starting a run: the launch file
(``launch/exo.launch.py``), the in-process graph of ``exo run`` (``exo_bringup.graph``) and the
tests that start the installed executables as separate processes. So a node gets the same
parameters whichever way it is started.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from exo_bringup.scenario import PERTURBATION, PLANT, RECORDER, Scenario, load_scenario
from exo_controllers.config import CONTROLLER_NAMES
from exo_core.errors import ParameterError


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph, as ``ros2 run PACKAGE EXECUTABLE`` with ``parameters`` starts it.

    Attributes:
        package, executable: what ``ros2 run`` runs (``lib/<package>/<executable>``).
        name: the node's name, the section of a parameter file it reads.
        parameters: its parameters, all explicit.
    """

    package: str
    executable: str
    name: str
    parameters: Mapping[str, object] = field(default_factory=dict)

    def argv(self, params_file: Path) -> list[str]:
        """The command line of the installed executable reading ``params_file``."""
        return [self.executable, "--ros-args", "--params-file", str(params_file)]


def compose(scenario: Scenario, bag_path: str | Path | None = None) -> list[NodeSpec]:
    """The nodes of ``scenario``: plant, its controller, the perturbation and the recorder.

    No node is given ``use_sim_time``: none reads a ROS clock. The plant is the clock (it
    publishes ``/clock``; its timeouts and pace are steady clocks), the controller and the
    perturbation follow the stamps of the messages (the perturbation subscribes to ``/clock``
    itself; a controller stamps its reports with the last state's time), and the recorder
    takes its times from the messages. ``use_sim_time`` would only add rclpy's time source's
    own ``/clock`` subscription to each, a callback on every step (24 us each, profiled).
    ``bag_path`` (or the scenario's ``recorder: bag_path``) adds the recorder; the plant then
    waits for it too before step 0, and the controller holds its first answer until its
    ``/joint_commands`` publisher has matched it, so that the bag holds every step.
    """
    params = scenario.node_parameters()
    recorder = dict(params.get(RECORDER, {}))
    if bag_path is not None:
        recorder["bag_path"] = str(bag_path)
    recording = bool(recorder.get("bag_path"))
    name = scenario.controller.controller
    # Each lockstep topic's subscribers: the node it goes to, and the recorder when one records.
    takers = 1 + int(recording)
    waits = max(scenario.plant_options.wait_for_subscribers, takers)
    # The plant starts once each of the scenario's other nodes is connected to it.
    others = [
        name,
        *([PERTURBATION] if PERTURBATION in params else []),
        *([RECORDER] if recording else []),
    ]
    plant = {
        **params[PLANT],
        "wait_for_subscribers": waits,
        "wait_for_nodes": sorted({*scenario.plant_options.wait_for_nodes, *others}),
    }
    specs = [
        NodeSpec("exo_plant", "plant", PLANT, plant),
        # The project's laws have an executable each; another package's runs in the generic one.
        # Its first answer waits for its publisher to match the plant and the recorder
        # (exo_core.ros.held: discovery is asymmetric).
        NodeSpec(
            "exo_controllers",
            name if name in CONTROLLER_NAMES else "controller",
            name,
            {**params[name], "wait_for_subscribers": takers},
        ),
    ]
    if PERTURBATION in params:
        perturbation = {**params[PERTURBATION], "wait_for_subscribers": takers}
        specs.append(NodeSpec("exo_plant", "perturbation", PERTURBATION, perturbation))
    if recording:
        specs.append(NodeSpec("exo_bag", "recorder", RECORDER, recorder))
    return specs


def params_file_text(specs: list[NodeSpec]) -> str:
    """One ROS 2 parameter file of every node's parameters (a section each)."""
    doc = {s.name: {"ros__parameters": dict(s.parameters)} for s in specs}
    return str(yaml.safe_dump(doc, sort_keys=False))


def compose_from_arguments(
    scenario: str = "", model: str = "", controller: str = "", bag: str = "", duration: str = ""
) -> list[NodeSpec]:
    """``compose`` of the launch file's arguments (empty strings: not given).

    ``duration`` (s) is set in every node that takes ``duration_s``, as ``exo --duration``.
    """
    overrides: dict[str, object] = {"model": model} if model else {}
    if duration:
        try:
            overrides["duration_s"] = float(duration)
        except ValueError:
            raise ParameterError("duration", duration, "must be a number of seconds") from None
    loaded = load_scenario(scenario or None, overrides, controller or None)
    return compose(loaded, bag or None)
