"""walker9's compiled kernel: its dynamics against Pinocchio, its RK4 against the reference
scheme, and the Rosenbrock-W step's order and stiff stability. Its walks against RK4's are in
``exo_sim/test/test_walker9_integrators.py``, its Q/R study in ``exo_tuner``'s tests.
"""

from __future__ import annotations

from dataclasses import replace
from itertools import pairwise

import numpy as np
import pytest
from scipy.optimize import fsolve

from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_plant.integrators import rk4_step
from exo_plant.models import walker9_kernel as kernel
from exo_plant.models.walker9 import Walker9Model
from exo_plant.plant_core import PlantCore
from exo_plant.references.walker9 import Walker9Reference

ZERO9 = np.zeros(9)


def _states(n: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    s = Walker9Reference(1).sample_many(np.linspace(0.0, 1.1, n))
    q = s.q + rng.normal(0.0, 0.05, s.q.shape)
    qd = s.qd + rng.normal(0.0, 0.3, s.qd.shape)
    q[: n // 5, 1] -= 0.05  # deeper in the ground
    return q, qd, rng.normal(0.0, 50.0, (n, 6)), rng.normal(0.0, 20.0, n)


@pytest.mark.parametrize(("passive", "contact"), [(True, True), (False, False), (True, False)])
def test_the_compiled_dynamics_equal_pinocchio(passive: bool, contact: bool) -> None:
    model = Walker9Model(passive=passive, contact=contact)
    tables = kernel.kernel_tables(model.params, passive, contact)
    q, qd, u, f = _states(30, 0)
    want = np.array([model.acceleration(q[i], qd[i], u[i], f[i]) for i in range(30)])
    got = np.array([kernel.acceleration(tables, q[i], qd[i], u[i], f[i]) for i in range(30)])
    assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()


def _gait_states() -> tuple[np.ndarray, np.ndarray]:
    s = Walker9Reference(1).sample_many(np.linspace(0.0, 1.1, 12))
    return s.q, s.qd


def test_the_compiled_rk4_is_the_reference_scheme_to_round_off() -> None:
    model = Walker9Model()
    step = model.compiled_step("rk4")
    q, qd = _gait_states()
    rng = np.random.default_rng(1)
    u, f = rng.normal(0.0, 20.0, (12, 6)), rng.normal(0.0, 20.0, 12)
    for i in range(12):
        x = np.concatenate((q[i], qd[i]))
        want = x
        for _ in range(5):
            want = rk4_step(model.rhs(u[i], f[i]), want, 2e-4)
        assert np.abs(step(x, u[i], f[i], 2e-4, 5) - want).max() <= 1e-11 * np.abs(want).max()


@pytest.mark.parametrize("node", [0, 6])
def test_the_rosenbrock_step_is_second_order(node: int) -> None:
    """Halving h divides the error over 4 ms by about 4 (measured 3.4, 3.7, 4.0 at node 0
    from h = 0.5 ms; against RK4 at 1 us), with the walker unpowered from a gait state."""
    model = Walker9Model()
    step = model.compiled_step("rosenbrock")
    q, qd = _gait_states()
    x, u = np.concatenate((q[node], qd[node])), np.zeros(6)
    span = 0.004
    exact = model.compiled_step("rk4")(x, u, 0.0, span / 4000, 4000)
    errors = [np.abs(step(x, u, 0.0, span / n, n) - exact).max() for n in (8, 16, 32, 64)]
    ratios = [a / b for a, b in pairwise(errors)]
    assert all(r > 3.0 for r in ratios) and 3.5 < ratios[-1] < 5.0, (errors, ratios)


def _standing(walker: Walker9Model) -> tuple[np.ndarray, np.ndarray]:
    """Upright, feet flat, at balance (as ``test_model_walker9``'s standing case)."""

    def posture(z: np.ndarray) -> np.ndarray:
        y, h = z
        return np.array([0.0, y, 0.0, h, 0.0, -h, h, 0.0, -h])

    def residual(z: np.ndarray) -> np.ndarray:
        return walker.inverse_dynamics(posture(z), ZERO9, ZERO9)[1:3]

    z = fsolve(residual, np.array([0.94, -0.05]), xtol=1e-14)
    q = posture(z)
    return q, walker.inverse_dynamics(q, ZERO9, ZERO9)[3:]


def test_the_rosenbrock_step_stands_at_1_ms_where_rk4_diverges() -> None:
    """Stance's friction gives eigenvalues down to -1.14e4 1/s: at 1 ms RK4 amplifies the
    round-off of the balanced posture until it blows up; the Rosenbrock step damps it."""
    walker = Walker9Model()
    q, u = _standing(walker)
    x = np.concatenate((q, ZERO9))
    held = walker.compiled_step("rosenbrock")(x, u, 0.0, 1e-3, 500)
    assert np.abs(held[:9] - q).max() < 1e-8 and np.abs(held[9:]).max() < 1e-7
    with np.errstate(over="ignore", invalid="ignore"):
        blown = walker.compiled_step("rk4")(x, u, 0.0, 1e-3, 500)
    assert not (np.isfinite(blown).all() and np.abs(blown - x).max() < 1.0)


def test_the_plant_takes_the_integrator_and_refuses_it_where_it_has_none() -> None:
    core = PlantCore(PlantConfig(model="walker9"))
    assert (core.integrator, core.substeps) == ("rosenbrock", 4)  # walker9's default
    core = PlantCore(PlantConfig(model="walker9", integrator="rk4"))
    assert (core.integrator, core.substeps) == ("rk4", 5)
    assert PlantCore(PlantConfig(model="ssp4")).integrator == "rk4"
    with pytest.raises(ParameterError, match="written for walker9 only, not ssp4"):
        PlantConfig(model="ssp4", integrator="rosenbrock")
    with pytest.raises(ParameterError, match="must be one of rk4, rosenbrock"):
        PlantConfig(model="walker9", integrator="euler")
    assert replace(PlantConfig(model="walker9"), integrator="rk4").integrator == "rk4"
