"""A user's own controller node, spun in-process against a scenario (``exo_bringup.testing``).

The outside example's node (``examples/track_reference``) runs in the graph the project's own
tests use, in place of the scenario's controller: it tracks ssp4 and leg7 as it does when it runs
as a process of its own, and its scores are those of exostack's ``pd`` with the same gains.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import rclpy
import yaml
from ament_index_python.packages import get_package_share_directory
from rclpy.node import Node
from rclpy.parameter import Parameter
from track_reference.node import Track

from exo_bringup.graph import ControllerFactory, make_controller_node, run_scenario
from exo_bringup.scenario import Scenario, load_scenario
from exo_bringup.testing import run_own_controller
from exo_core.errors import GraphError

# model: (installed scenario, seconds, the worst joint's RMS error it must stay within, rad)
CASES = {"ssp4": ("ssp4_lqr", 0.39, 0.02), "leg7": ("leg7_compare", 0.5, 0.02)}


def _gains(model: str) -> dict[str, list[float]]:
    path = Path(get_package_share_directory("track_reference")) / "config" / f"{model}.yaml"
    return dict(yaml.safe_load(path.read_text())["track"]["ros__parameters"])


@pytest.mark.parametrize("model", sorted(CASES))
def test_own_controller_node_tracks_and_scores_as_the_same_law_of_the_project(
    model: str, tmp_path: Path
) -> None:
    name, duration, bound = CASES[model]
    gains = _gains(model)
    overrides = [Parameter(k, value=v) for k, v in gains.items()]
    # The example's leg7 gains are sized for the raised cosines, not leg7_compare's paper_load.
    shape = {"gait": "out_and_back"} if model == "leg7" else {}
    run = run_own_controller(
        name,
        lambda context: Track(context=context, parameter_overrides=overrides),
        tmp_path / "own.mcap",
        overrides={"duration_s": duration, **shape},
    )
    assert run.result.faults == {}
    assert run.scores.overall.steps_unanswered == 0
    worst = max(j.rms_error_rad for j in run.scores.joints)
    assert worst < bound
    # exostack's pd with the same gains runs the same law: the same scores, to rounding.
    scenario = load_scenario(name, {"duration_s": duration, **shape, **gains}, controller="pd")
    own_pd = run_own_controller(scenario, _project_pd(scenario), tmp_path / "pd.mcap")
    for mine, theirs in zip(run.scores.joints, own_pd.scores.joints, strict=True):
        assert mine.rms_error_rad == pytest.approx(theirs.rms_error_rad, rel=1e-6)


def _project_pd(scenario: Scenario) -> ControllerFactory:
    """The project's pd node of ``scenario``, made as a user's factory would make any node."""
    return lambda context: make_controller_node(context, scenario.controller)


def _named(name: str) -> ControllerFactory:
    """A factory of a bare node called ``name``."""
    return lambda context: Node(name, context=context)


def test_a_node_of_another_context_or_a_graph_name_is_refused_in_one_line() -> None:
    other = rclpy.Context()
    rclpy.init(context=other)
    try:
        scenario = load_scenario("ssp4_lqr", {"duration_s": 0.01})
        with pytest.raises(GraphError, match="made with the context it is given"):
            run_scenario(scenario, controller=lambda context: Node("mine", context=other))
        for taken in ("plant", "recorder_taps"):
            with pytest.raises(GraphError, match=f"'{taken}', a node of the graph's own"):
                run_scenario(scenario, controller=_named(taken))
    finally:
        other.try_shutdown()


def test_the_documented_example_runs_as_written(tmp_path: Path) -> None:
    """docs/controllers.md's "Your controller in a test", executed as it is printed there."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "controllers.md").read_text()
    section = text.split("## Your controller in a test", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    namespace: dict[str, object] = {}
    exec(compile(code, "docs/controllers.md", "exec"), namespace)
    namespace["test_track_follows_ssp4"](tmp_path)  # type: ignore[operator]
