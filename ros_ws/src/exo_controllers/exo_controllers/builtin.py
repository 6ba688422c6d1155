"""The project's own laws: each one's settings type and builder (``exo_controllers.registry``).

A builder makes its law on the controller's own model copy and reference
(``exo_controllers.config.model_and_reference``) from the configuration's ``settings``; empty
per-joint settings take the model's defaults (``exo_controllers.settings``).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping

import numpy as np

from exo_controllers.config import ControllerConfig, model_and_reference
from exo_controllers.laws.base import ControlLaw
from exo_controllers.laws.ctc import ComputedTorqueLaw
from exo_controllers.laws.fl_lqr import FeedbackLinearizedLqr
from exo_controllers.laws.impedance import ImpedanceLaw
from exo_controllers.laws.lqr import GainScheduledLqr, weight_matrix
from exo_controllers.laws.pd import PdLaw
from exo_controllers.laws.periodic_lqr import PeriodicLqr, PeriodicLqrDesign, pd_gains
from exo_controllers.laws.pid import PidLaw
from exo_controllers.laws.smc import SlidingModeLaw
from exo_controllers.registry import LawSpec
from exo_controllers.settings import (
    CTC_DEFAULTS,
    FL_LQR_DEFAULTS,
    PD_DEFAULTS,
    PID_DEFAULTS,
    PID_LEG7_PAPER_LOAD,
    SMC_DEFAULTS,
    CtcSettings,
    FlLqrSettings,
    ImpedanceSettings,
    LqrSettings,
    PdSettings,
    PeriodicLqrSettings,
    PidSettings,
    SmcSettings,
)
from exo_core.errors import ParameterError
from exo_plant.models import Model, make_model
from exo_plant.models.base import actuated_indices
from exo_plant.models.prosthesis3 import Prosthesis3Model
from exo_plant.references.base import Reference
from exo_plant.references.factory import make_reference


def _given_or_default(
    config: ControllerConfig, name: str, table: Mapping[str, tuple[tuple[float, ...], ...]]
) -> tuple[float, ...]:
    """The settings' value of ``name``, or when empty the model's default from ``table``."""
    value: tuple[float, ...] = getattr(config.settings, name)
    if value:
        return value
    if config.model not in table:
        raise ParameterError(
            name,
            value,
            f"is empty and model {config.model!r} has no default for {config.controller}; "
            "set it explicitly",
        )
    return tuple(getattr(table[config.model], name))


def _fully_actuated(config: ControllerConfig) -> tuple[Model, Reference]:
    """The model copy and reference, refusing a free-base model (it takes pd or periodic_lqr)."""
    model, reference = model_and_reference(config)
    _not_prosthesis(config, model)
    if len(actuated_indices(model)) != model.nq:
        raise ParameterError(
            "controller",
            config.controller,
            f"needs a fully actuated model; {model.name} (free base) takes pd or periodic_lqr",
        )
    return model, reference


def _not_prosthesis(config: ControllerConfig, model: Model) -> None:
    if isinstance(model, Prosthesis3Model):
        raise ParameterError(
            "controller", config.controller, "prosthesis3 takes the impedance controller"
        )


@functools.cache
def _design(
    model_name: str,
    mass_scale: float,
    height: float,
    mass: float,
    amplitudes: tuple[float, ...],
    ref_period: float,
    ratio: float,
    nodes: int,
    gait: str,
) -> PeriodicLqrDesign:
    model = make_model(model_name, mass_scale, height, mass)
    reference = make_reference(model, 1, amplitudes, ref_period, gait)
    return PeriodicLqr(model, reference, ratio, nodes).design


def periodic_design(config: ControllerConfig) -> PeriodicLqrDesign:
    """The periodic LQR design at the settings' ``qr_ratio`` and ``cycle_nodes``, made once.

    About one cycle of the model's default reference on the controller's model copy; the
    ``periodic_lqr`` law and the ``pd`` law's counterpart gains (``PdSettings.qr_ratio`` > 0)
    use it.
    """
    s: PdSettings | PeriodicLqrSettings = config.settings
    return _design(
        config.model,
        config.mass_scale,
        config.subject_height_m,
        config.subject_mass_kg,
        config.reference_amplitudes_deg,
        config.reference_period_s,
        s.qr_ratio,
        s.cycle_nodes,
        config.gait,
    )


def build_lqr(config: ControllerConfig) -> ControlLaw:
    """``lqr``: Q and R given or identity."""
    s: LqrSettings = config.settings
    model, reference = _fully_actuated(config)
    n = model.nq
    q_w = weight_matrix("Q", s.Q, 2 * n) if s.Q else np.eye(2 * n)
    r_w = weight_matrix("R", s.R, n) if s.R else np.eye(n)
    return GainScheduledLqr(model, reference, q_w, r_w, s.nodes, config.control_period_s)


def build_fl_lqr(config: ControllerConfig) -> ControlLaw:
    """``fl_lqr``: Q and R given or the model's defaults."""
    model, reference = _fully_actuated(config)
    n = model.nq
    q_w = weight_matrix("Q", _given_or_default(config, "Q", FL_LQR_DEFAULTS), 2 * n)
    r_w = weight_matrix("R", _given_or_default(config, "R", FL_LQR_DEFAULTS), n)
    return FeedbackLinearizedLqr(model, reference, q_w, r_w, config.control_period_s)


