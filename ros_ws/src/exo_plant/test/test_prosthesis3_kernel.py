"""prosthesis3's compiled step (``prosthesis3_kernel``) against the model's own ``rhs`` under
``rk4_step``: one step from many states and drive inputs, and whole runs of the plant."""

from __future__ import annotations

import math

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


def test_the_saturated_tanh_is_maths_tanh_to_the_bit() -> None:
    from exo_plant.models.prosthesis3_kernel import TANH_SATURATED, tanh

    edge = np.nextafter(TANH_SATURATED, 0.0)
    xs = np.concatenate(
        (
            np.linspace(-40.0, 40.0, 4001),
            [TANH_SATURATED, edge, 19.0, 1e300, np.inf, 0.0, -0.0, 5e-324],
        )
    )
    for x in (*xs, *(-xs)):
        got, want = tanh(float(x)), math.tanh(float(x))
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), x
    assert math.isnan(tanh(math.nan))


def test_off_the_belt_the_forces_are_the_zeros_the_tanh_would_give() -> None:
    """The belt skips the friction's ``tanh`` off the belt; its forces keep their signed zeros."""
    from exo_plant.models import prosthesis3_kernel as pk

    p = pk.plant_constants(Prosthesis3Model())
    rng = np.random.default_rng(3)
    for _ in range(500):
        q1 = -float(rng.uniform(1.0, 2.0))  # the foot far off the belt: depth < 0
        q2, q3, d2, d3 = (float(v) for v in rng.normal(0.0, 1.0, 4))
        s2, c2, s3, c3 = math.sin(q2), math.cos(q2), math.sin(q3), math.cos(q3)
        s23, c23 = s2 * c3 + c2 * s3, c2 * c3 - s2 * s3
        l2, l3 = p[pk.L2], p[pk.L3]
        depth = q1 + l2 * s2 + l3 * s23 - p[pk.STANDOFF]
        assert depth < 0.0
        fz = p[pk.BELT_K] * depth * 0.0
        vw = -d2 * (l2 * s2 + l3 * s23) - d3 * l3 * s23
        fx = -p[pk.BELT_MU] * fz * math.tanh((vw - p[pk.BELT_V]) / (2.0 * p[pk.BELT_V0]))
        want = (
            fz,
            fz * (l2 * c2 + l3 * c23) + fx * (l2 * s2 + l3 * s23),
            fz * l3 * c23 + fx * l3 * s23,
        )
        got = pk.belt(p, q1, s2, c2, s23, c23, d2, d3)
        for g, w in zip(got, want, strict=True):
            assert g == w == 0.0 and math.copysign(1.0, g) == math.copysign(1.0, w)
