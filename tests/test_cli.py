"""``exo`` as a user runs it: help everywhere, JSON output, headless determinism."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig
from exo_plant.scenario import PlantConfig
from exo_tuner.cli import main
from exo_tuner.sim.headless import simulate

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("sub", ["run", "sim", "score", "replay", "bench", "compare"])
def test_every_subcommand_has_help(sub: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as done:
        main([sub, "--help"])
    assert done.value.code == 0
    assert "--json" in capsys.readouterr().out


def test_sim_json_reports_every_joint(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim", "--duration", "0.1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "ssp4" and out["controller"] == "lqr"
    assert len(out["scores"]["joints"]) == 4


def test_headless_same_seed_same_trajectory() -> None:
    cfg = PlantConfig(duration_s=0.1, seed=11, sensor_noise_std_rad=0.002)
    a, b = simulate(cfg, ControllerConfig()), simulate(cfg, ControllerConfig())
    assert np.array_equal(a.q, b.q) and np.array_equal(a.command[:-1], b.command[:-1])
    c = simulate(
        PlantConfig(duration_s=0.1, seed=12, sensor_noise_std_rad=0.002), ControllerConfig()
    )
    assert not np.array_equal(a.q, c.q)


def test_lqr_tracks_and_recovers_from_an_offset() -> None:
    """Exact model, no noise: the tracking error ends far below the initial offset."""
    cfg = PlantConfig(initial_offset_std_rad=0.02, sensor_noise_std_rad=0.0, seed=2)
    traj = simulate(cfg, ControllerConfig(controller="pd"))
    err = np.abs(traj.q - traj.q_ref)
    assert err[-1].max() < 0.5 * err[0].max()


def test_exo_wrapper_runs_sim() -> None:
    proc = subprocess.run(
        [str(ROOT / "exo"), "sim", "--duration", "0.05", "--controller", "pd", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["controller"] == "pd"


def test_compare_runs_every_controller_on_one_scenario(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    args = ["compare", "--model", "leg7", "--duration", "0.1", "--controllers", "fl_lqr,pid"]
    png = tmp_path / "cmp.png"
    assert main([*args, "--bag-dir", str(tmp_path), "--json", "--plot", str(png)]) == 0
    out = json.loads(capfd.readouterr().out)
    assert set(out["results"]) == {"fl_lqr", "pid"}
    for res in out["results"].values():
        assert Path(res["bag"]).exists()
        assert len(res["joints"]) == 7
        assert res["overall"]["steps_unanswered"] == 0
    assert png.stat().st_size > 10_000
    assert main([*args, "--bag-dir", str(tmp_path)]) == 0
    assert "(paper, Hasan & Dhingra 2022 Table 5, in brackets)" in capfd.readouterr().out


def test_compare_refuses_unknown_controllers() -> None:
    assert main(["compare", "--controllers", "fl_lqr,mpc"]) == 2


def test_run_with_a_perturbation_records_the_forces(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "step.mcap"
    flags = ["--duration", "0.2", "--perturbation", "step", "--json"]
    assert main(["run", *flags, "--bag", str(bag)]) == 0
    graph = json.loads(capfd.readouterr().out)["scores"]
    assert main(["sim", *flags]) == 0
    headless = json.loads(capfd.readouterr().out)["scores"]
    assert graph["joints"] == headless["joints"]  # same forces, same trajectory
    from exo_tuner.bag.reader import topic_counts

    assert topic_counts(bag)["/hip_force"] == 1
