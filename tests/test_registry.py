"""Laws and models from another package join through entry points (``exostack.laws|models``).

``examples/exo_test_law`` is such a package (``soft_pd``, a PD with soft gains and settings of
its own; ``bare_pd``, a bare builder; ``ssp4_heavy``, a model). It is installed
for the test only, with pip into a temporary folder, never into the project's environment; the
test then finds it by name everywhere a project law is found: the registry, a scenario, ``exo
sim`` and ``exo run``, and the generic controller executable started as ``ros2 run`` would.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from graph_helpers import executable, stop_all

from exo_bag.reader import read_messages
from exo_bringup.cli import main
from exo_bringup.composition import compose
from exo_bringup.scenario import load_scenario
from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.pd import PdLaw
from exo_controllers.registry import law_names, law_spec, refresh
from exo_core.errors import ExoError
from exo_plant.registry import model_names
from exo_plant.registry import refresh as refresh_models

FIXTURE = Path(__file__).parents[1] / "examples" / "exo_test_law"
LAW = "soft_pd"


@pytest.fixture(scope="module")
def outside_law(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """``exo_test_law`` installed into a folder of its own, on ``sys.path`` for this module."""
    root = tmp_path_factory.mktemp("outside")
    source = root / "src"
    shutil.copytree(FIXTURE, source)  # pip builds in place: not in the repository
    target = root / "site"
    pip = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation"]
    subprocess.run([*pip, "--no-index", "--target", str(target), str(source)], check=True)
    sys.path.insert(0, str(target))
    refresh()
    refresh_models()
    try:
        yield target
    finally:
        sys.path.remove(str(target))
        sys.modules.pop("exo_test_law", None)
        sys.modules.pop("exo_test_law.model", None)
        refresh()
        refresh_models()


def test_the_law_is_found_by_name(outside_law: Path) -> None:
    assert LAW in law_names()
    assert law_names()[:8] == (
        "lqr",
        "pd",
        "fl_lqr",
        "pid",
        "ctc",
        "smc",
        "impedance",
        "periodic_lqr",
    )
    scenario = load_scenario(None, {"duration_s": 0.05}, controller=LAW)
    assert scenario.controller.controller == LAW
    specs = compose(scenario)
    assert (specs[1].package, specs[1].executable, specs[1].name) == (
        "exo_controllers",
        "controller",
        LAW,
    )


def test_a_scenario_section_names_it(outside_law: Path, tmp_path: Path) -> None:
    path = tmp_path / "soft.yaml"
    asks = f"plant:\n  ros__parameters: {{controller: {LAW}}}\n"  # whom a plant from it asks
    path.write_text(f"{LAW}:\n  ros__parameters: {{kp: [150.0, 40.0, 10.0, 2.0]}}\n{asks}")
    scenario = load_scenario(path)
    assert scenario.controller.controller == LAW and scenario.controller.settings.kp[1] == 40.0
    # Its own parameter type: its keys, not another law's, and the shared ones.
    path.write_text(f"{LAW}:\n  ros__parameters: {{softness: 0.2}}\n{asks}")
    assert load_scenario(path).controller.settings.softness == 0.2
    path.write_text(f"{LAW}:\n  ros__parameters: {{nodes: 20}}\n{asks}")
    with pytest.raises(ExoError, match=r"nodes.*unknown soft_pd parameter.*known: .*softness"):
        load_scenario(path)


def test_a_bare_builder_is_a_law_without_settings(outside_law: Path) -> None:
    assert "bare_pd" in law_names() and law_spec("bare_pd").keys() == ()
    config = ControllerConfig.of("bare_pd")
    assert isinstance(build_law(config), PdLaw)
    with pytest.raises(ExoError, match="unknown bare_pd parameter"):
        ControllerConfig.of("bare_pd", kp=(1.0,) * 4)


def _exo(*argv: str) -> dict[str, object]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main([*argv, "--json"]) == 0
    return json.loads(out.getvalue())  # type: ignore[no-any-return]


def test_exo_sim_and_exo_run_take_it(outside_law: Path, tmp_path: Path) -> None:
    flags = ["--controller", LAW, "--duration", "0.05"]
    sim = _exo("sim", *flags)
    run = _exo("run", *flags, "--bag", str(tmp_path / "soft.mcap"))
    assert sim["controller"] == run["controller"] == LAW
    assert sim["scores"] == run["scores"]
    answers = {
        m.msg.header.frame_id
        for m in read_messages(tmp_path / "soft.mcap")
        if m.topic == "/joint_commands"
    }
    assert answers == {LAW}


def test_the_generic_executable_runs_it_beside_the_plant(outside_law: Path, tmp_path: Path) -> None:
    """``ros2 run exo_controllers controller --ros-args -r __node:=soft_pd`` answers the plant."""
    env = {**os.environ, "PYTHONPATH": f"{outside_law}{os.pathsep}{os.environ['PYTHONPATH']}"}
    sim = ["-p", "use_sim_time:=true"]
    controller = subprocess.Popen(
        [executable("exo_controllers", "controller"), "--ros-args", "-r", f"__node:={LAW}", *sim],
        env=env,
    )
    try:
        plant = subprocess.run(
            [
                executable("exo_plant", "plant"),
                "--ros-args",
                *sim,
                "-p",
                "duration_s:=0.05",
                "-p",
                "command_timeout_s:=30.0",
                "-p",
                f"controller:={LAW}",
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
            check=False,
        )
        assert plant.returncode == 0, plant.stderr
        assert "timeout" not in plant.stderr  # every step answered by soft_pd
    finally:
        stop_all([controller])


def test_a_model_from_another_package_runs_like_the_others(
    outside_law: Path, tmp_path: Path
) -> None:
    """``ssp4_heavy``: in the registry, a scenario (its policy's controller), exo sim = exo run."""
    assert model_names()[:4] == ("ssp4", "leg7", "walker9", "prosthesis3")
    assert "ssp4_heavy" in model_names()
    scenario = load_scenario(None, {"model": "ssp4_heavy", "duration_s": 0.05})
    assert scenario.controller.controller == "lqr" and scenario.controller.model == "ssp4_heavy"
    flags = ["--model", "ssp4_heavy", "--duration", "0.05"]
    sim = _exo("sim", *flags)
    run = _exo("run", *flags, "--bag", str(tmp_path / "heavy.mcap"))
    assert sim["model"] == run["model"] == "ssp4_heavy"
    assert sim["scores"] == run["scores"]
    known = "must be one of ssp4, leg7, walker9, prosthesis3, ssp4_heavy"
    with pytest.raises(ExoError, match=rf"'model'.*{known}"):
        load_scenario(None, {"model": "ssp5"})
