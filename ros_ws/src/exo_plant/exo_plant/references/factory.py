"""Build the reference that belongs to a model (its ``ModelSpec``, ``exo_plant.registry``)."""

from __future__ import annotations

from collections.abc import Sequence

from exo_plant.config import check_gait
from exo_plant.models.base import Model
from exo_plant.references.base import Reference
from exo_plant.registry import model_spec


def make_reference(
    model: Model,
    phases: int = 1,
    amplitudes_deg: Sequence[float] = (),
    period_s: float = 0.0,
    gait: str = "",
) -> Reference:
    """The reference trajectory of ``model`` (geometry from the model's parameters).

    ``amplitudes_deg`` / ``period_s`` shape the references that take them (``leg7``); empty / 0
    keep the default; ``gait`` chooses walker9's optimal gait (empty: the default). A reference
    outside the model's joint limits is refused, naming it.
    """
    check_gait(gait, model.name)
    return model_spec(model.name).reference(model, phases, amplitudes_deg, period_s, gait)
