"""Dynamics models, looked up by name."""

from __future__ import annotations

from exo_core.errors import ParameterError
from exo_plant.models.base import Model
from exo_plant.models.leg7 import Leg7Model
from exo_plant.models.prosthesis3 import Prosthesis3Model
from exo_plant.models.ssp4 import Ssp4Model, Ssp4Params
from exo_plant.registry import model_spec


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
    spec = model_spec(name)  # refuses an unknown name, listing the known ones
    if not mass_scale > 0.0:
        raise ParameterError("mass_scale", mass_scale, "must be > 0")
    subject = None
    if subject_height_m or subject_mass_kg:
        subject = (subject_height_m, subject_mass_kg)
    return spec.build(mass_scale, subject)


__all__ = [
    "Leg7Model",
    "Model",
    "Prosthesis3Model",
    "Ssp4Model",
    "Ssp4Params",
    "make_model",
]
