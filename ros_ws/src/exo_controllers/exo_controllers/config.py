"""Controller configuration: what every law shares, with the law's own settings, then the law.

``ControllerConfig`` holds the fields every controller has (the model copy, the reference and
its grid) and ``settings``, an instance of its law's own parameter type
(``exo_controllers.settings``; another package's law brings its own, ``registry.LawSpec``). A
controller node declares the shared fields and its law's, nothing else.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from exo_controllers.laws.base import ControlLaw
from exo_controllers.registry import BUILTIN_LAWS, law_spec
from exo_core.config import (
    MAX_PHASES,
    bounded,
    check_ranges,
    config_from_mapping,
    convert_value,
    unknown_key,
)
from exo_core.errors import DesignError, ExoError, ParameterError
from exo_plant.config import PlantConfig, check_gait
from exo_plant.models import Model, make_model
from exo_plant.references.base import Reference
from exo_plant.references.factory import make_reference

MASS_SCALE_RANGE = (0.01, 100.0)
"""A model copy's mass scale: a mismatch study varies it by tens of percent; outside two
orders of magnitude the copy's mass matrix is near singular and its design meaningless."""

CONTROLLER_NAMES = BUILTIN_LAWS  # the project's own; law_names() adds the installed others


@dataclass(frozen=True)
class ControllerConfig:
    """What a controller node or the headless loop needs to build its law.

    Attributes:
        controller: a law's name (``exo_controllers.registry.law_names``).
        model: model name; the controller builds its own copy of it.
        mass_scale: the copy's masses relative to the plant's (model mismatch), within
            [0.01, 100].
        phases: single support phases of the reference (must match the plant's).
        reference_amplitudes_deg, reference_period_s: the reference's shape where the model's
            reference takes one (``leg7``); empty / 0 = the model's default. Must match the
            plant's.
        subject_height_m, subject_mass_kg: the subject of the controller's leg7 copy (Contini);
            0 = Table 4. Follows the plant's unless set.
        control_period_s: the expected control period, s: the reference, feedforward and gains
            are tabulated on this grid at start-up (a stamp off the grid is evaluated directly).
        gait: ``walker9``'s reference gait (``project``, ``original``; empty: the default).
            Must match the plant's.
        settings: the law's own parameters, an instance of its type
            (``law_spec(controller).settings``); None: that type's defaults.
    """

    controller: str = "lqr"
    model: str = "ssp4"
    mass_scale: float = bounded(1.0, low=MASS_SCALE_RANGE[0], high=MASS_SCALE_RANGE[1])
    phases: int = bounded(1, low=1, high=MAX_PHASES)
    reference_amplitudes_deg: tuple[float, ...] = ()
    reference_period_s: float = bounded(0.0, low=0.0)
    subject_height_m: float = bounded(0.0, low=0.0)
    subject_mass_kg: float = bounded(0.0, low=0.0)
    control_period_s: float = bounded(PlantConfig().control_period_s, low=0.0)  # the plant's
    gait: str = ""
    settings: Any = None

    def __post_init__(self) -> None:
        kind = law_spec(self.controller).settings  # refuses an unknown law by name
        if self.settings is None:
            object.__setattr__(self, "settings", kind())
        elif type(self.settings) is not kind:
            raise ParameterError(
                "settings",
                type(self.settings).__name__,
                f"{self.controller} takes {kind.__name__}",
            )
        check_gait(self.gait, self.model)

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> ControllerConfig:
        """Build from flat keys (YAML, ROS parameters): the shared ones and the law's own.

        The law is ``values["controller"]`` (default ``lqr``); a key that is neither shared nor
        the law's is refused, naming the keys this law takes.
        """
        name = str(values.get("controller", cls.controller))
        kind = law_spec(name).settings
        shared = shared_keys()
        own = {k: v for k, v in values.items() if k not in shared and k != "controller"}
        known = {f.name for f in fields(kind)}
        for key, value in own.items():
            if key not in known:
                raise unknown_key(key, value, controller_keys(name), f"{name} parameter")
        settings: object = config_from_mapping(kind, own, name)
        defaults = cls()  # the shared fields' types, by the rules of config_from_mapping
        given = {
            k: convert_value(k, v, type(getattr(defaults, k)))
            for k, v in values.items()
            if k in shared
        }
        config = cls(controller=name, settings=settings, **given)  # type: ignore[arg-type]
        check_ranges(config)
        return config

    @classmethod
    def of(cls, controller: str = "lqr", **values: object) -> ControllerConfig:
        """``from_mapping`` of keyword arguments: ``ControllerConfig.of("pd", kp=(...), ...)``."""
        return cls.from_mapping({"controller": controller, **values})

    def with_settings(self, **values: object) -> ControllerConfig:
        """A copy with some of the law's own settings changed (validated)."""
        return replace(self, settings=replace(self.settings, **values))


