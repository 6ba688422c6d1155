"""Box-Behnken designs, quadratic response surfaces, and route 1 of the LQR weight tuning."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_tuner.optim.doe import QuadraticSurface, box_behnken, decode
from exo_tuner.optim.lqr_weights import tune_lqr_weights


def test_box_behnken_structure() -> None:
    d = box_behnken(10, center_points=6)
    assert d.shape == (4 * math.comb(10, 2) + 6, 10)
    assert set(np.unique(d)) == {-1.0, 0.0, 1.0}
    moved = (d != 0).sum(axis=1)
    assert set(moved[:-6]) == {2} and not d[-6:].any()  # pairs, then centre points
    assert not np.any(np.all(np.abs(d) == 1, axis=1))  # no cube corner
    with pytest.raises(ParameterError, match="factors"):
        box_behnken(2)


def test_decode_levels() -> None:
    x = decode(np.array([[-1.0, 0.0, 1.0]]), np.array([5.0, 0.0, 5.0]), np.array([10.0, 2.0, 10.0]))
    assert x.tolist() == [[5.0, 1.0, 10.0]]


def test_quadratic_surface_recovers_a_quadratic_exactly() -> None:
    rng = np.random.default_rng(0)
    x = decode(box_behnken(4, 3), np.zeros(4), np.full(4, 2.0))
    terms = [np.ones(len(x)), *x.T] + [
        x[:, i] * x[:, j] for i, j in itertools.combinations_with_replacement(range(4), 2)
    ]
    coeffs = rng.normal(size=len(terms))
    y = np.column_stack(terms) @ coeffs
    fit = QuadraticSurface.fit(x, y)
    assert fit.r2 == pytest.approx(1.0) and np.allclose(fit.coefficients, coeffs, atol=1e-8)
    assert np.allclose(fit.predict(x), y)
    with pytest.raises(ParameterError, match="runs"):
        QuadraticSurface.fit(x[:5], y[:5])


def test_route_doe_fits_and_resimulates() -> None:
    res = tune_lqr_weights(
        "doe", seed=2, pop_size=8, generations=2, plant_config=PlantConfig(duration_s=0.1)
    )
    assert res.doe is not None and res.doe.runs == 186
    assert all(r2 > 0.9 for r2 in res.doe.r2)
    assert res.resimulated is not None and res.resimulated.shape == res.f.shape
    assert np.all(np.isfinite(res.resimulated))
