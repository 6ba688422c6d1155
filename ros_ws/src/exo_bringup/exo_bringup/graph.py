"""The in-process graph: plant, controller and recorder nodes on one EventsExecutor.

Each run gets its own rclpy ``Context`` (so runs never share state) in the process's
``ROS_DOMAIN_ID`` with discovery kept on this machine by the caller's environment. The plant is
started only once every topic is matched (the recorder must not miss step 0), and the run ends
once the recorder has received every message the nodes published.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future

from exo_bag.nodes.recorder_node import STATUS_TOPIC
from exo_bringup.composition import NodeSpec, compose
from exo_bringup.scenario import Scenario, flat_parameters
from exo_controllers.config import ControllerConfig, ControllerNodeOptions
from exo_controllers.laws.base import GroundReactionLaw
from exo_controllers.nodes.controller_node import ControllerNode
from exo_core.provenance import run_metadata
from exo_core.ros.entry import keep_dds_local
from exo_plant.config import PlantConfig, PlantNodeOptions
from exo_plant.nodes.perturbation_node import PerturbationNode
from exo_plant.nodes.plant_node import PlantNode
from exo_plant.perturbation import PerturbationConfig, PerturbationNodeOptions
from exo_tuner.errors import ExoTunerError

MATCH_TIMEOUT_S = 30.0
DRAIN_TIMEOUT_S = 30.0
CRASH_DRAIN_S = 0.2


@dataclass(frozen=True)
class GraphResult:
    """What a graph run did; ``verdict``: why it failed (``PlantCore.verdict``), else None."""

    bag_path: Path | None
    steps: int
    faults: Mapping[str, int]
    wall_s: float
    verdict: str | None = None


def as_parameters(values: Mapping[str, object]) -> list[Parameter]:
    """ROS parameters of a mapping of flat values (``flat_parameters``, ``compose``)."""
    return [Parameter(key, value=value) for key, value in values.items()]


# What the in-process graph changes of a plant started alone: it starts the plant itself, once
# every topic is matched, and it does not shut the context down at the end.
IN_PROCESS_PLANT = {"autostart": False, "exit_when_done": False}


def make_plant_node(context: rclpy.Context, config: PlantConfig, **extra: object) -> PlantNode:
    """A plant node of ``config`` on sim time that waits for ``start()`` (the graph's way)."""
    values = {**flat_parameters(config), "use_sim_time": True, **IN_PROCESS_PLANT, **extra}
    return PlantNode(context=context, parameter_overrides=as_parameters(values))


def make_controller_node(context: rclpy.Context, config: ControllerConfig) -> ControllerNode:
    """The controller node of ``config`` on sim time."""
    values = {**flat_parameters(config), "use_sim_time": True}
    del values["controller"]
    return ControllerNode(
        config.controller, context=context, parameter_overrides=as_parameters(values)
    )


def _node_of(spec: NodeSpec, context: rclpy.Context) -> Node:
    """The in-process node of ``spec`` (the recorder is made apart: it may be a process)."""
    if spec.executable == "plant":
        values = {**spec.parameters, **IN_PROCESS_PLANT}
        return PlantNode(context=context, parameter_overrides=as_parameters(values))
    if spec.executable == "perturbation":
        return PerturbationNode(context=context, parameter_overrides=as_parameters(spec.parameters))
    return ControllerNode(
        spec.name, context=context, parameter_overrides=as_parameters(spec.parameters)
    )


def _drain(executor: object, duration_s: float) -> None:
    """Spin for ``duration_s``, ignoring further errors (best effort after a crash)."""
    end = time.monotonic() + duration_s
    while time.monotonic() < end:
        try:
            executor.spin_once(timeout_sec=0.01)  # type: ignore[attr-defined]
        except Exception:
            continue


def _wait(executor: object, condition: object, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():  # type: ignore[operator]
        if time.monotonic() > deadline:
            raise ExoTunerError(f"graph: {what} within {timeout_s} s")
        executor.spin_once(timeout_sec=0.01)  # type: ignore[attr-defined]


class _RecorderProcess:
    """The recorder as a process of its own (as ``ros2 run exo_tuner recorder`` would be).

    It is followed through its ``/recorder/status`` reports: the counts of every topic it has
    written. ``close`` asks it to finish the bag (SIGINT) and waits for it.
    """

    def __init__(self, node: Node, parameters: Mapping[str, object], tmp: Path) -> None:
        params = tmp / "recorder.yaml"
        values = {**parameters, "status_period_s": 0.02}
        params.write_text(yaml.safe_dump({"recorder": {"ros__parameters": values}}))
        self.counts: dict[str, int] = {}
        self.publishers: dict[str, int] = {}
        node.create_subscription(DiagnosticArray, STATUS_TOPIC, self._on_status, 10)
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "exo_bag.nodes.recorder_node",
                "--ros-args",
                "--params-file",
                str(params),
                "--disable-rosout-logs",
            ],
            env=os.environ.copy(),
        )

    def _on_status(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == "recorder/status":
                values = {kv.key: int(kv.value) for kv in status.values}
                prefix = "publishers "
                self.counts = {k: v for k, v in values.items() if not k.startswith(prefix)}
                self.publishers = {
                    k[len(prefix) :]: v for k, v in values.items() if k.startswith(prefix)
                }

    def connected(self, topics: list[str]) -> bool:
        """Whether the recorder has discovered a publisher on each of ``topics``."""
        return all(self.publishers.get(t, 0) >= 1 for t in topics)

    def received(self, topic: str) -> int:
        """Messages on ``topic`` the recorder last reported as written."""
        return self.counts.get(topic, 0)

    def close(self) -> None:
        """Finish the bag; raise if the recorder failed."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            code = self.proc.wait(timeout=DRAIN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            code = self.proc.wait()
        if code != 0:
            raise ExoTunerError(f"graph: the recorder process exited with status {code}")


def run_graph(
    plant_config: PlantConfig,
    controller_config: ControllerConfig,
    bag_path: Path | None = None,
    real_time_factor: float = 0.0,
    command_timeout_s: float = 2.0,
    perturbation: PerturbationConfig | None = None,
    recorder_process: bool = False,
) -> GraphResult:
    """``run_scenario`` of the scenario these configurations make."""
    scenario = Scenario(
        plant_config,
        controller_config,
        perturbation or PerturbationConfig(),
        PlantNodeOptions(command_timeout_s=command_timeout_s, real_time_factor=real_time_factor),
        ControllerNodeOptions(duration_s=plant_config.duration_s),
        PerturbationNodeOptions(duration_s=plant_config.duration_s),
    )
    return run_scenario(scenario, bag_path, recorder_process)


def run_scenario(
    scenario: Scenario, bag_path: Path | None = None, recorder_process: bool = False
) -> GraphResult:
    """Run one scenario as a ROS graph in this process; record it if ``bag_path`` is given.

    The nodes are those of ``compose(scenario)``, with its parameters. With a perturbation,
    the forces of its first lead interval reach the plant before step 0, the rest go out ahead
    of time as ``/clock`` advances. With ``recorder_process`` the recorder runs as a process
    of its own (on another core) and the run ends once its status reports every message; the
    bag is the same.
    """
    from exo_bag.nodes.recorder_node import RecorderNode

    keep_dds_local("exostack graph")
    context = rclpy.Context()
    rclpy.init(context=context)
    nodes: list[Node] = []
    recorder: RecorderNode | _RecorderProcess | None = None
    executor = None
    tmp = tempfile.TemporaryDirectory()
    plant_config, controller_config = scenario.plant, scenario.controller
    try:
        specs = compose(scenario, bag_path)
        made = {s.name: _node_of(s, context) for s in specs if s.package != "exo_bag"}
        nodes.extend(made.values())
        plant = made["plant"]
        controller = made[controller_config.controller]
        perturber = made.get("perturbation")
        assert isinstance(plant, PlantNode) and isinstance(controller, ControllerNode)
        assert perturber is None or isinstance(perturber, PerturbationNode)
        if bag_path is not None:
            bag_path.parent.mkdir(parents=True, exist_ok=True)
            meta = run_metadata(plant_config, controller_config)
            values = {**specs[-1].parameters, "metadata_json": json.dumps(meta)}
            if recorder_process:
                recorder = _RecorderProcess(plant, values, Path(tmp.name))
            else:
                recorder = RecorderNode(context=context, parameter_overrides=as_parameters(values))
                nodes.append(recorder)
        executor = EventsExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        rec = 1 if recorder is not None else 0
        expected = [
            (plant._state_pub, 1 + rec),
            (plant._clock_pub, 2 + rec),  # + the sim-time clocks of plant and controller
            (plant._truth_pub, rec),
            (plant._diag_pub, rec),
            (controller._cmd_pub, 1 + rec),
            (plant._ref_pub, rec),
        ]
        if perturber is not None:
            expected.append((perturber._pub, 1 + rec))
        if plant._grf_pub is not None and plant._cap_pub is not None:
            uses_grf = isinstance(controller.law, GroundReactionLaw)
            expected += [(plant._grf_pub, int(uses_grf) + rec), (plant._cap_pub, rec)]
        _wait(
            executor,
            lambda: all(p.get_subscription_count() >= n for p, n in expected),
            MATCH_TIMEOUT_S,
            "topics not matched",
        )
        if isinstance(recorder, _RecorderProcess):
            # Discovery is asymmetric: the recorder must also have matched every publisher.
            topics = sorted({p.topic_name for p, _ in expected})
            rp = recorder
            _wait(
                executor,
                lambda: rp.connected(topics),
                MATCH_TIMEOUT_S,
                "the recorder process did not discover every publisher",
            )
        if perturber is not None:
            perturber.start()
            p = perturber
            _wait(
                executor,
                lambda: plant.core.hip_forces_scheduled >= p.published,
                MATCH_TIMEOUT_S,
                "the first hip forces did not reach the plant",
            )
        wall0 = time.monotonic()
        finished = Future()
        plant.on_finished = lambda: finished.set_result(True)
        plant.start()
        while not finished.done():
            executor.spin_once(timeout_sec=0.1)
        wall = time.monotonic() - wall0
        # The controller answers the final state too (the plant ignores it); wait for it so that
        # every bag of the scenario holds the same messages. A state it refused has no answer.
        _wait(
            executor,
            lambda: controller.answered + controller.refused.total() >= plant.published,
            DRAIN_TIMEOUT_S,
            "controller did not answer the final state",
        )
        if recorder is not None:
            want = {
                "/clock": plant.published,
                "/joint_states": plant.published,
                "/ground_truth/joint_states": plant.published,
                "/joint_commands": controller.answered,
                "/reference": plant.published,
                "/diagnostics": plant.diagnostics_published,
            }
            if perturber is not None:
                want["/hip_force"] = perturber.published
            if plant._grf_pub is not None:
                want["/ground_reaction"] = want["/capacitor"] = plant.published
            _wait(
                executor,
                lambda: all(recorder.received(t) >= n for t, n in want.items()),
                DRAIN_TIMEOUT_S,
                f"recorder did not receive every message ({want})",
            )
        return GraphResult(bag_path, plant.core.step_index, dict(plant.faults), wall, plant.verdict)
    except BaseException:
        # A node raised: give the recorder what is already in flight, then finish the bag.
        if executor is not None and recorder is not None:
            _drain(executor, CRASH_DRAIN_S)
        raise
    finally:
        tmp.cleanup()
        if recorder is not None:
            recorder.close()
        if executor is not None:
            executor.shutdown()
        for node in nodes:
            node.destroy_node()
        context.try_shutdown()