def build_pd(config: ControllerConfig) -> ControlLaw:
    """``pd``: the gains given, the periodic LQR's counterpart (``qr_ratio``), or the defaults."""
    s: PdSettings = config.settings
    model, reference = model_and_reference(config)
    _not_prosthesis(config, model)
    period = config.control_period_s
    if s.qr_ratio > 0.0 and not (s.kp or s.kd):
        d = periodic_design(config)
        lqr_kp, lqr_kd = pd_gains(d.gains, actuated_indices(model), model.nq)
        return PdLaw(model, reference, tuple(lqr_kp), tuple(lqr_kd), period)
    kp, kd = (_given_or_default(config, k, PD_DEFAULTS) for k in ("kp", "kd"))
    return PdLaw(model, reference, kp, kd, period)


def build_pid(config: ControllerConfig) -> ControlLaw:
    """``pid``: gains given or the model's defaults (leg7's ``paper_load``: its own)."""
    s: PidSettings = config.settings
    model, reference = _fully_actuated(config)
    table = PID_DEFAULTS
    if config.model == "leg7" and config.gait == "paper_load":  # the rule on that movement
        table = {"leg7": PID_LEG7_PAPER_LOAD}
    kp, ki, kd = (_given_or_default(config, k, table) for k in ("kp", "ki", "kd"))
    return PidLaw(
        model, reference, kp, ki, kd, s.integral_limit, s.feedforward, config.control_period_s
    )


def build_ctc(config: ControllerConfig) -> ControlLaw:
    """``ctc``: acceleration gains given or the model's defaults."""
    model, reference = _fully_actuated(config)
    kp, kd = (_given_or_default(config, k, CTC_DEFAULTS) for k in ("kp", "kd"))
    return ComputedTorqueLaw(model, reference, kp, kd, config.control_period_s)


def build_smc(config: ControllerConfig) -> ControlLaw:
    """``smc``: surface, switching gain and boundary layer given or the model's defaults."""
    model, reference = _fully_actuated(config)
    lam, k_smc, phi = (
        _given_or_default(config, k, SMC_DEFAULTS) for k in ("lam", "k_smc", "boundary_layer")
    )
    return SlidingModeLaw(model, reference, lam, k_smc, phi, config.control_period_s)


def build_impedance(config: ControllerConfig) -> ControlLaw:
    """``impedance``: prosthesis3's knee impedance, the preset under what is set."""
    s: ImpedanceSettings = config.settings
    model, reference = model_and_reference(config)
    if not isinstance(model, Prosthesis3Model):
        raise ParameterError(
            "controller",
            config.controller,
            "impedance control is for prosthesis3, and prosthesis3 takes only impedance control",
        )
    return ImpedanceLaw(model, reference, s.params(), config.control_period_s)


def build_periodic_lqr(config: ControllerConfig) -> ControlLaw:
    """``periodic_lqr``: the periodic design at the settings' Q/R ratio."""
    model, reference = model_and_reference(config)
    _not_prosthesis(config, model)
    d = periodic_design(config)
    return PeriodicLqr(
        model, reference, control_period_s=config.control_period_s, periodic_design=d
    )


LQR = LawSpec(LqrSettings, build_lqr)
PD = LawSpec(PdSettings, build_pd)
FL_LQR = LawSpec(FlLqrSettings, build_fl_lqr)
PID = LawSpec(PidSettings, build_pid)
CTC = LawSpec(CtcSettings, build_ctc)
SMC = LawSpec(SmcSettings, build_smc)
IMPEDANCE = LawSpec(ImpedanceSettings, build_impedance)
PERIODIC_LQR = LawSpec(PeriodicLqrSettings, build_periodic_lqr)

BUILTIN_SPECS: Mapping[str, LawSpec] = {
    "lqr": LQR,
    "pd": PD,
    "fl_lqr": FL_LQR,
    "pid": PID,
    "ctc": CTC,
    "smc": SMC,
    "impedance": IMPEDANCE,
    "periodic_lqr": PERIODIC_LQR,
}
"""The project's laws by name, in ``BUILTIN_LAWS`` order; ``setup.py`` registers each constant
above in the entry-point group, as another package would."""
