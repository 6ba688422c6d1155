"""Dynamics models, looked up by name."""

from __future__ import annotations

from collections.abc import Callable, Mapping

from exo_core.errors import ParameterError
from exo_plant.models.anthropometry import contini, table4
from exo_plant.models.base import Model
from exo_plant.models.leg7 import Leg7Model
from exo_plant.models.prosthesis3 import Prosthesis3Model, Prosthesis3Params
from exo_plant.models.ssp4 import Ssp4Model, Ssp4Params
from exo_plant.models.walker9 import Walker9Model, Walker9Params


def _make_ssp4(mass_scale: float, subject: tuple[float, float] | None) -> Model:
    if subject is not None:
        raise ParameterError(
            "subject_height_m", subject[0], "ssp4 uses Table I's subject; no height or mass"
        )
    return Ssp4Model(Ssp4Params().scaled(mass_scale))


def _make_leg7(mass_scale: float, subject: tuple[float, float] | None) -> Model:
    segments = table4() if subject is None else contini(*subject)
    return Leg7Model(segments.scaled(mass_scale))


def _make_walker9(mass_scale: float, subject: tuple[float, float] | None) -> Model:
    if subject is not None:
        raise ParameterError(
            "subject_height_m", subject[0], "walker9 uses the YAML's subject; no height or mass"
        )
    return Walker9Model(Walker9Params.from_yaml().scaled(mass_scale))


def _make_prosthesis3(mass_scale: float, subject: tuple[float, float] | None) -> Model:
    if subject is not None:
        raise ParameterError(
            "subject_height_m", subject[0], "prosthesis3 is the test robot of Table I; no subject"
        )
    return Prosthesis3Model(Prosthesis3Params().scaled(mass_scale))


_FACTORIES: Mapping[str, Callable[[float, tuple[float, float] | None], Model]] = {
    "ssp4": _make_ssp4,
    "leg7": _make_leg7,
    "walker9": _make_walker9,
    "prosthesis3": _make_prosthesis3,
}

MODEL_NAMES: tuple[str, ...] = tuple(_FACTORIES)


def make_model(
    name: str,
    mass_scale: float = 1.0,
    subject_height_m: float = 0.0,
    subject_mass_kg: float = 0.0,
) -> Model:
    """Build the model ``name`` with every segment mass multiplied by ``mass_scale``.

    ``subject_height_m`` / ``subject_mass_kg`` (both > 0) give ``leg7`` a subject of one's own via
    Contini's equations; 0 keeps the paper's Table 4 subject.

    Raises:
        ParameterError: unknown model name, a non-positive mass scale, or a bad subject.
    """
    if name not in _FACTORIES:
        raise ParameterError("model", name, f"must be one of {', '.join(MODEL_NAMES)}")
    if not mass_scale > 0.0:
        raise ParameterError("mass_scale", mass_scale, "must be > 0")
    subject = None
    if subject_height_m or subject_mass_kg:
        subject = (subject_height_m, subject_mass_kg)
    return _FACTORIES[name](mass_scale, subject)


__all__ = [
    "MODEL_NAMES",
    "Leg7Model",
    "Model",
    "Prosthesis3Model",
    "Ssp4Model",
    "Ssp4Params",
    "make_model",
]
