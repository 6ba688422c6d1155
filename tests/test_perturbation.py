"""Hip-force perturbations: the schedule's statistics, seeds, and the same forces in the graph."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from exo_bag.reader import read_messages
from exo_bringup.graph import run_graph
from exo_controllers.config import ControllerConfig
from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_plant.perturbation import PerturbationConfig, schedule
from exo_sim.headless import simulate


def test_type1_grows_forward_within_its_bound() -> None:
    entries = schedule(PerturbationConfig(kind="type1", seed=3), 60.0)
    stamps = np.array([s for s, _ in entries]) * 1e-9
    forces = np.array([f for _, f in entries])
    assert len(entries) == 600 and np.allclose(np.diff(stamps), 0.1)
    assert np.all(forces >= 0.0) and np.all(forces <= 10.0 * stamps + 1e-12)
    late = forces[stamps > 30.0] / (10.0 * stamps[stamps > 30.0])
    assert 0.4 < late.mean() < 0.6  # uniform in [0, B(t)]


def test_type2_is_small_and_both_ways() -> None:
    forces = np.array([f for _, f in schedule(PerturbationConfig(kind="type2", seed=1), 100.0)])
    assert np.abs(forces).max() <= 5.0 and forces.min() < -4.0 and forces.max() > 4.0
    assert abs(forces.mean()) < 0.5


def test_seeded() -> None:
    a = schedule(PerturbationConfig(kind="type2", seed=7), 5.0)
    assert a == schedule(PerturbationConfig(kind="type2", seed=7), 5.0)
    assert a != schedule(PerturbationConfig(kind="type2", seed=8), 5.0)


def test_step_and_impulse() -> None:
    assert schedule(PerturbationConfig(kind="step", force_n=30.0, start_s=0.2), 1.0) == [
        (200_000_000, 30.0)
    ]
    assert schedule(
        PerturbationConfig(kind="impulse", force_n=80.0, start_s=0.1, impulse_duration_s=0.02), 1.0
    ) == [(100_000_000, 80.0), (120_000_000, 0.0)]
    assert schedule(PerturbationConfig(), 1.0) == []


@pytest.mark.parametrize(
    "field, value",
    [("kind", "type3"), ("interval_s", 0.0), ("type2_max_n", -1.0), ("seed", -2)],
)
def test_invalid_parameters_are_named(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=field if field != "kind" else "perturbation"):
        PerturbationConfig.from_mapping({field: value})


def test_the_graph_applies_exactly_the_headless_forces(tmp_path: Path) -> None:
    """Forces published ahead of their stamps: the graph's trajectory equals the headless one."""
    plant = PlantConfig(duration_s=0.35, seed=2)
    pert = PerturbationConfig(kind="type2", seed=2, interval_s=0.05, type2_max_n=40.0)
    entries = schedule(pert, 0.35)
    expected = simulate(plant, ControllerConfig.of(), hip_forces=entries)
    assert not np.array_equal(expected.q, simulate(plant, ControllerConfig.of()).q)
    bag = tmp_path / "pushed.mcap"
    run_graph(plant, ControllerConfig.of(), bag, perturbation=pert)
    truth = [m.msg for m in read_messages(bag) if m.topic == "/ground_truth/joint_states"]
    q = np.array([m.position for m in truth])
    assert np.abs(q - expected.q).max() <= 1e-9
    forces = [
        (m.msg.header.stamp.sec * 10**9 + m.msg.header.stamp.nanosec, m.msg.wrench.force.x)
        for m in read_messages(bag)
        if m.topic == "/hip_force"
    ]
    assert forces == entries
