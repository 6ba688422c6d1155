"""Each law's own parameters: one frozen type per law, and the models' default gains.

A controller's configuration (``exo_controllers.config.ControllerConfig``) holds what every law
shares (the model copy, the reference and its grid) and, in ``settings``, one of the types
below: a node of that law declares the shared fields and its law's own, so ``ros2 param list
/lqr`` shows ``Q``, ``R`` and ``nodes`` and no PID or impedance gains. Per-joint lists left
empty take the model's defaults for the law (the ``*_DEFAULTS`` mappings below); the field
docstrings are the ROS parameters' descriptions.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import NamedTuple

from exo_controllers.laws.base import joint_gains
from exo_controllers.laws.fl_lqr import PAPER_Q_DIAG
from exo_controllers.laws.impedance import ImpedanceParams
from exo_core.config import MAX_NODES, bounded
from exo_core.errors import ParameterError


@dataclass(frozen=True)
class NoSettings:
    """A law without parameters of its own (an outside law that names only a builder)."""


@dataclass(frozen=True)
class LqrSettings:
    """``lqr``: the gain-scheduled LQR around the reference (Gupta 2021).

    Attributes:
        Q: state weight on x - x0, 2n (diagonal) or (2n)^2 (full) entries; empty = identity.
        R: input weight on the torque, n, n(n+1)/2 (Gupta eq. 20 order) or n^2 entries;
            empty = identity.
        nodes: linearization nodes per phase, 2 .. 10000.
    """

    Q: tuple[float, ...] = ()
    R: tuple[float, ...] = ()
    nodes: int = bounded(50, low=2, high=MAX_NODES)


@dataclass(frozen=True)
class FlLqrSettings:
    """``fl_lqr``: feedback linearization with an LQR outer loop (Ortiz, eq. 77).

    Attributes:
        Q: weight on [e, e_dot], 2n (diagonal) or (2n)^2 (full) entries; empty = the model's
            default (FL_LQR_DEFAULTS).
        R: weight on the outer-loop acceleration, n, n(n+1)/2 or n^2 entries; empty = the
            model's default.
    """

    Q: tuple[float, ...] = ()
    R: tuple[float, ...] = ()


@dataclass(frozen=True)
class PdSettings:
    """``pd``: joint PD with the reference's feedforward.

    Attributes:
        kp, kd: position and velocity gains per joint, N m/rad and N m s/rad, >= 0; empty =
            the model's default (PD_DEFAULTS).
        qr_ratio: when > 0 and kp, kd are empty, the gains are the paper's PD counterpart of
            the periodic LQR at this Q/R ratio (the largest absolute position and velocity gain
            of each joint over the cycle, Nataraj 2017); 0 = the model's default gains.
        cycle_nodes: nodes per cycle of that periodic LQR, 2 .. 10000.
    """

    kp: tuple[float, ...] = ()
    kd: tuple[float, ...] = ()
    qr_ratio: float = bounded(0.0, low=0.0)
    cycle_nodes: int = bounded(100, low=2, high=MAX_NODES)

    def __post_init__(self) -> None:
        for name in ("kp", "kd"):
            joint_gains(name, getattr(self, name), None)
        _check_ratio(self.qr_ratio, allow_zero=True)
        _check_nodes(self.cycle_nodes)


@dataclass(frozen=True)
class PidSettings:
    """``pid``: joint PID, the paper's linear PID (Ortiz 2021).

    Attributes:
        kp, ki, kd: position, integral and velocity gains per joint, N m/rad, N m/(rad s) and
            N m s/rad, >= 0; empty = the model's default (PID_DEFAULTS).
        integral_limit: anti-windup clamp on each joint's integral of the error, rad s; > 0,
            inf = no clamp.
        feedforward: add the reference's inverse-dynamics torque (default off, as the paper's
            linear PID).
    """

    kp: tuple[float, ...] = ()
    ki: tuple[float, ...] = ()
    kd: tuple[float, ...] = ()
    integral_limit: float = bounded(math.inf, low=0.0)
    feedforward: bool = False

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            joint_gains(name, getattr(self, name), None)
        if not self.integral_limit > 0.0:  # NaN fails too
            raise ParameterError(
                "integral_limit", self.integral_limit, "must be > 0 (inf: no clamp)"
            )
        if not isinstance(self.feedforward, bool):
            raise ParameterError("feedforward", self.feedforward, "must be true or false")


@dataclass(frozen=True)
class CtcSettings:
    """``ctc``: computed torque (Ortiz 2021).

    Attributes:
        kp, kd: acceleration gains per joint, 1/s^2 and 1/s (M(q) scales them), >= 0; empty =
            the model's default (CTC_DEFAULTS).
    """

    kp: tuple[float, ...] = ()
    kd: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        for name in ("kp", "kd"):
            joint_gains(name, getattr(self, name), None)


@dataclass(frozen=True)
class SmcSettings:
    """``smc``: sliding mode with a boundary layer (Ortiz 2021).

    Attributes:
        lam: sliding-surface slopes Lambda per joint, 1/s, > 0; empty = the model's default
            (SMC_DEFAULTS).
        k_smc: switching gains K per joint, N m, >= 0.
        boundary_layer: boundary-layer widths phi per joint, rad/s, > 0.
    """

    lam: tuple[float, ...] = ()
    k_smc: tuple[float, ...] = ()
    boundary_layer: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        joint_gains("k_smc", self.k_smc, None)
        for name in ("lam", "boundary_layer"):
            joint_gains(name, getattr(self, name), None, positive=True)


@dataclass(frozen=True)
class ImpedanceSettings:
    """``impedance``: passivity-based impedance control of the knee (Khademi 2018).

    Attributes:
        impedance_preset: high (Table V P1), low (a compliant knee), compliant, or p1 .. p7
            (Table V); the parameters below left empty / 0 take the preset's values.
        inertia, damping, stiffness: target I (kg m^2), b (N m s), k (N m) of the knee: one
            value, or >= 3 knots of a periodic cubic spline over the stride; > 0.
        lam_ic, k_ic: knee gains Lambda_IC (1/s) and K_IC (N m s), > 0 (0: the preset's).
        lam_mc, k_mc: hip and thigh gains (Table II when empty).
        compensator_a: compensator pole A, 1/s, < 0 (Table II: -20).
        grf_cutoff_hz: first-order low-pass of the measured belt force, Hz; 0 = none (the
            paper's simulation; its experiment filtered its signals at 10-30 Hz).
    """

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

    def __post_init__(self) -> None:
        if self.impedance_preset not in IMPEDANCE_PRESETS:
            raise ParameterError(
                "impedance_preset",
                self.impedance_preset,
                f"must be one of {', '.join(IMPEDANCE_PRESETS)}",
            )

    def params(self) -> ImpedanceParams:
        """The law's parameters: the preset, overridden by every field that is set."""
        base = IMPEDANCE_PRESETS[self.impedance_preset]
        return ImpedanceParams(
            inertia=self.inertia or base.inertia,
            damping=self.damping or base.damping,
            stiffness=self.stiffness or base.stiffness,
            lam_ic=self.lam_ic or base.lam_ic,
            k_ic=self.k_ic or base.k_ic,
            lam_mc=tuple(self.lam_mc or base.lam_mc),  # type: ignore[arg-type]
            k_mc=tuple(self.k_mc or base.k_mc),  # type: ignore[arg-type]
            compensator_a=self.compensator_a,
            grf_cutoff_hz=self.grf_cutoff_hz,
        )


@dataclass(frozen=True)
class PeriodicLqrSettings:
    """``periodic_lqr``: the periodic LQR on walker9's optimal gait (Nataraj 2017).

    Attributes:
        qr_ratio: Nataraj's phi = Q/R (eqs 9-10), > 0.
        cycle_nodes: nodes per cycle, 2 .. 10000.
    """

    qr_ratio: float = bounded(1.0, low=0.0)
    cycle_nodes: int = bounded(100, low=2, high=MAX_NODES)

    def __post_init__(self) -> None:
        _check_ratio(self.qr_ratio, allow_zero=False)
        _check_nodes(self.cycle_nodes)


def _check_ratio(ratio: float, *, allow_zero: bool) -> None:
    if not (math.isfinite(ratio) and (ratio >= 0.0 if allow_zero else ratio > 0.0)):
        rule = (
            "must be finite and >= 0 (0: the model's own gains)"
            if allow_zero
            else "must be finite and > 0"
        )
        raise ParameterError("qr_ratio", ratio, rule)


def _check_nodes(nodes: int) -> None:
    if nodes < 2:
        raise ParameterError("cycle_nodes", nodes, "must be >= 2")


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


# Default gains per model; the field names are the settings fields they fill in. The
# torque-unit gains (pd, pid, smc) were sized from each model's reference (frictionless inverse
# dynamics along it): peak |u0| = (360, 17.8, 23.3, 4.7) N m for ssp4 and (7.0, 16.3, 3.0, 3.5,
# 0.34, 1.24, 0.06) N m for leg7, and the smallest diagonal inertia M_ii along it,
# (51.6, 1.48, 0.39, 0.0075) and (1.11, 1.92, 0.035, 0.43, 0.027, 0.018, 0.0022) kg m^2. The
# leg7 values are first estimates, to be tuned.

# PID (no feedforward): kp reaches the peak |u0| at 0.02 rad of error, kd = 2 sqrt(kp M_ii)
# (damping ratio 1 on the joint alone), ki = kp wn / 5 with wn = sqrt(kp / M_ii) (the integral
# five times slower than the PD corner). The 1 kHz hold allows it: kd dt / M_ii <= 0.4.
# ``exo_controllers.sizing.pid_gains_by_rule`` is this rule; the tables hold its values to two
# significant digits (``exo_controllers/test/test_sizing.py``).
_PID_LEG7 = PidGains(
    (350.0, 820.0, 150.0, 180.0, 17.0, 62.0, 3.1),
    (1300.0, 3400.0, 1900.0, 710.0, 85.0, 730.0, 23.0),
    (40.0, 79.0, 4.5, 17.0, 1.3, 2.1, 0.17),
)
# The same rule on leg7's ``paper_load`` movement (peak |u0| Table 5's, 74 to 0.41 N m): the
# PID that ``gait: paper_load`` gets by default (``exo compare --model leg7``).
PID_LEG7_PAPER_LOAD = PidGains(
    (3700.0, 7900.0, 860.0, 3900.0, 200.0, 300.0, 21.0),
    (35000.0, 99000.0, 16000.0, 74000.0, 3600.0, 8000.0, 390.0),
    (160.0, 250.0, 18.0, 81.0, 4.5, 4.6, 0.43),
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
