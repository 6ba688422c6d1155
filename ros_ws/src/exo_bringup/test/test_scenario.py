"""The scenario: one description of a run, its precedence, its refusals, its composition."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import pytest

from exo_bringup.composition import compose, compose_from_arguments
from exo_bringup.scenario import RECORDER_KEYS, Scenario, installed_scenarios, load_scenario
from exo_controllers.config import CONTROLLER_NAMES
from exo_core.errors import ExoError, ParameterError, ScenarioError
from exo_plant.policy import MODEL_POLICIES

LAUNCH = Path(__file__).resolve().parents[1] / "launch" / "exo.launch.py"
PAPERS = {
    "ssp4_lqr",
    "leg7_compare",
    "walker9_periodic_lqr",
    "walker9_type1",
    "walker9_type2",
    "walker9_step",
    "walker9_impulse",
    "prosthesis3_p1",
    "prosthesis3_low",
}


def _file(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return path


def _one_line(err: pytest.ExceptionInfo[BaseException]) -> str:
    text = str(err.value)
    assert "\n" not in text and text
    return text


def test_defaults_are_the_demo_run() -> None:
    s = load_scenario()
    assert (s.plant.model, s.controller.controller, s.perturbation.kind) == ("ssp4", "lqr", "none")
    assert s.plant.control_period_s == s.controller.control_period_s == 0.001


@pytest.mark.parametrize("model", sorted(MODEL_POLICIES))
def test_the_models_policy_comes_before_the_file_and_the_flags(model: str, tmp_path: Path) -> None:
    policy = MODEL_POLICIES[model]
    s = load_scenario(None, {"model": model})
    assert s.controller.controller == policy.controller
    assert s.plant.control_period_s == s.controller.control_period_s == policy.control_period_s
    assert s.plant.sensor_noise_std_rad == policy.sensor_noise_std_rad
    path = _file(
        tmp_path,
        f"/**:\n  ros__parameters: {{model: {model}}}\n"
        "plant:\n  ros__parameters: {sensor_noise_std_rad: 0.001, seed: 4}\n",
    )
    s = load_scenario(path)
    assert s.plant.sensor_noise_std_rad == 0.001 and s.plant.seed == 4  # the file over the policy
    s = load_scenario(path, {"sensor_noise_std_rad": 0.002})
    assert s.plant.sensor_noise_std_rad == 0.002  # the flags over the file


def test_prosthesis3_runs_at_20_khz_with_exact_sensors_wherever_it_starts() -> None:
    s = load_scenario(None, {"model": "prosthesis3"})
    assert s.plant.control_period_s == 5e-5 and s.controller.controller == "impedance"
    assert s.plant.initial_offset_std_rad == s.plant.sensor_noise_std_rad == 0.0


def test_walker9_takes_the_cycles_that_cover_the_run_in_both_copies() -> None:
    s = load_scenario(None, {"model": "walker9", "duration_s": 2.5})
    assert s.plant.phases == s.controller.phases == 3


def test_a_flag_reaches_every_node_that_takes_it() -> None:
    s = load_scenario(None, {"seed": 7, "kind": "type2", "duration_s": 0.5})
    assert s.plant.seed == s.perturbation.seed == 7
    assert s.plant.duration_s == s.controller_options.duration_s == 0.5
    assert s.perturbation_options.duration_s == 0.5


@pytest.mark.parametrize(
    "text, named",
    [
        ("plannt:\n  ros__parameters: {seed: 1}\n", "plannt"),
        ("plant:\n  ros__parameters: {durration_s: 1.0}\n", "durration_s"),
        ("lqr:\n  ros__parameters: {q_wieghts: [1.0]}\n", "q_wieghts"),
        ("/**:\n  ros__parameters: {nonsense: 1}\n", "nonsense"),
        ("plant: 5\n", "must be a mapping holding 'ros__parameters', not 5"),
        ("plant:\n  ros__parameters: [1, 2]\n", "plant"),
        ("plant:\n  ros__parameters: {duration_s: abc}\n", "duration_s"),
        ("plant:\n  ros__parameters: {duration_s: [0.05]}\n", "duration_s"),
        ("plant:\n  ros__parameters: {seed: 1.5}\n", "seed"),
        ("plant:\n  ros__parameters: {friction: 1}\n", "friction"),
        ("lqr:\n  ros__parameters: {nodes: 10.0, Q: [a, b]}\n", "Q"),
        ("/**:\n  ros__parameters: {seed: 1}\nplant:\n  ros__parameters: {seed: 2}\n", "seed"),
        ("plant:\n  ros__parameters: {control_period_s: 0.002}\n", "control_period_s"),
        (
            "/**:\n  ros__parameters: {model: leg7}\nlqr:\n  ros__parameters: {model: ssp4}\n",
            "model",
        ),
        ("- plant\n", "mapping"),
        ("plant: [\n", "YAML"),
    ],
)
def test_a_bad_file_is_refused_in_one_line_naming_what(
    text: str, named: str, tmp_path: Path
) -> None:
    with pytest.raises(ExoError) as err:
        load_scenario(_file(tmp_path, text))
    assert named in _one_line(err)


def test_unknown_names_are_refused_with_the_valid_ones(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario(_file(tmp_path, "plannt:\n  ros__parameters: {}\n"))
    assert "plant" in str(err.value) and "perturbation" in str(err.value)
    assert "(did you mean 'plant'?)" in str(err.value)  # the nearest valid name
    with pytest.raises(ParameterError) as perr:
        load_scenario(_file(tmp_path, "plant:\n  ros__parameters: {durration_s: 1.0}\n"))
    assert "(did you mean 'duration_s'?)" in str(perr.value)
    with pytest.raises(ParameterError) as perr:
        load_scenario(_file(tmp_path, "lqr:\n  ros__parameters: {q_wieghts: [1.0]}\n"))
    assert "unknown lqr parameter" in str(perr.value) and "known: Q, R" in str(perr.value)


def test_a_file_that_is_not_utf8_or_not_there_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes(b"plant:\n  ros__parameters: {gait: \xe9}\n")
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert "UTF-8" in _one_line(err)
    with pytest.raises(ScenarioError) as err:
        load_scenario(tmp_path / "missing.yaml")
    assert "neither a file nor an installed one" in _one_line(err)


def test_the_controller_is_the_flag_else_the_plants_else_the_models_and_the_plant_asks_it(
    tmp_path: Path,
) -> None:
    """The plant answers only the controller it asks (its ``controller``): the scenario sets
    it to the one that runs, and refuses a file whose only controller section is not the one a
    plant started from the file asks (the model's own, unless the plant's section names one)."""
    assert load_scenario().plant_options.controller == "lqr"
    one = _file(tmp_path, "pid:\n  ros__parameters: {feedforward: true}\n")
    with pytest.raises(ScenarioError) as err:
        load_scenario(one)
    assert "controller: pid" in _one_line(err) and "ssp4's own controller, lqr" in _one_line(err)
    named = tmp_path / "named.yaml"
    named.write_text(one.read_text() + "plant:\n  ros__parameters: {controller: pid}\n")
    s = load_scenario(named)
    assert (s.controller.controller, s.plant_options.controller) == ("pid", "pid")
    assert s.controller.settings.feedforward is True
    flagged = load_scenario(one, controller="lqr")
    assert (flagged.controller.controller, flagged.plant_options.controller) == ("lqr", "lqr")
    assert load_scenario(named, controller="smc").plant_options.controller == "smc"
    anyone = tmp_path / "any.yaml"
    anyone.write_text(one.read_text() + "plant:\n  ros__parameters: {controller: ''}\n")
    s = load_scenario(anyone)  # "" asks any controller: the file's only section runs
    assert (s.controller.controller, s.plant_options.controller) == ("pid", "")
    two = tmp_path / "two.yaml"
    two.write_text("pid:\n  ros__parameters: {}\nsmc:\n  ros__parameters: {}\n")
    with pytest.raises(ScenarioError) as err:
        load_scenario(two)
    assert "--controller" in _one_line(err)
    s = load_scenario(two, controller="smc")
    assert (s.controller.controller, s.plant_options.controller) == ("smc", "smc")


def test_impedance_values_refuse_a_file_without_them(tmp_path: Path) -> None:
    empty = tmp_path / "imp.yaml"
    empty.write_text("{}\n")
    flags = {"model": "prosthesis3"}
    with pytest.raises(ScenarioError) as err:
        load_scenario(None, flags, impedance=str(empty))
    assert "no impedance parameter" in _one_line(err)
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("inertai: [1.0]\n")
    with pytest.raises(ParameterError) as perr:
        load_scenario(None, flags, impedance=str(wrong))
    assert "inertai" in str(perr.value)
    assert load_scenario(None, flags, impedance="low").controller.settings.impedance_preset == "low"
    with pytest.raises(ScenarioError):
        load_scenario(None, {}, impedance="low")  # ssp4 takes no impedance controller


def test_the_papers_scenarios_are_installed_and_load() -> None:
    installed = installed_scenarios()
    assert set(installed) >= PAPERS
    for name in PAPERS:
        sections = installed[name].read_text()
        names = [n for n in CONTROLLER_NAMES if f"\n{n}:" in f"\n{sections}"]
        for controller in names:
            s = load_scenario(name, controller=controller if len(names) > 1 else None)
            assert s.controller.controller == controller
    assert load_scenario("walker9_type1").perturbation.kind == "type1"
    assert load_scenario("walker9_type1").plant.phases == 10
    assert load_scenario("prosthesis3_low").controller.settings.impedance_preset == "low"


def test_a_scenario_written_out_reads_back_the_same(tmp_path: Path) -> None:
    for name in ("ssp4_lqr", "walker9_type2", "prosthesis3_low"):
        s = load_scenario(name)
        path = tmp_path / f"{name}.yaml"
        path.write_text(s.to_yaml())
        again = load_scenario(path)
        assert again.node_parameters() == s.node_parameters()
        assert (again.plant, again.controller, again.perturbation) == (
            s.plant,
            s.controller,
            s.perturbation,
        )


def test_the_composition_has_one_node_per_role() -> None:
    plain = compose(load_scenario())
    assert [(n.package, n.executable) for n in plain] == [
        ("exo_plant", "plant"),
        ("exo_controllers", "lqr"),
    ]
    assert plain[0].parameters["wait_for_subscribers"] == 1
    assert plain[0].parameters["controller"] == "lqr"  # the plant asks the controller that runs
    # The controller's first answer waits for the plant, and for the recorder when it records.
    assert plain[1].parameters["wait_for_subscribers"] == 1
    full = compose(load_scenario("walker9_type1"), bag_path="b.mcap")
    assert [n.name for n in full] == ["plant", "periodic_lqr", "perturbation", "recorder"]
    plant, ctrl, pert, rec = (n.parameters for n in full)
    assert plant["wait_for_subscribers"] == 2 and rec["bag_path"] == "b.mcap"
    assert ctrl["wait_for_subscribers"] == 2 == pert["wait_for_subscribers"]
    # No node reads a ROS clock (compose): none takes /clock back through rclpy's time source.
    assert all("use_sim_time" not in p for p in (plant, ctrl, pert, rec))
    assert pert["kind"] == "type1" and pert["seed"] == plant["seed"]
    assert set(rec) <= set(RECORDER_KEYS)


def test_the_launch_file_composes_through_the_one_function() -> None:
    tree = ast.parse(LAUNCH.read_text())
    called = {
        node.func.id
        for node in ast.walk(tree)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    }
    assert "compose_from_arguments" in called
    specs = compose_from_arguments(scenario="walker9_step", model="", controller="", bag="x.mcap")
    assert [s.name for s in specs] == ["plant", "periodic_lqr", "perturbation", "recorder"]
    specs = compose_from_arguments(model="leg7", controller="pid")
    assert [s.executable for s in specs] == ["plant", "pid"]
    assert specs[0].parameters["model"] == specs[1].parameters["model"] == "leg7"


def test_scenarios_are_values() -> None:
    s = load_scenario("ssp4_lqr")
    assert isinstance(s, Scenario) and s == load_scenario("ssp4_lqr")
    assert s.controller.settings.nodes == 50  # lqr's own settings, at their defaults
    pid = load_scenario(None, {"model": "ssp4"}, controller="pid")
    assert math.isinf(pid.controller.settings.integral_limit)


def test_a_scenario_name_may_carry_its_suffix() -> None:
    assert load_scenario("ssp4_lqr.yaml").plant == load_scenario("ssp4_lqr").plant


def test_an_impedance_file_takes_only_impedance_parameters(tmp_path: Path) -> None:
    other = tmp_path / "other.yaml"
    other.write_text("Q: [1.0, 1.0, 1.0]\nnodes: 10\n")
    with pytest.raises(ParameterError) as err:
        load_scenario(None, {"model": "prosthesis3"}, impedance=str(other))
    assert "unknown impedance parameter" in str(err.value) and "stiffness" in str(err.value)


def test_the_launch_duration_reaches_every_node_that_takes_it() -> None:
    specs = compose_from_arguments(scenario="walker9_type1", duration="0.5")
    plant, ctrl, pert = (s.parameters for s in specs[:3])
    assert plant["duration_s"] == ctrl["duration_s"] == pert["duration_s"] == 0.5
    assert plant["phases"] == 1
    with pytest.raises(ParameterError):
        compose_from_arguments(duration="soon")


def test_scenario_and_params_together_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    from exo_bringup.cli import main

    assert main(["sim", "--scenario", "ssp4_lqr", "--params", "walker9_type1"]) == 2
    err = capsys.readouterr().err
    assert "give one" in err and len(err.strip().splitlines()) == 1
