"""The batched headless path reproduces one-at-a-time runs."""

from __future__ import annotations

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig
from exo_core.errors import EngineError
from exo_plant.config import PlantConfig
from exo_plant.models import make_model
from exo_plant.models.ssp4_batch import Ssp4Batch, solve_spd
from exo_sim.batch import simulate_batch
from exo_sim.headless import simulate


def test_closed_form_dynamics_match_pinocchio() -> None:
    model = make_model("ssp4", 1.07)
    batch = Ssp4Batch(model.params)  # type: ignore[attr-defined]
    rng = np.random.default_rng(3)
    q, qd = rng.normal(0, 1, (8, 4)), rng.normal(0, 3, (8, 4))
    u, f = rng.normal(0, 30, (8, 4)), rng.normal(0, 40, 8)
    m, h, a = batch.mass_matrix(q), batch.bias(q, qd), batch.acceleration(q, qd, u, f)
    for i in range(8):
        assert np.allclose(m[i], model.mass_matrix(q[i]), atol=1e-12)
        assert np.allclose(h[i], model.inverse_dynamics(q[i], qd[i], np.zeros(4)), atol=1e-10)
        assert np.allclose(a[i], model.acceleration(q[i], qd[i], u[i], float(f[i])), atol=1e-9)


def test_batched_cholesky_solve() -> None:
    rng = np.random.default_rng(4)
    x = rng.normal(size=(5, 6, 6))
    m = x @ np.swapaxes(x, 1, 2) + 6 * np.eye(6)
    b = rng.normal(size=(5, 6))
    assert np.allclose(solve_spd(m, b), np.linalg.solve(m, b[:, :, None])[:, :, 0], atol=1e-12)


def test_batch_equals_one_at_a_time() -> None:
    plants = [
        PlantConfig(duration_s=0.2, seed=s, sensor_noise_std_rad=0.001, effort_limit_n_m=300.0)
        for s in range(3)
    ]
    controllers = [
        ControllerConfig.of(),
        ControllerConfig.of(
            R=(0.506, 0.002, 1.441, 1.692, 0.22, 0.004, 0.099, 9.999, 2.769, 9.272)
        ),
        ControllerConfig.of(controller="pd", mass_scale=1.1),
    ]
    for one, batched in zip(
        [simulate(p, c) for p, c in zip(plants, controllers, strict=True)],
        simulate_batch(plants, controllers),
        strict=True,
    ):
        assert np.array_equal(one.t_ns, batched.t_ns)
        assert np.abs(one.q - batched.q).max() < 1e-9
        assert np.abs(one.command[:-1] - batched.command[:-1]).max() < 1e-6


def test_batch_rejects_mixed_scenarios() -> None:
    with pytest.raises(EngineError, match="control_period_s"):
        simulate_batch(
            [PlantConfig(), PlantConfig(control_period_s=0.002)],
            [ControllerConfig.of(), ControllerConfig.of()],
        )
