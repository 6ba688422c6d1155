"""Controller configuration: frozen, validated once, then turned into a control law."""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from exo_controllers.laws.base import ControlLaw, joint_gains
from exo_controllers.laws.ctc import ComputedTorqueLaw
from exo_controllers.laws.fl_lqr import PAPER_Q_DIAG, FeedbackLinearizedLqr
from exo_controllers.laws.impedance import ImpedanceLaw, ImpedanceParams
from exo_controllers.laws.lqr import GainScheduledLqr, weight_matrix
from exo_controllers.laws.pd import PdLaw
from exo_controllers.laws.periodic_lqr import PeriodicLqr, PeriodicLqrDesign, pd_gains
from exo_controllers.laws.pid import PidLaw
from exo_controllers.laws.smc import SlidingModeLaw
from exo_controllers.registry import BUILTIN_LAWS, law_builder, law_names
from exo_core.config import bounded, config_from_mapping
from exo_core.errors import ParameterError
from exo_plant.models import Model, make_model
from exo_plant.models.base import actuated_indices
from exo_plant.models.prosthesis3 import Prosthesis3Model
from exo_plant.references.base import Reference
from exo_plant.references.factory import make_reference
from exo_plant.scenario import PlantConfig, check_gait

CONTROLLER_NAMES = BUILTIN_LAWS  # the project's own; law_names() adds the installed others


