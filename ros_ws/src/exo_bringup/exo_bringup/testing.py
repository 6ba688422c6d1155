"""Spin your own controller node in-process against any scenario and score its run (for tests).

A controller written as an rclpy node (Python) joins the same in-process graph the project's
graph tests use (``exo_bringup.graph.run_scenario``): the scenario's plant, perturbation and
recorder, with your node in place of the scenario's controller. The run is lockstep on sim
time, so the same scenario and seed give the same bag. In a test::

    from exo_bringup.testing import run_own_controller

    def test_my_controller_tracks_ssp4(tmp_path):
        run = run_own_controller(
            "ssp4_lqr",  # an installed scenario's name, or a scenario file
            lambda context: MyController(context=context),
            tmp_path / "run.mcap",
            overrides={"duration_s": 0.39},
        )
        assert run.scores.overall.steps_unanswered == 0
        assert max(j.rms_error_rad for j in run.scores.joints) < 0.02

The node must be made with the ``context`` it is given (rclpy's ``Node(name, context=context)``)
and must not be named like a node of the graph (``plant``, ``perturbation``, ``recorder``). It
is put on sim time; the plant addresses its states to the node's name. The run ends with the
scenario's duration, and the helper destroys the node. Like every rclpy process of this
project, give each test process a ROS_DOMAIN_ID of its own (``tests/conftest.py`` shows one
way); DDS discovery is kept on this machine unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` says
otherwise.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from exo_bringup.graph import ControllerFactory, GraphResult, run_scenario
from exo_bringup.scenario import Scenario, load_scenario
from exo_scoring.from_bag import run_data_from_bag
from exo_scoring.metrics import ScoreTable, score


@dataclass(frozen=True)
class OwnRun:
    """A run of a user's controller: what the graph did, the bag, and the bag's scores.

    Attributes:
        result: The graph's account (steps, faults by reason, wall time, verdict).
        bag: The recorded run.
        scores: ``exo score``'s table of the bag (``ScoreTable.to_dict`` for JSON).
    """

    result: GraphResult
    bag: Path
    scores: ScoreTable


def run_own_controller(
    scenario: Scenario | str | Path,
    controller: ControllerFactory,
    bag_path: Path,
    overrides: Mapping[str, object] | None = None,
) -> OwnRun:
    """Run ``controller``'s node against ``scenario``, record the run to ``bag_path``, score it.

    Args:
        scenario: A ``Scenario``, a scenario file, or an installed scenario's name (its
            controller sections do not run: ``load_scenario``'s ``replaced_controller``).
        controller: Makes the node, given the run's ``rclpy.Context``.
        bag_path: Where the bag goes (``.mcap``).
        overrides: Scenario parameters over the file's, as ``exo run``'s flags set them
            (``duration_s``, ``seed``, ...); only with a file or a name.

    Raises:
        ExoError: The scenario or its parameters are wrong, or the run failed (its message).
    """
    if isinstance(scenario, Scenario):
        if overrides:
            raise ValueError("overrides go with a scenario file or name, not a Scenario")
        loaded = scenario
    else:
        loaded = load_scenario(scenario, overrides, replaced_controller=True)
    result = run_scenario(loaded, bag_path, controller=controller)
    return OwnRun(result, bag_path, score(run_data_from_bag(bag_path)))
