"""``exo`` as a user runs it: help everywhere, JSON output, headless determinism."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from exo_bringup.cli import main
from exo_controllers.config import ControllerConfig
from exo_plant.config import PlantConfig
from exo_sim.headless import simulate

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
    a, b = simulate(cfg, ControllerConfig.of()), simulate(cfg, ControllerConfig.of())
    assert np.array_equal(a.q, b.q) and np.array_equal(a.command[:-1], b.command[:-1])
    c = simulate(
        PlantConfig(duration_s=0.1, seed=12, sensor_noise_std_rad=0.002), ControllerConfig.of()
    )
    assert not np.array_equal(a.q, c.q)


def test_lqr_tracks_and_recovers_from_an_offset() -> None:
    """Exact model, no noise: the tracking error ends far below the initial offset."""
    cfg = PlantConfig(initial_offset_std_rad=0.02, sensor_noise_std_rad=0.0, seed=2)
    traj = simulate(cfg, ControllerConfig.of(controller="pd"))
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
    from exo_bag.reader import topic_counts

    assert topic_counts(bag)["/hip_force"] == 1


def test_walker9_sim_prints_the_papers_scores(capsys: pytest.CaptureFixture[str]) -> None:
    flags = ["sim", "--model", "walker9", "--controller", "pd", "--duration", "0.05"]
    assert main([*flags, "--json"]) == 0
    walker9 = json.loads(capsys.readouterr().out)["walker9"]
    assert walker9["time_to_fall_sd_s"] is None and walker9["time_to_fall_height_s"] is None
    assert walker9["rms_total_torque_nm"] > walker9["rms_feedback_torque_nm"] > 0.0
    assert len(walker9["table2"]) == 12  # pd's gain: Table 2 with its torque columns
    assert main(flags) == 0
    out = capsys.readouterr().out
    assert "time to fall, hip below 0.75 m: none" in out and "KNE Ang Pos (rad)" in out


def test_walker9_shove_reports_both_fall_times(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """600 N forward from 0.05 s: hip below 0.75 m, then 20 SD off, then the plant's 0.6 m stop."""
    params = tmp_path / "shove.yaml"
    params.write_text("perturbation:\n  ros__parameters: {force_n: 600.0, start_s: 0.05}\n")
    flags = ["--model", "walker9", "--controller", "pd", "--duration", "0.7"]
    pert = ["--perturbation", "step", "--params", str(params), "--json"]
    assert main(["sim", *flags, *pert]) == 0
    out = json.loads(capsys.readouterr().out)
    end_s = out["scores"]["overall"]["time_to_fall_s"]
    height_s, sd_s = (out["walker9"][f"time_to_fall_{rule}_s"] for rule in ("height", "sd"))
    assert end_s is not None and height_s is not None and sd_s is not None
    assert height_s < sd_s <= end_s < 0.7


