"""Controller configuration: frozen, validated once, then turned into a control law."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from exo_controllers.laws.base import ControlLaw
from exo_controllers.laws.lqr import GainScheduledLqr, weight_matrix
from exo_controllers.laws.pd import PdLaw
from exo_plant.errors import ParameterError
from exo_plant.models import make_model
from exo_plant.references.factory import make_reference

CONTROLLER_NAMES = ("lqr", "pd")


@dataclass(frozen=True)
class ControllerConfig:
    """What a controller node or the headless loop needs to build its law.

    Attributes:
        controller: ``lqr`` or ``pd``.
        model: model name; the controller builds its own copy of it.
        mass_scale: the copy's masses relative to the plant's (model mismatch), > 0.
        phases: single support phases of the reference (must match the plant's).
        Q: LQR state weight, 2n (diagonal) or (2n)^2 (full) entries; empty = identity.
        R: LQR input weight, n, n(n+1)/2 (paper eq. 20 order) or n^2 entries; empty = identity.
        nodes: LQR linearization nodes per phase.
        kp, kd: PD gains per joint, N m/rad and N m s/rad; empty = the model's defaults.
        control_period_s: the expected control period, s: the reference, feedforward and gains
            are tabulated on this grid at start-up (a stamp off the grid is evaluated directly).
    """

    controller: str = "lqr"
    model: str = "ssp4"
    mass_scale: float = 1.0
    phases: int = 1
    Q: tuple[float, ...] = ()
    R: tuple[float, ...] = ()
    nodes: int = 50
    kp: tuple[float, ...] = ()
    kd: tuple[float, ...] = ()
    control_period_s: float = 0.001

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLER_NAMES:
            raise ParameterError(
                "controller", self.controller, f"must be one of {', '.join(CONTROLLER_NAMES)}"
            )

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> ControllerConfig:
        """Build from a mapping, rejecting unknown keys by name."""
        known = {f.name for f in fields(cls)}
        kwargs: dict[str, object] = {}
        for key, value in values.items():
            if key not in known:
                raise ParameterError(
                    key, value, f"unknown controller parameter; known: {', '.join(sorted(known))}"
                )
            if key in ("Q", "R", "kp", "kd"):
                try:
                    kwargs[key] = tuple(float(v) for v in value)  # type: ignore[attr-defined]
                except (TypeError, ValueError):
                    raise ParameterError(key, value, "must be a list of numbers") from None
            elif key in ("mass_scale", "control_period_s"):
                kwargs[key] = float(value)  # type: ignore[arg-type]
            elif key in ("phases", "nodes"):
                kwargs[key] = int(value)  # type: ignore[call-overload]
            else:
                kwargs[key] = str(value)
        return cls(**kwargs)  # type: ignore[arg-type]


# Default PD gains per model: N m/rad and N m s/rad, of the order of the LQR's (Q = I, R = I)
# diagonal position and velocity gains, so that the two controllers are comparable.
PD_DEFAULTS: Mapping[str, tuple[tuple[float, ...], tuple[float, ...]]] = {
    "ssp4": ((1500.0, 300.0, 100.0, 20.0), (300.0, 40.0, 10.0, 2.0)),
}


def build_law(config: ControllerConfig) -> ControlLaw:
    """The control law of ``config`` on the controller's own model copy."""
    model = make_model(config.model, config.mass_scale)
    reference = make_reference(model, config.phases)
    n = model.nq
    if config.controller == "lqr":
        q_w = weight_matrix("Q", config.Q, 2 * n) if config.Q else np.eye(2 * n)
        r_w = weight_matrix("R", config.R, n) if config.R else np.eye(n)
        return GainScheduledLqr(model, reference, q_w, r_w, config.nodes, config.control_period_s)
    kp_default, kd_default = PD_DEFAULTS[config.model]
    return PdLaw(
        model, reference, config.kp or kp_default, config.kd or kd_default, config.control_period_s
    )
