"""walker9 in the plant: six commanded joints, nine published coordinates, the original gait."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from exo_bag.reader import read_messages
from exo_bringup.graph import run_graph
from exo_controllers.config import ControllerConfig
from exo_plant.config import PlantConfig
from exo_plant.models.walker9 import Walker9Model
from exo_plant.perturbation import PerturbationConfig, schedule
from exo_plant.plant_core import PlantCore
from exo_sim.headless import simulate

PLANT = PlantConfig(model="walker9", duration_s=0.3, initial_offset_std_rad=0.0, seed=1)
PD = ControllerConfig.of(controller="pd", model="walker9")
LQR = ControllerConfig.of(controller="periodic_lqr", model="walker9", qr_ratio=1.0)


def test_plant_commands_six_joints_publishes_nine() -> None:
    plant = PlantCore(PLANT)
    assert plant.command_names == plant.joint_names[3:] and len(plant.joint_names) == 9
    assert (plant.integrator, plant.substeps) == ("rosenbrock", 4)  # the stiff contact's default
    plant.advance(plant.check_command(list(plant.command_names), [1.0] * 6))
    assert plant.measure().effort_applied.tolist() == [0.0, 0.0, 0.0] + [1.0] * 6


def test_pd_walks_the_original_gait_for_a_while() -> None:
    traj = simulate(PLANT, PD)
    assert traj.q[:, 1].min() > 0.8  # the hip stays up
    assert traj.q[-1, 0] > 0.3  # and moves forward, ~1.3 m/s
    assert np.degrees(np.abs(traj.q[:, 3:] - traj.q_ref[:, 3:])).max() < 10.0


@pytest.mark.parametrize("controller", [PD, LQR], ids=["pd", "periodic_lqr"])
def test_graph_equals_headless_with_a_push(tmp_path: Path, controller: ControllerConfig) -> None:
    plant = PlantConfig(model="walker9", duration_s=0.1, seed=2)
    pert = PerturbationConfig(kind="type2", seed=2, type2_max_n=20.0, interval_s=0.02)
    expected = simulate(plant, controller, hip_forces=schedule(pert, 0.1))
    bag = tmp_path / "walker.mcap"
    run_graph(plant, controller, bag, perturbation=pert)
    truth = [m.msg for m in read_messages(bag) if m.topic == "/ground_truth/joint_states"]
    assert np.abs(np.array([m.position for m in truth]) - expected.q).max() <= 1e-9
    cmd = next(m.msg for m in read_messages(bag) if m.topic == "/joint_commands")
    assert list(cmd.name) == ["hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l"]


def test_a_fall_ends_the_run_cleanly(tmp_path: Path) -> None:
    """A hard shove topples the walker: the run stops at the hip's first sample below 0.6 m."""
    from exo_scoring.from_bag import run_data_from_bag

    plant = PlantConfig(model="walker9", duration_s=2.0, seed=1)
    shove = PerturbationConfig(kind="step", force_n=600.0, start_s=0.05)
    traj = simulate(plant, PD, hip_forces=schedule(shove, 2.0))
    assert traj.fallen_ns is not None and traj.fallen_ns < 2_000_000_000
    end = Walker9Model.fall_height_m
    assert traj.q[-1, 1] < end <= traj.q[:-1, 1].min()
    assert len(traj.t_ns) == traj.fallen_ns // 1_000_000 + 1
    bag = tmp_path / "fall.mcap"
    result = run_graph(plant, PD, bag, perturbation=shove)
    assert result.steps * 1_000_000 == traj.fallen_ns
    messages = [
        s.message for m in read_messages(bag) if m.topic == "/diagnostics" for s in m.msg.status
    ]
    assert any("fell" in msg for msg in messages)
    assert run_data_from_bag(bag).time_to_fall_s == traj.fallen_ns * 1e-9


def test_the_original_gait_can_be_chosen_in_the_graph_and_headless(tmp_path: Path) -> None:
    plant = PlantConfig(model="walker9", duration_s=0.05, seed=2, gait="original")
    lqr = ControllerConfig.of(controller="periodic_lqr", model="walker9", gait="original")
    expected = simulate(plant, lqr)
    default = simulate(PlantConfig(model="walker9", duration_s=0.05, seed=2), LQR)
    assert np.abs(expected.q_ref - default.q_ref).max() > 1e-4  # another gait
    bag = tmp_path / "original.mcap"
    run_graph(plant, lqr, bag)
    truth = [m.msg for m in read_messages(bag) if m.topic == "/ground_truth/joint_states"]
    assert np.abs(np.array([m.position for m in truth]) - expected.q).max() <= 1e-9


def test_a_gait_is_walker9s_alone() -> None:
    from exo_core.errors import ParameterError

    with pytest.raises(ParameterError, match="gait"):
        PlantConfig(model="ssp4", gait="original")
    with pytest.raises(ParameterError, match="gait"):
        PlantConfig(model="walker9", gait="mine")
    with pytest.raises(ParameterError, match="gait"):
        ControllerConfig.of(controller="pd", model="ssp4", gait="project")
