"""Gupta et al.'s before/after (``exo_tuner.ssp4_r_study``): the paper's R, seeds, its table."""

from __future__ import annotations

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig
from exo_core.records import run_data_from_trajectory
from exo_plant.config import PlantConfig
from exo_scoring.metrics import score
from exo_sim.engine import REFERENCE, Run
from exo_tuner.ssp4_r_study import PAPER_NRMSE, R_EQ23, format_table, r_of, run_study, to_dict


def test_eq23_is_passed_whole_and_symmetric() -> None:
    r = np.array(r_of("eq23")).reshape(4, 4)
    assert np.array_equal(r, r.T) and np.array_equal(r, np.array(R_EQ23))
    assert r_of("identity") == (1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="no such case"):
        r_of("eq24")


def test_each_seed_scores_as_its_own_run_on_the_reference_engine() -> None:
    """The study's seed 1 of eq. 23 is the run exo sim would make of it, to rounding."""
    plant = PlantConfig(model="ssp4", seed=0)
    results = run_study(2, plant)
    eq23 = next(r for r in results if r.case == "eq23")
    law = ControllerConfig.of("lqr", model="ssp4").with_settings(R=r_of("eq23"))
    (traj,) = REFERENCE.run([Run(PlantConfig(model="ssp4", seed=1), law)])
    alone = [j.nrmse_percent for j in score(run_data_from_trajectory(traj)).joints]
    assert eq23.nrmse_percent[1] == pytest.approx(alone, rel=1e-6)
    assert eq23.paper_percent == PAPER_NRMSE["eq23"]
    assert np.allclose(eq23.mean, eq23.nrmse_percent.mean(axis=0))


def test_the_table_puts_the_papers_figures_in_brackets() -> None:
    results = run_study(2, PlantConfig(model="ssp4"))
    table = format_table(results, 2)
    assert "R = I" in table and "R of eq. 23" in table and "[11.44]" in table and "[2.92]" in table
    data = to_dict(results, 2)
    assert data["cases"]["identity"]["thetaA_swing_foot"]["paper_percent"] == 11.44  # type: ignore[index]
    assert len(data["cases"]["eq23"]["phi_stance_leg"]["per_seed_percent"]) == 2  # type: ignore[index]
