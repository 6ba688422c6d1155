"""Build the reference that belongs to a model."""

from __future__ import annotations

from exo_plant.errors import ParameterError
from exo_plant.models.base import Model
from exo_plant.models.leg7 import Leg7Model
from exo_plant.models.ssp4 import Ssp4Model
from exo_plant.references.base import Reference
from exo_plant.references.leg7 import Leg7Reference
from exo_plant.references.ssp4 import Ssp4Reference


def make_reference(model: Model, phases: int = 1) -> Reference:
    """The default reference trajectory of ``model`` (geometry from the model's parameters)."""
    if isinstance(model, Ssp4Model):
        return Ssp4Reference(model.params, n_phases=phases)
    if isinstance(model, Leg7Model):
        return Leg7Reference(n_phases=phases)
    raise ParameterError("model", model.name, "has no reference trajectory")