def shared_keys() -> tuple[str, ...]:
    """The parameters every controller takes (besides its law's own and ``controller``)."""
    return tuple(
        f.name for f in fields(ControllerConfig) if f.name not in ("controller", "settings")
    )


def controller_keys(name: str) -> tuple[str, ...]:
    """Every parameter of the law ``name``'s configuration: the shared ones, then its own."""
    return (*shared_keys(), *law_spec(name).keys())


@dataclass(frozen=True)
class ControllerNodeOptions:
    """A controller node's own parameters, beside its ``ControllerConfig``.

    Attributes:
        duration_s: the run's simulated time, s (shared with the plant, 0: the whole
            reference); with the model's policy it sizes a repeated reference (walker9).
        autostart: configure (design the law) and activate at start-up; false: the node
            stays unconfigured until a lifecycle transition (``ros2 lifecycle set /NAME
            configure``, then ``activate``) or a lifecycle manager asks.
        wait_for_subscribers: ``/joint_commands`` subscriptions its publisher must have
            matched before the first answer goes out (the plant; and the recorder, when one
            records: ``exo run`` and the launch file set 2 then). The first answers wait for
            them, in order (``exo_core.ros.held``): discovery is asymmetric, and a recorder in
            another process lost the first commands without it.
    """

    duration_s: float = bounded(0.0, low=0.0)
    autostart: bool = True
    wait_for_subscribers: int = bounded(1, low=0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration_s) and self.duration_s >= 0.0):
            raise ParameterError(
                "duration_s", self.duration_s, "must be finite and >= 0 (0: the whole reference)"
            )
        if self.wait_for_subscribers < 0:
            raise ParameterError("wait_for_subscribers", self.wait_for_subscribers, "must be >= 0")

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> ControllerNodeOptions:
        """Build from a mapping, rejecting unknown keys by name."""
        return config_from_mapping(cls, values, "controller node")


def model_and_reference(config: ControllerConfig) -> tuple[Model, Reference]:
    """The controller's own model copy (its mass scale, its subject) and the reference on it.

    What every law of ``config`` tracks; a law of another package builds on it too.
    """
    model = make_model(
        config.model, config.mass_scale, config.subject_height_m, config.subject_mass_kg
    )
    reference = make_reference(
        model,
        config.phases,
        config.reference_amplitudes_deg,
        config.reference_period_s,
        config.gait,
    )
    return model, reference


def build_law(config: ControllerConfig) -> ControlLaw:
    """The control law of ``config`` on the controller's own model copy.

    Built by its law's builder (``exo_controllers.registry``; the project's own are in
    ``exo_controllers.builtin``).

    Raises:
        DesignError: The design failed numerically for these parameters (weights far apart,
            an extreme model copy): the numerical libraries' own errors (``ValueError``,
            ``LinAlgError``, ``ArithmeticError``) become one line naming the law.
    """
    try:
        return law_spec(config.controller).build(config)
    except ExoError:
        raise
    except (ValueError, ArithmeticError) as err:  # numpy's LinAlgError is a ValueError
        raise DesignError(
            f"{config.controller}: the design failed for these parameters "
            f"({type(err).__name__}: {err})"
        ) from None