def test_walker9_run_and_score_report_from_the_bag(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "walker9.mcap"
    flags = ["--model", "walker9", "--controller", "pd", "--duration", "0.05", "--json"]
    assert main(["run", *flags, "--bag", str(bag)]) == 0
    run = json.loads(capfd.readouterr().out)["walker9"]
    assert main(["score", str(bag), "--json"]) == 0
    out, err = capfd.readouterr()
    scored = json.loads(out)["walker9"]
    assert run["table2"] is not None and scored["table2"] is None  # the bag names no controller
    assert "walker9's Table 2 is left out" in err  # and the report says so
    assert scored["rms_state_error"] == run["rms_state_error"]
    assert scored["rms_total_torque_nm"] == run["rms_total_torque_nm"]


@pytest.mark.parametrize("model", ["ssp4", "leg7", "walker9"])
def test_impedance_on_another_model_is_one_line(
    model: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["sim", "--model", model, "--controller", "impedance", "--duration", "0.01"]) == 2
    err = capsys.readouterr().err
    assert "impedance control is for prosthesis3" in err and "Traceback" not in err


def test_run_records_a_rosbag2_folder_that_score_repair_and_rosbags_read(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """``--bag DIR`` (no ``.mcap``): ``DIR/metadata.yaml`` and ``DIR/DIR_0.mcap``, as
    ``ros2 bag record -s mcap -o DIR`` makes them; the same path is the recorder's."""
    from rosbags.rosbag2 import Reader as Rosbag2Reader
    from rosbags.typesys import Stores, get_typestore

    from exo_bag.reader import read_rosbag2_metadata, topic_counts

    bag = tmp_path / "walk"
    flags = ["--duration", "0.05", "--json"]
    assert main(["run", *flags, "--bag", str(bag)]) == 0
    run = json.loads(capfd.readouterr().out)
    assert run["bag"] == str(bag)
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "walk_0.mcap"]
    assert main(["score", str(bag), "--json"]) == 0
    assert json.loads(capfd.readouterr().out)["scores"] == run["scores"]
    counts = topic_counts(bag)
    assert counts["/joint_states"] == 51
    assert run["control_periods"] == 50  # the states less the last (the table says 51 total)
    assert read_rosbag2_metadata(bag)["message_count"] == sum(counts.values())
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with Rosbag2Reader(bag) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == counts
        assert all(c.digest.startswith("RIHS01_") for c in reader.connections)
        states = [
            typestore.deserialize_cdr(raw, c.msgtype)
            for c, _, raw in reader.messages()
            if c.topic == "/joint_states"
        ]
    assert len(states) == 51 and len(states[-1].position) == 4
    assert main(["bag", "repair", str(bag)]) == 0
    assert topic_counts(tmp_path / "walk.repaired") == counts


def test_a_repair_the_file_system_refuses_is_status_1(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """A full disk (here a file-size limit, which refuses the write as a full disk does) or a
    folder where no file can be made: one line and status 1, as for any file that cannot be
    written (docs/tools.md); the trial found status 2, the status of refused input."""
    import os
    import resource
    import signal
    import sys

    bag = tmp_path / "a.mcap"
    assert main(["run", "--duration", "0.05", "--bag", str(bag), "--json"]) == 0
    capfd.readouterr()
    assert main(["bag", "repair", str(bag), "/proc/x.mcap"]) == 1
    err = capfd.readouterr().err
    assert err.startswith("exo bag repair: cannot create bag") and err.count("\n") == 1

    def small_files() -> None:  # in the child: writes past 4 KiB fail with EFBIG
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))

    out = tmp_path / "out.mcap"
    done = subprocess.run(
        [sys.executable, "-m", "exo_bringup.cli", "bag", "repair", str(bag), str(out)],
        capture_output=True,
        text=True,
        preexec_fn=small_files,
        env=os.environ,
        timeout=120,
    )
    assert done.returncode == 1, done.stderr
    assert done.stderr.startswith("exo bag repair: cannot ")  # write or finish the bag
    assert "File too large" in done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mcap"]  # no partial file left


def test_compare_of_leg7_runs_the_papers_load_by_default(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """``exo compare --model leg7``: the paper_load movement (Table 5's 156.7 N m hip flexion
    peak); ``--gait out_and_back`` the raised cosines (16 N m)."""
    args = ["compare", "--model", "leg7", "--controllers", "fl_lqr", "--json"]
    assert main([*args, "--bag-dir", str(tmp_path)]) == 0
    joints = json.loads(capfd.readouterr().out)["results"]["fl_lqr"]["joints"]
    assert joints["hip_flexion"]["peak_torque_nm"] == pytest.approx(156.716, rel=0.2)
    assert main([*args, "--gait", "out_and_back", "--bag-dir", str(tmp_path)]) == 0
    joints = json.loads(capfd.readouterr().out)["results"]["fl_lqr"]["joints"]
    assert joints["hip_flexion"]["peak_torque_nm"] < 30.0


@pytest.mark.parametrize(
    ("argv", "line"),
    [
        (
            ["sim", "--integrator", "euler"],
            "exo sim: argument --integrator: invalid choice: 'euler' (choose from 'rk4', "
            "'rosenbrock') (see exo sim --help)",
        ),
        (["sim", "--duration", "x"], "exo sim: argument --duration: invalid float value: 'x'"),
        (["nope"], "exo: argument command: invalid choice: 'nope'"),
    ],
)
def test_a_refused_command_line_is_one_line(
    argv: list[str], line: str, capfd: pytest.CaptureFixture[str]
) -> None:
    """argparse's own refusal printed the whole usage block before its line."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(line)