@dataclass(frozen=True)
class ControllerConfig:
    """What a controller node or the headless loop needs to build its law.

    Per-joint lists left empty take the model's defaults for the controller (the ``*_DEFAULTS``
    mappings below).

    Attributes:
        controller: a law's name (``exo_controllers.registry.law_names``).
        model: model name; the controller builds its own copy of it.
        mass_scale: the copy's masses relative to the plant's (model mismatch), > 0.
        phases: single support phases of the reference (must match the plant's).
        reference_amplitudes_deg, reference_period_s: the reference's shape where the model's
            reference takes one (``leg7``); empty / 0 = the model's default. Must match the
            plant's.
        subject_height_m, subject_mass_kg: the subject of the controller's leg7 copy (Contini);
            0 = Table 4. Follows the plant's unless set.
        Q: state weight, 2n (diagonal) or (2n)^2 (full) entries. ``lqr``: on ``x - x0``, empty =
            identity; ``fl_lqr``: on ``[e, e_dot]``, empty = ``FL_LQR_DEFAULTS``.
        R: input weight, n, n(n+1)/2 (Gupta eq. 20 order) or n^2 entries. ``lqr``: on the
            torque, empty = identity; ``fl_lqr``: on the outer-loop acceleration, empty =
            ``FL_LQR_DEFAULTS``.
        nodes: LQR linearization nodes per phase.
        kp, kd: position and velocity gains per joint, >= 0. ``pd``, ``pid``: N m/rad and
            N m s/rad; ``ctc``: acceleration gains, 1/s^2 and 1/s (``M(q)`` scales them).
        control_period_s: the expected control period, s: the reference, feedforward and gains
            are tabulated on this grid at start-up (a stamp off the grid is evaluated directly).
        ki: ``pid`` integral gains per joint, N m/(rad s), >= 0.
        integral_limit: ``pid`` anti-windup clamp on each joint's integral of the error, rad s;
            > 0, inf = no clamp.
        feedforward: ``pid`` adds the reference's inverse-dynamics torque (default off, as the
            paper's linear PID).
        lam: ``smc`` sliding-surface slopes Lambda per joint, 1/s, > 0.
        k_smc: ``smc`` switching gains K per joint, N m, >= 0.
        boundary_layer: ``smc`` boundary-layer widths phi per joint, rad/s, > 0.
        impedance_preset: ``impedance``: ``high`` (Table V P1), ``low`` (a compliant knee),
            or ``p1`` .. ``p7`` (Table V); the parameters below left empty / 0 take the
            preset's values.
        inertia, damping, stiffness: ``impedance`` target I (kg m^2), b (N m s), k (N m) of the
            knee: one value, or >= 3 knots of a periodic cubic spline over the stride; > 0.
        lam_ic, k_ic: ``impedance`` knee gains Lambda_IC (1/s) and K_IC (N m s), > 0.
        lam_mc, k_mc: ``impedance`` hip and thigh gains (Table II when empty).
        compensator_a: ``impedance`` compensator pole A, 1/s, < 0 (Table II: -20).
        grf_cutoff_hz: ``impedance``: first-order low-pass of the measured belt force, Hz; 0 =
            none (the paper's simulation; its experiment filtered its signals at 10-30 Hz).
        qr_ratio: Nataraj's ``phi = Q/R`` (eqs 9-10), > 0. ``periodic_lqr``: 0 = 1.0.
            ``pd``: when > 0 and ``kp``, ``kd`` are empty, the gains are the paper's PD
            counterpart of the periodic LQR at this ratio (the largest absolute position and
            velocity gain of each joint over the cycle).
        cycle_nodes: ``periodic_lqr`` (and the PD built from it): nodes per cycle, >= 2.
        gait: ``walker9``'s reference gait (``project``, ``original``; empty: the default).
            Must match the plant's.
    """

    controller: str = "lqr"
    model: str = "ssp4"
    mass_scale: float = bounded(1.0, low=0.0)
    phases: int = bounded(1, low=1)
    reference_amplitudes_deg: tuple[float, ...] = ()
    reference_period_s: float = bounded(0.0, low=0.0)
    subject_height_m: float = bounded(0.0, low=0.0)
    subject_mass_kg: float = bounded(0.0, low=0.0)
    Q: tuple[float, ...] = ()
    R: tuple[float, ...] = ()
    nodes: int = bounded(50, low=2)
    kp: tuple[float, ...] = ()
    kd: tuple[float, ...] = ()
    control_period_s: float = bounded(PlantConfig().control_period_s, low=0.0)  # the plant's
    ki: tuple[float, ...] = ()
    integral_limit: float = bounded(math.inf, low=0.0)
    feedforward: bool = False
    lam: tuple[float, ...] = ()
    k_smc: tuple[float, ...] = ()
    boundary_layer: tuple[float, ...] = ()
    impedance_preset: str = "high"
    inertia: tuple[float, ...] = ()
    damping: tuple[float, ...] = ()
    stiffness: tuple[float, ...] = ()
    lam_ic: float = bounded(0.0, low=0.0)
    k_ic: float = bounded(0.0, low=0.0)
    lam_mc: tuple[float, ...] = ()
    k_mc: tuple[float, ...] = ()
    compensator_a: float = bounded(-20.0, high=0.0)
    grf_cutoff_hz: float = bounded(0.0, low=0.0)
    qr_ratio: float = bounded(0.0, low=0.0)
    cycle_nodes: int = bounded(100, low=2)
    gait: str = ""

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLER_NAMES and self.controller not in law_names():
            raise ParameterError(
                "controller", self.controller, f"must be one of {', '.join(law_names())}"
            )
        if not self.integral_limit > 0.0:  # NaN fails too
            raise ParameterError(
                "integral_limit", self.integral_limit, "must be > 0 (inf: no clamp)"
            )
        if not isinstance(self.feedforward, bool):
            raise ParameterError("feedforward", self.feedforward, "must be true or false")
        # Signs here; lengths once the model is known (the laws use the same check).
        for name in ("ki", "k_smc"):
            joint_gains(name, getattr(self, name), None)
        for name in ("lam", "boundary_layer"):
            joint_gains(name, getattr(self, name), None, positive=True)
        if self.impedance_preset not in IMPEDANCE_PRESETS:
            raise ParameterError(
                "impedance_preset",
                self.impedance_preset,
                f"must be one of {', '.join(IMPEDANCE_PRESETS)}",
            )
        if not (math.isfinite(self.qr_ratio) and self.qr_ratio >= 0.0):
            raise ParameterError("qr_ratio", self.qr_ratio, "must be finite and > 0 (0: default)")
        if self.cycle_nodes < 2:
            raise ParameterError("cycle_nodes", self.cycle_nodes, "must be >= 2")
        check_gait(self.gait, self.model)

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> ControllerConfig:
        """Build from a mapping (YAML, ROS parameters), rejecting unknown keys by name."""
        return config_from_mapping(cls, values, "controller")


