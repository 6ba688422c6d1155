"""leg7's paper_load movement: Table 5's peak torques, inside the ranges, reproducible."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig, build_law
from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_plant.models.leg7 import Leg7Model
from exo_plant.plant_core import PlantCore
from exo_plant.references.leg7 import JOINT_LIMITS_DEG, PAPER_LOAD_RESOURCE, paper_load
from exo_tuner.optim.leg7_load import fit_paper_load, peak_ratios, to_yaml_text


def test_the_packaged_movement_has_table_5s_peak_torques_within_20_percent() -> None:
    """The issue's bound is 20 %; the packaged fit is within 0.3 % (frictionless, 400 samples)."""
    ratios = peak_ratios(paper_load(), Leg7Model())
    assert np.all(np.abs(ratios - 1.0) < 0.2)
    assert np.all(np.abs(ratios - 1.0) < 0.003)


def test_it_stays_inside_the_ranges_of_motion_and_repeats_without_a_jump() -> None:
    m = paper_load(3)
    s = m.sample_many(np.linspace(0.0, m.duration_s, 3000))
    lo, hi = np.radians(np.array(JOINT_LIMITS_DEG)).T
    assert np.all(s.q >= lo) and np.all(s.q <= hi)
    a, b = m.sample(0.0), m.sample(m.phase_duration_s)
    assert np.allclose(a.q, b.q, atol=1e-12) and np.allclose(a.qd, b.qd, atol=1e-9)
    assert all(np.all(j == 0) for j in m.phase_jump())
    h = 1e-6  # the rates are the positions' derivatives
    fd = (m.sample(0.3 + h).q - m.sample(0.3 - h).q) / (2 * h)
    assert np.allclose(fd, m.sample(0.3).qd, atol=1e-6)


def test_the_fit_reproduces_the_packaged_file() -> None:
    """``exo tune leg7-load`` (seed 2, 8 starts) writes the packaged file byte for byte."""
    text = resources.files("exo_plant").joinpath(PAPER_LOAD_RESOURCE).read_text()
    assert to_yaml_text(fit_paper_load(Leg7Model(), seed=2, starts=8)) == text


def test_plant_and_controllers_take_it_by_name_and_refuse_what_does_not_fit() -> None:
    plant = PlantCore(PlantConfig(model="leg7", gait="paper_load", duration_s=0.1))
    assert plant.reference.phase_duration_s == pytest.approx(0.7166354266857268)
    law = build_law(ControllerConfig.of(controller="pid", model="leg7", gait="paper_load"))
    assert law.kp[1] == 7900.0  # type: ignore[attr-defined]  # the rule on this movement
    with pytest.raises(ParameterError, match="paper_load has its own shape"):
        PlantCore(PlantConfig(model="leg7", gait="paper_load", reference_period_s=2.0))
    with pytest.raises(ParameterError, match="must be one of leg7's out_and_back, paper_load"):
        PlantConfig(model="leg7", gait="project")
    with pytest.raises(ParameterError, match="must be one of walker9's"):
        PlantConfig(model="walker9", gait="paper_load")
    with pytest.raises(ParameterError, match="only walker9 and leg7 have a choice"):
        PlantConfig(model="ssp4", gait="paper_load")
