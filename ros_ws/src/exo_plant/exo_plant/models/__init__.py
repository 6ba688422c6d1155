"""Dynamics models, looked up by name."""

from __future__ import annotations

from collections.abc import Callable, Mapping

from exo_plant.errors import ParameterError
from exo_plant.models.anthropometry import table4
from exo_plant.models.base import Model
from exo_plant.models.leg7 import Leg7Model
from exo_plant.models.ssp4 import Ssp4Model, Ssp4Params


def _make_ssp4(mass_scale: float) -> Model:
    return Ssp4Model(Ssp4Params().scaled(mass_scale))


def _make_leg7(mass_scale: float) -> Model:
    return Leg7Model(table4().scaled(mass_scale))


_FACTORIES: Mapping[str, Callable[[float], Model]] = {"ssp4": _make_ssp4, "leg7": _make_leg7}

MODEL_NAMES: tuple[str, ...] = tuple(_FACTORIES)


def make_model(name: str, mass_scale: float = 1.0) -> Model:
    """Build the model ``name`` with every segment mass multiplied by ``mass_scale``.

    Raises:
        ParameterError: unknown model name or a non-positive mass scale.
    """
    if name not in _FACTORIES:
        raise ParameterError("model", name, f"must be one of {', '.join(MODEL_NAMES)}")
    if not mass_scale > 0.0:
        raise ParameterError("mass_scale", mass_scale, "must be > 0")
    return _FACTORIES[name](mass_scale)


__all__ = ["MODEL_NAMES", "Leg7Model", "Model", "Ssp4Model", "Ssp4Params", "make_model"]