@dataclass(frozen=True)
class ControllerNodeOptions:
    """A controller node's own parameters, beside its ``ControllerConfig``.

    Attributes:
        duration_s: the run's simulated time, s (shared with the plant, 0: the whole
            reference); with the model's policy it sizes a repeated reference (walker9).
    """

    duration_s: float = bounded(0.0, low=0.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration_s) and self.duration_s >= 0.0):
            raise ParameterError("duration_s", self.duration_s, "must be >= 0 (0: whole reference)")

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> ControllerNodeOptions:
        """Build from a mapping, rejecting unknown keys by name."""
        return config_from_mapping(cls, values, "controller node")


class PdGains(NamedTuple):
    """``pd`` gains per joint."""

    kp: tuple[float, ...]  # N m/rad
    kd: tuple[float, ...]  # N m s/rad


class CtcGains(NamedTuple):
    """``ctc`` acceleration gains per joint."""

    kp: tuple[float, ...]  # 1/s^2
    kd: tuple[float, ...]  # 1/s


class LqrWeights(NamedTuple):
    """``fl_lqr`` weights as flat diagonals (``weight_matrix`` layout)."""

    Q: tuple[float, ...]  # on [e, e_dot]
    R: tuple[float, ...]  # on the outer-loop acceleration


class PidGains(NamedTuple):
    """``pid`` gains per joint."""

    kp: tuple[float, ...]  # N m/rad
    ki: tuple[float, ...]  # N m/(rad s)
    kd: tuple[float, ...]  # N m s/rad


class SmcGains(NamedTuple):
    """``smc`` parameters per joint."""

    lam: tuple[float, ...]  # 1/s
    k_smc: tuple[float, ...]  # N m
    boundary_layer: tuple[float, ...]  # rad/s


# Default gains per model; the field names are the ControllerConfig fields they fill in. The
# torque-unit gains (pd, pid, smc) were sized from each model's reference (frictionless inverse
# dynamics along it): peak |u0| = (360, 17.8, 23.3, 4.7) N m for ssp4 and (7.0, 16.3, 3.0, 3.5,
# 0.34, 1.24, 0.06) N m for leg7, and the smallest diagonal inertia M_ii along it,
# (51.6, 1.48, 0.39, 0.0075) and (1.11, 1.92, 0.035, 0.43, 0.027, 0.018, 0.0022) kg m^2. The
# leg7 values are first estimates, to be tuned.

# PID (no feedforward): kp reaches the peak |u0| at 0.02 rad of error, kd = 2 sqrt(kp M_ii)
# (damping ratio 1 on the joint alone), ki = kp wn / 5 with wn = sqrt(kp / M_ii) (the integral
# five times slower than the PD corner). The 1 kHz hold allows it: kd dt / M_ii <= 0.4.
_PID_LEG7 = PidGains(
    (350.0, 820.0, 150.0, 180.0, 17.0, 62.0, 3.1),
    (1300.0, 3400.0, 1900.0, 710.0, 85.0, 730.0, 23.0),
    (40.0, 79.0, 4.5, 17.0, 1.3, 2.1, 0.17),
)
PID_DEFAULTS: Mapping[str, PidGains] = MappingProxyType(
    {
        "ssp4": PidGains(
            (18000.0, 890.0, 1200.0, 230.0),
            (67000.0, 4400.0, 13000.0, 8300.0),
            (1900.0, 72.0, 43.0, 2.7),
        ),
        "leg7": _PID_LEG7,
    }
)

