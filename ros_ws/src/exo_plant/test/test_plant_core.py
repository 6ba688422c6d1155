"""The plant core: command checks, hip-force hold, saturation, phases, determinism, config."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exo_core.errors import CommandError, ParameterError
from exo_plant.config import PlantConfig
from exo_plant.plant_core import PlantCore

NAMES = ["phi_stance_leg", "theta1_swing_thigh", "theta2_swing_shank", "thetaA_swing_foot"]


def test_command_accepted_in_any_order() -> None:
    plant = PlantCore(PlantConfig())
    u = plant.check_command(NAMES[::-1], [4.0, 3.0, 2.0, 1.0])
    assert u.tolist() == [1.0, 2.0, 3.0, 4.0]


@pytest.mark.parametrize(
    "names, efforts, reason",
    [
        (NAMES, [0.0, math.nan, 0.0, 0.0], "nan"),
        (NAMES, [0.0, math.inf, 0.0, 0.0], "nan"),
        (NAMES[:3], [0.0, 0.0, 0.0], "joint_count"),
        (NAMES, [0.0, 0.0, 0.0], "joint_count"),
        ([*NAMES[:3], "knee"], [0.0] * 4, "unknown_joint"),
        ([NAMES[0]] * 4, [0.0] * 4, "unknown_joint"),
    ],
)
def test_bad_commands_rejected_whole(names: list[str], efforts: list[float], reason: str) -> None:
    plant = PlantCore(PlantConfig())
    with pytest.raises(CommandError) as err:
        plant.check_command(names, efforts)
    assert err.value.reason == reason


def test_unanswered_step_applies_zero_and_is_counted() -> None:
    plant = PlantCore(PlantConfig())
    plant.advance(None)
    assert plant.stats["unanswered"] == 1
    assert np.array_equal(plant.measure().effort_applied, np.zeros(4))


def test_effort_saturates() -> None:
    plant = PlantCore(PlantConfig(effort_limit_n_m=10.0))
    plant.advance(np.array([100.0, -100.0, 1.0, 0.0]))
    assert plant.measure().effort_applied.tolist() == [10.0, -10.0, 1.0, 0.0]
    assert plant.stats["saturated"] == 1


def test_hip_force_zero_order_hold_by_stamp() -> None:
    plant = PlantCore(PlantConfig())
    plant.set_hip_force(5_000_000, 20.0)
    plant.set_hip_force(2_000_000, 10.0)
    assert plant.hip_force_at(1_999_999) == 0.0
    assert plant.hip_force_at(2_000_000) == 10.0
    assert plant.hip_force_at(4_999_999) == 10.0
    assert plant.hip_force_at(9_000_000) == 20.0
    plant.set_hip_force(5_000_000, 30.0)
    assert plant.hip_force_at(5_000_000) == 30.0
    with pytest.raises(CommandError):
        plant.set_hip_force(6_000_000, math.nan)


def test_hip_force_changes_the_motion() -> None:
    a, b = PlantCore(PlantConfig(seed=3)), PlantCore(PlantConfig(seed=3))
    b.set_hip_force(0, 50.0)
    for _ in range(20):
        a.advance(np.zeros(4))
        b.advance(np.zeros(4))
    assert not np.allclose(a.q, b.q)


def test_same_seed_same_noise_and_offset() -> None:
    cfg = PlantConfig(seed=7, sensor_noise_std_rad=0.01)
    a, b, c = (
        PlantCore(cfg),
        PlantCore(cfg),
        PlantCore(PlantConfig(seed=8, sensor_noise_std_rad=0.01)),
    )
    assert np.array_equal(a.measure().q_measured, b.measure().q_measured)
    assert not np.array_equal(a.measure().q_measured, c.measure().q_measured)
    m1 = a.measure()
    assert np.array_equal(m1.q_measured, a.measure().q_measured)  # one draw per step


def test_phase_boundary_reseats_by_the_reference_jump() -> None:
    plant = PlantCore(PlantConfig(phases=2, initial_offset_std_rad=0.0))
    before = None
    while plant.step_index * plant.dt_ns < plant.reference.phase_duration_s * 1e9:
        before = plant.q.copy()
        plant.advance(np.zeros(4))
    assert before is not None
    assert np.linalg.norm(plant.q - before) > 0.1  # the skipped double support


@pytest.mark.parametrize(
    "field, value",
    [
        ("control_period_s", 0.0),
        ("control_period_s", -0.001),
        ("substeps", -1),
        ("model", "hexapod"),
        ("phases", 0),
        ("effort_limit_n_m", -5.0),
        ("sensor_noise_std_rad", -0.1),
        ("control_period_s", 1e-10),
    ],
)
def test_invalid_plant_parameters_are_named(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=f"'{field}'"):
        PlantConfig.from_mapping({field: value})


def test_unknown_and_mistyped_plant_parameters() -> None:
    with pytest.raises(ParameterError, match="unknown plant parameter"):
        PlantConfig.from_mapping({"dt": 0.001})
    with pytest.raises(ParameterError, match=r"'substeps'.*int"):
        PlantConfig.from_mapping({"substeps": 1.5})
    assert PlantConfig.from_mapping({"duration_s": 2}).duration_s == 2.0


def test_a_run_past_the_end_of_the_reference_says_so() -> None:
    """ssp4's one single support lasts 0.394 s; a 3 s run holds its last pose for 2.6 s."""
    long = PlantCore(PlantConfig(model="ssp4", duration_s=3.0)).past_reference
    assert long is not None and "past the end of ssp4's reference (0.3942 s" in long
    assert PlantCore(PlantConfig(model="ssp4")).past_reference is None  # the whole reference
    assert PlantCore(PlantConfig(model="ssp4", duration_s=0.3)).past_reference is None
    assert PlantCore(PlantConfig(model="ssp4", duration_s=0.78, phases=2)).past_reference is None
