"""A design's inputs have bounds, and a design that fails numerically is one line."""

from __future__ import annotations

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws import lqr
from exo_core.errors import DesignError, ParameterError


@pytest.mark.parametrize("scale", [1e300, 0.0, 1e-3, 101.0, float("nan")])
def test_a_mass_scale_outside_two_orders_of_magnitude_is_refused(scale: float) -> None:
    """``mass_scale: 1e300`` reached scipy as infinities (``ValueError`` traceback)."""
    with pytest.raises(ParameterError, match=r"'mass_scale' = .*: must be within \[0.01, 100\]"):
        ControllerConfig.of("lqr", mass_scale=scale)


@pytest.mark.parametrize("value", [1e308, -1e13, float("inf")])
def test_a_weight_past_its_bound_is_refused(value: float) -> None:
    """``Q: [1e308, ...]`` failed in scipy's ``ordqz`` with a traceback."""
    config = ControllerConfig.of("lqr", Q=(value, *[1.0] * 7))
    with pytest.raises(ParameterError, match=r"'Q' = .*entries must be finite, within \+-1e\+12"):
        build_law(config)


@pytest.mark.parametrize("error", [np.linalg.LinAlgError("Schur form failed"), OverflowError("x")])
def test_a_numerical_failure_of_a_design_is_one_line_naming_the_law(
    monkeypatch: pytest.MonkeyPatch, error: Exception
) -> None:
    """What the numerical libraries raise inside a design reaches the user as a ``DesignError``."""

    def failing(*args: object, **kwargs: object) -> None:
        raise error

    monkeypatch.setattr(lqr, "care", failing)
    with pytest.raises(DesignError, match=r"^lqr: the design failed for these parameters \("):
        build_law(ControllerConfig.of("lqr", nodes=3))