# PD (with feedforward). ssp4: of the order of the LQR's (Q = I, R = I) diagonal position and
# velocity gains, so that the two controllers are comparable. leg7: the PID's kp and kd.
PD_DEFAULTS: Mapping[str, PdGains] = MappingProxyType(
    {
        "ssp4": PdGains((1500.0, 300.0, 100.0, 20.0), (300.0, 40.0, 10.0, 2.0)),
        "leg7": PdGains(_PID_LEG7.kp, _PID_LEG7.kd),
        # walker9 (six joints: r hip, knee, ankle, l hip, knee, ankle), N m/rad and N m s/rad:
        # first estimates around the optimal gait's feedforward, until the paper's rule (the
        # largest periodic-LQR gains per joint) can be applied.
        "walker9": PdGains((300.0, 200.0, 100.0, 300.0, 200.0, 100.0), (30.0, 20.0, 5.0) * 2),
    }
)

# CTC: each joint's exact-model error is critically damped, kp = wn^2, kd = 2 wn (acceleration
# gains need no inertia). ssp4: wn = 20 rad/s, fast against the 0.39 s phase, and the noise
# reaching the 51.6 kg m^2 stance leg stays ~10 N m. leg7: wn = 30 rad/s, because the plant's
# friction (eqs 44-46), absent from the model copy, leaves an error ~ friction / (M_ii kp).
# Both are slow against the 1 kHz hold (kd dt <= 0.06).
CTC_DEFAULTS: Mapping[str, CtcGains] = MappingProxyType(
    {
        "ssp4": CtcGains((400.0,) * 4, (40.0,) * 4),
        "leg7": CtcGains((900.0,) * 7, (60.0,) * 7),
    }
)

# FL-LQR: eq. 77's Q (1000 on each e, 10 on each e_dot; leg7 exactly as printed, PAPER_Q_DIAG)
# with a larger R than eq. 77's 0.25e-5, whose fast pole at -2000 rad/s the 1 ms hold cannot
# follow (kd dt = 2.01: the sampled loop diverges, laws.fl_lqr). leg7: R = 1e-3, kp = 1000,
# kd = 109.5, poles -10 and -99.5 rad/s. ssp4: R = 1e-2, kp = 316, kd = 40.4, poles -10.6 and
# -29.8 rad/s, near the CTC's, since 1e-3 saturates the 500 N m limit on the heavy stance leg
# from a 0.01 rad offset. The slow pole, about -sqrt(q_pos / q_vel) = -10 rad/s, is the paper's.
FL_LQR_DEFAULTS: Mapping[str, LqrWeights] = MappingProxyType(
    {
        "ssp4": LqrWeights((1000.0,) * 4 + (10.0,) * 4, (1e-2,) * 4),
        "leg7": LqrWeights(PAPER_Q_DIAG, (1e-3,) * 7),
    }
)

# SMC: Lambda = 20 1/s; K = 0.25 peak |u0| (a 25 % torque error: mass mismatch), plus, for leg7,
# 0.1 N m s/rad times the peak reference speed (the plant's viscous friction); the boundary
# layer phi = K / (50 M_ii), so that inside it s decays at 50 1/s and e at 20 1/s (poles -50 and
# -20 on the exact model) and K s / phi dt / M_ii stays <= 0.05.
SMC_DEFAULTS: Mapping[str, SmcGains] = MappingProxyType(
    {
        "ssp4": SmcGains((20.0,) * 4, (90.0, 4.5, 5.8, 1.2), (0.035, 0.06, 0.3, 3.1)),
        "leg7": SmcGains(
            (20.0,) * 7,
            (1.8, 4.2, 0.8, 1.0, 0.098, 0.35, 0.057),
            (0.033, 0.044, 0.46, 0.048, 0.073, 0.4, 0.51),
        ),
    }
)


