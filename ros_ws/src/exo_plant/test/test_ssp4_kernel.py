"""ssp4's compiled step (``ssp4_kernel``) against the reference: RK4 on ``Ssp4Model.rhs``
(Pinocchio), step by step and over whole runs of the plant."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from plant_runs import compiled_and_reference

from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_plant.integrators import rk4_step
from exo_plant.models.ssp4 import Ssp4Model
from exo_plant.plant_core import PlantCore
from exo_plant.references.ssp4 import Ssp4Reference


@pytest.mark.parametrize("hip_force_n", [0.0, 35.0])
def test_the_compiled_step_is_rk4_on_pinocchio_to_round_off(hip_force_n: float) -> None:
    model = Ssp4Model()
    step = model.compiled_step("rk4")
    s = Ssp4Reference().sample_many(np.linspace(0.0, 0.39, 10))
    rng = np.random.default_rng(3)
    for i in range(10):
        x = model.internal_state(s.q[i] + rng.normal(0, 0.05, 4), s.qd[i] + rng.normal(0, 0.5, 4))
        u = rng.normal(0.0, 30.0, 4)
        want = x
        for _ in range(3):
            want = rk4_step(model.rhs(u, hip_force_n), want, 1e-3)
        got = step(x, u, hip_force_n, 1e-3, 3)
        assert np.abs(got - want).max() <= 1e-13 * (1.0 + np.abs(want).max())


def test_a_plant_steps_compiled_by_default_and_as_the_reference_on_request() -> None:
    config = replace(PlantConfig(), phases=3)  # the phase jumps too
    compiled_run, reference_run = compiled_and_reference(
        config, 100.0, 10.0, lambda core: np.concatenate((core.q, core.qd))
    )
    assert compiled_run.shape == reference_run.shape
    assert np.abs(compiled_run - reference_run).max() <= 1e-11 * np.abs(reference_run).max()


def test_walker9s_rk4_stays_on_pinocchio_and_an_uncompiled_integrator_is_refused() -> None:
    walker = PlantCore(PlantConfig(model="walker9", integrator="rk4", duration_s=0.01))
    assert not walker.compiled  # the golden RK4 cases' reference
    assert PlantCore(PlantConfig(model="walker9", duration_s=0.01)).compiled  # rosenbrock
    with pytest.raises(ParameterError, match="integrator"):
        Ssp4Model().compiled_step("rosenbrock")
