"""Build the reference that belongs to a model."""

from __future__ import annotations

from collections.abc import Sequence

from exo_core.errors import ParameterError
from exo_plant.models.base import Model
from exo_plant.models.leg7 import Leg7Model
from exo_plant.models.prosthesis3 import Prosthesis3Model
from exo_plant.models.ssp4 import Ssp4Model
from exo_plant.models.walker9 import Walker9Model
from exo_plant.references.base import Reference
from exo_plant.references.leg7 import DEFAULT_AMPLITUDES_DEG, DEFAULT_PERIOD_S, Leg7Reference
from exo_plant.references.prosthesis3 import DEFAULT_STRIDE_S, Prosthesis3Reference
from exo_plant.references.ssp4 import Ssp4Reference
from exo_plant.references.walker9 import Walker9Reference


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
    if gait and not isinstance(model, Walker9Model):
        raise ParameterError("gait", gait, "only walker9's reference has a choice of gait")
    if isinstance(model, Ssp4Model):
        _takes_no_shape(amplitudes_deg, period_s, "ssp4's reference is Winter's gait")
        return Ssp4Reference(model.params, n_phases=phases)
    if isinstance(model, Walker9Model):
        _takes_no_shape(amplitudes_deg, period_s, "walker9's reference is the optimal gait")
        return Walker9Reference(n_phases=phases, gait=gait or None)
    if isinstance(model, Prosthesis3Model):
        if amplitudes_deg:
            raise ParameterError(
                "reference_amplitudes_deg",
                list(amplitudes_deg),
                "prosthesis3's reference is Winter's gait: it takes no amplitudes",
            )
        try:
            p = model.params
            return Prosthesis3Reference(
                p.l2_m,
                p.l3_m,
                period_s or DEFAULT_STRIDE_S,
                phases,
                hip_height_m=p.treadmill.standoff_m + model.static_foot_depth_m(),
                standoff_m=p.treadmill.standoff_m,
                depth_per_bw_m=model.static_foot_depth_m(),
                hip_mode="grf",
            )
        except ParameterError as err:
            name = {"stride_s": "reference_period_s"}
            raise ParameterError(name.get(err.name, err.name), err.value, err.rule) from None
    if isinstance(model, Leg7Model):
        try:
            return Leg7Reference(
                amplitudes_deg or DEFAULT_AMPLITUDES_DEG, period_s or DEFAULT_PERIOD_S, phases
            )
        except ParameterError as err:
            name = {"amplitudes_deg": "reference_amplitudes_deg", "period_s": "reference_period_s"}
            raise ParameterError(name.get(err.name, err.name), err.value, err.rule) from None
    raise ParameterError("model", model.name, "has no reference trajectory")


def _takes_no_shape(amplitudes_deg: Sequence[float], period_s: float, why: str) -> None:
    """Refuse a shape given to a reference that has none, naming the parameter."""
    if amplitudes_deg:
        raise ParameterError(
            "reference_amplitudes_deg", list(amplitudes_deg), f"{why}: it takes no amplitudes"
        )
    if period_s:
        raise ParameterError("reference_period_s", period_s, f"{why}: it takes no period")