# Impedance presets. ``p1`` .. ``p7``: Table V's Pareto points as printed (I, b, k, then
# Lambda_IC and K_IC from its K_IC, Lambda_IC columns). ``high`` is P1 (W = (0.5, 0, 0.5), the
# best knee tracking): 0.0003 rad, -84.3 J over 10 s. ``low`` is ours: the point that
# ``exo tune impedance --kind spline --seed 1 --workers 2`` chose (the paper's budget, 50 x 700;
# W = (0.88, 0.12, 0) over the front's eligible points), a time-varying impedance of 10 knots
# per stride, lower than P1's throughout (b 25-690 N m s against 5146) and nearly free in mid
# swing (k 2 N m at 70 % of the stride). It tracks the knee to 0.037 rad and charges the
# capacitor: +41.5 J over 10 s, +4.8 J per stride over 30 s (``phases`` 3), without
# hyperextension or a saturated r3, the same at 20, 40 and 80 kHz. ``compliant`` is a constant
# one on the constant front's trade-off (I = 20 kg m^2, b = 40 N m s, k = 1000 N m with the
# knee gains Table V's P2, P4 and P7 share): 0.049 rad and -30 J; no constant setting we found
# that tracks charges the capacitor. Table V's P7 (W = (0, 1, 0)) keeps P1's stiffness k and
# tracks the knee almost as closely as P1 in this model (0.0006 rad), so it does not show the
# trade-off.
def _point(i: float, b: float, k: float, k_ic: float, lam_ic: float) -> ImpedanceParams:
    return ImpedanceParams((i,), (b,), (k,), lam_ic=lam_ic, k_ic=k_ic)


_TABLE_V = {
    "p1": _point(1.8569, 5145.6, 59523.0, 3159.2, 867.49),
    "p2": _point(22.896, 622.03, 19176.0, 1965.4, 164.69),
    "p3": _point(12.892, 68.463, 59644.0, 2291.4, 2358.7),
    "p4": _point(12.892, 68.463, 24514.0, 1965.4, 164.68),
    "p5": _point(21.440, 68.463, 59644.0, 3343.9, 164.69),
    "p6": _point(23.896, 70.478, 19176.0, 2275.2, 3157.3),
    "p7": _point(47.644, 68.463, 59644.0, 1965.4, 164.69),
}
IMPEDANCE_PRESETS: Mapping[str, ImpedanceParams] = MappingProxyType(
    {
        "high": _TABLE_V["p1"],
        "low": ImpedanceParams(
            inertia=(
                0.797633,
                4.297409,
                0.765587,
                0.426211,
                0.55484,
                0.593353,
                1.100913,
                1.299973,
                0.598712,
                4.034679,
            ),
            damping=(
                687.490883,
                250.070877,
                215.822806,
                24.894732,
                61.412582,
                236.06507,
                307.888718,
                298.487109,
                154.342783,
                165.588727,
            ),
            stiffness=(
                3759.22722,
                9864.840269,
                5994.50316,
                21097.896883,
                26441.429422,
                16912.440085,
                9667.968303,
                2.006357,
                12131.818669,
                20877.636025,
            ),
            lam_ic=416.937256,
            k_ic=390.811033,
        ),
        "compliant": _point(20.0, 40.0, 1000.0, 1965.4, 164.69),
        **_TABLE_V,
    }
)


def impedance_params(config: ControllerConfig) -> ImpedanceParams:
    """The ``impedance`` law's parameters: the preset, overridden by every field that is set."""
    base = IMPEDANCE_PRESETS[config.impedance_preset]
    return ImpedanceParams(
        inertia=config.inertia or base.inertia,
        damping=config.damping or base.damping,
        stiffness=config.stiffness or base.stiffness,
        lam_ic=config.lam_ic or base.lam_ic,
        k_ic=config.k_ic or base.k_ic,
        lam_mc=tuple(config.lam_mc or base.lam_mc),  # type: ignore[arg-type]
        k_mc=tuple(config.k_mc or base.k_mc),  # type: ignore[arg-type]
        compensator_a=config.compensator_a,
        grf_cutoff_hz=config.grf_cutoff_hz,
    )


