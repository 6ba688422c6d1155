"""prosthesis3's compiled step (``prosthesis3_kernel``) against the model's own ``rhs`` under
``rk4_step``: one step from many states and drive inputs, and whole runs of the plant."""

from __future__ import annotations

import numpy as np
import pytest
from plant_runs import compiled_and_reference

from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_plant.integrators import rk4_step
from exo_plant.models.prosthesis3 import Prosthesis3Model
from exo_plant.plant_core import PlantCore


def _states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """States on and off the belt (``q1`` the hip height), and drive inputs on either supply."""
    rng = np.random.default_rng(seed)
    core = PlantCore(PlantConfig(model="prosthesis3", duration_s=0.01))
    x0 = core._x
    xs = np.tile(x0, (n, 1))
    xs[:, :3] += rng.normal(0.0, 0.05, (n, 3))
    xs[:, 3:6] += rng.normal(0.0, 1.0, (n, 3))
    xs[:, 6] *= rng.uniform(0.2, 1.0, n)
    u = np.column_stack(
        (
            rng.normal(0.0, 200.0, n),
            rng.normal(0.0, 30.0, n),
            rng.uniform(-1.0, 1.0, n),
            np.where(rng.uniform(size=n) < 0.3, 24.0, 0.0),  # the backup supply on some
        )
    )
    return xs, u


def test_the_compiled_step_is_rk4_on_the_models_rhs_to_rounding() -> None:
    model = Prosthesis3Model()
    step = model.compiled_step("rk4")
    xs, us = _states(40, 1)
    for x, u in zip(xs, us, strict=True):
        want = x
        for _ in range(2):
            want = rk4_step(model.rhs(u, 0.0), want, 5e-5)
        before = x.copy()
        got = step(x, u, 0.0, 5e-5, 2)
        assert np.all(np.abs(got - want) <= 1e-12 * (1.0 + np.abs(want)))
        assert np.array_equal(x, before)  # the plant's state is not written in place


def test_a_plant_steps_compiled_by_default_and_as_the_reference_on_request() -> None:
    config = PlantConfig(model="prosthesis3", duration_s=0.2)
    compiled_run, reference_run = compiled_and_reference(
        config, np.array([2e4, 300.0, 30.0]), 0.0, lambda core: core._x.copy()
    )
    assert compiled_run.shape == reference_run.shape
    scale = 1.0 + np.abs(reference_run).max(axis=0)
    assert np.all(np.abs(compiled_run - reference_run).max(axis=0) <= 1e-10 * scale)


def test_only_rk4_is_compiled() -> None:
    with pytest.raises(ParameterError, match="integrator"):
        Prosthesis3Model().compiled_step("rosenbrock")
