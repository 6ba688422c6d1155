"""The project's own models: each one's builder, reference and policy (``exo_plant.registry``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from exo_core.errors import ParameterError
from exo_plant.models.anthropometry import contini, table4
from exo_plant.models.base import Model
from exo_plant.models.leg7 import Leg7Model
from exo_plant.models.prosthesis3 import Prosthesis3Model, Prosthesis3Params
from exo_plant.models.ssp4 import Ssp4Model, Ssp4Params
from exo_plant.models.walker9 import Walker9Model, Walker9Params
from exo_plant.policy import MODEL_POLICIES
from exo_plant.references.base import Reference
from exo_plant.references.leg7 import (
    DEFAULT_AMPLITUDES_DEG,
    DEFAULT_PERIOD_S,
    Leg7Reference,
    paper_load,
)
from exo_plant.references.prosthesis3 import DEFAULT_STRIDE_S, Prosthesis3Reference
from exo_plant.references.ssp4 import Ssp4Reference
from exo_plant.references.walker9 import Walker9Reference
from exo_plant.registry import ModelSpec
from exo_plant.skeleton import (
    leg7_skeleton,
    prosthesis3_skeleton,
    ssp4_skeleton,
    walker9_skeleton,
)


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


def takes_no_shape(amplitudes_deg: Sequence[float], period_s: float, why: str) -> None:
    """Refuse a shape given to a reference that has none, naming the parameter."""
    if amplitudes_deg:
        raise ParameterError(
            "reference_amplitudes_deg", list(amplitudes_deg), f"{why}: it takes no amplitudes"
        )
    if period_s:
        raise ParameterError("reference_period_s", period_s, f"{why}: it takes no period")


def _ssp4_reference(
    model: Model, phases: int, amplitudes_deg: Sequence[float], period_s: float, gait: str
) -> Reference:
    assert isinstance(model, Ssp4Model)
    takes_no_shape(amplitudes_deg, period_s, "ssp4's reference is Winter's gait")
    return Ssp4Reference(model.params, n_phases=phases)


def _walker9_reference(
    model: Model, phases: int, amplitudes_deg: Sequence[float], period_s: float, gait: str
) -> Reference:
    takes_no_shape(amplitudes_deg, period_s, "walker9's reference is the optimal gait")
    return Walker9Reference(n_phases=phases, gait=gait or None)


def _prosthesis3_reference(
    model: Model, phases: int, amplitudes_deg: Sequence[float], period_s: float, gait: str
) -> Reference:
    assert isinstance(model, Prosthesis3Model)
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


def _leg7_reference(
    model: Model, phases: int, amplitudes_deg: Sequence[float], period_s: float, gait: str
) -> Reference:
    if gait == "paper_load":
        for key, value in (
            ("reference_amplitudes_deg", amplitudes_deg),
            ("reference_period_s", period_s),
        ):
            if value:
                raise ParameterError(key, value, "paper_load has its own shape: leave it empty")
        return paper_load(phases)
    try:
        return Leg7Reference(
            amplitudes_deg or DEFAULT_AMPLITUDES_DEG, period_s or DEFAULT_PERIOD_S, phases
        )
    except ParameterError as err:
        name = {"amplitudes_deg": "reference_amplitudes_deg", "period_s": "reference_period_s"}
        raise ParameterError(name.get(err.name, err.name), err.value, err.rule) from None


SSP4 = ModelSpec(_make_ssp4, _ssp4_reference, MODEL_POLICIES["ssp4"], ssp4_skeleton)
LEG7 = ModelSpec(_make_leg7, _leg7_reference, MODEL_POLICIES["leg7"], leg7_skeleton)
WALKER9 = ModelSpec(_make_walker9, _walker9_reference, MODEL_POLICIES["walker9"], walker9_skeleton)
PROSTHESIS3 = ModelSpec(
    _make_prosthesis3,
    _prosthesis3_reference,
    MODEL_POLICIES["prosthesis3"],
    prosthesis3_skeleton,
)

BUILTIN_SPECS: Mapping[str, ModelSpec] = {
    "ssp4": SSP4,
    "leg7": LEG7,
    "walker9": WALKER9,
    "prosthesis3": PROSTHESIS3,
}
"""The project's models by name; ``setup.py`` registers each constant above in the group."""