def _given_or_default(
    config: ControllerConfig, name: str, table: Mapping[str, tuple[tuple[float, ...], ...]]
) -> tuple[float, ...]:
    """``config``'s value of ``name``, or when empty the model's default from ``table``."""
    value: tuple[float, ...] = getattr(config, name)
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
    """The periodic LQR design of ``config`` (``qr_ratio``, ``cycle_nodes``), made once per process.

    About one cycle of the model's default reference on the controller's model copy.
    """
    return _design(
        config.model,
        config.mass_scale,
        config.subject_height_m,
        config.subject_mass_kg,
        config.reference_amplitudes_deg,
        config.reference_period_s,
        config.qr_ratio or 1.0,
        config.cycle_nodes,
        config.gait,
    )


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

    A law of another package is built by the builder its entry point names
    (``exo_controllers.registry``).
    """
    if config.controller not in CONTROLLER_NAMES:
        return law_builder(config.controller)(config)
    model, reference = model_and_reference(config)
    n = model.nq
    period = config.control_period_s
    name = config.controller
    if (name == "impedance") != isinstance(model, Prosthesis3Model):
        raise ParameterError(
            "controller",
            name,
            "impedance control is for prosthesis3, and prosthesis3 takes only impedance control"
            if name == "impedance"
            else "prosthesis3 takes the impedance controller",
        )
    if name == "impedance":
        assert isinstance(model, Prosthesis3Model)
        return ImpedanceLaw(model, reference, impedance_params(config), period)
    if name == "periodic_lqr" or (name == "pd" and config.qr_ratio > 0.0):
        d = periodic_design(config)
        if name == "periodic_lqr":
            return PeriodicLqr(model, reference, control_period_s=period, periodic_design=d)
        if not (config.kp or config.kd):
            lqr_kp, lqr_kd = pd_gains(d.gains, actuated_indices(model), n)
            return PdLaw(model, reference, tuple(lqr_kp), tuple(lqr_kd), period)
    if len(actuated_indices(model)) != n and name != "pd":
        raise ParameterError(
            "controller",
            name,
            f"needs a fully actuated model; {model.name} (free base) takes pd or periodic_lqr",
        )
    if name == "lqr":
        q_w = weight_matrix("Q", config.Q, 2 * n) if config.Q else np.eye(2 * n)
        r_w = weight_matrix("R", config.R, n) if config.R else np.eye(n)
        return GainScheduledLqr(model, reference, q_w, r_w, config.nodes, period)
    if name == "fl_lqr":
        weights = FL_LQR_DEFAULTS
        q_w = weight_matrix("Q", _given_or_default(config, "Q", weights), 2 * n)
        r_w = weight_matrix("R", _given_or_default(config, "R", weights), n)
        return FeedbackLinearizedLqr(model, reference, q_w, r_w, period)
    if name == "ctc":
        kp, kd = (_given_or_default(config, k, CTC_DEFAULTS) for k in ("kp", "kd"))
        return ComputedTorqueLaw(model, reference, kp, kd, period)
    if name == "pid":
        kp, ki, kd = (_given_or_default(config, k, PID_DEFAULTS) for k in ("kp", "ki", "kd"))
        return PidLaw(
            model, reference, kp, ki, kd, config.integral_limit, config.feedforward, period
        )
    if name == "smc":
        lam, k_smc, phi = (
            _given_or_default(config, k, SMC_DEFAULTS) for k in ("lam", "k_smc", "boundary_layer")
        )
        return SlidingModeLaw(model, reference, lam, k_smc, phi, period)
    kp, kd = (_given_or_default(config, k, PD_DEFAULTS) for k in ("kp", "kd"))
    return PdLaw(model, reference, kp, kd, period)
