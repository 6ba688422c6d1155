"""Passivity-based mixed tracking/impedance control with energy regeneration (Khademi et al. 2018).

For the prosthesis test robot (``exo_plant.models.prosthesis3``): motion control (MC) of the hip
and thigh, a target impedance on the semi-active knee (IC). With ``e = q - q^d`` (the paper's
``q~``), Section III:

    target impedance   I e3'' + b e3' + k e3 = -T_IC                                  (7)
    compensator        z' = A z + k_p e3 + k_d e3' + k_f T_IC                         (8)
    virtual control    v_c = M(q) a + C(q, qd) v + R(qd) + g(q) - K r + T_e           (9)
    MC joints          v = qd^d - Lam e,  a = qdd^d - Lam e',  r = e' + Lam e        (10-11)
    IC joint           v = qd^d - Lam_IC e - F_r z,  a = qdd^d - Lam_IC e' - F_r z'   (12)
                       r = e' + Lam_IC e + F_r z                                      (13)
    matching           F_r = 1/I, k_d = b - I Lam_IC + A I, k_p = k + A I Lam_IC, k_f = 1  (17)
    knee command       u3 = v_c3 + (a^2/R) qd3   (eq. 5: the back-emf is cancelled)

``M`` includes the knee rotor, ``R`` the joints' friction without the back-emf, ``T_e`` (eq. 29)
comes from the MEASURED belt force (the paper's load cell): the law is told it with
``set_ground_reaction`` before each ``command``. ``Lam_MC``, ``K_MC`` and ``A`` are Table II's.

Time-varying impedance (Section VII-B): ``I``, ``b`` and ``k`` may each be a periodic cubic
spline over the gait cycle through ``l`` equally spaced knots (the first knot at the stride's
start, heel strike); eq. 17 is then applied pointwise, as in the paper.

The compensator state ``z`` is integrated by this law between commands, exactly for the
zero-order hold of its input (``z+ = e^{A dt} z + (e^{A dt} - 1)/A w``): it advances by the time
between two commands, and a repeated stamp reuses it. ``reset`` zeroes it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from exo_controllers.laws.base import TrackingLaw
from exo_core.errors import ParameterError
from exo_core.units import NS_PER_S, FloatArray
from exo_plant.models.prosthesis3 import Prosthesis3Model
from exo_plant.references.base import Reference

# Table III: the search domain of the impedance parameters and knee gains.
SEARCH_DOMAIN: dict[str, tuple[float, float]] = {
    "inertia": (1.0e-1, 5.0e1),  # I, kg m^2
    "damping": (1.0e0, 7.0e3),  # b, N m s
    "stiffness": (1.0e0, 6.0e4),  # k, N m
    "lam_ic": (1.0e0, 4.0e3),  # Lambda_IC, 1/s
    "k_ic": (1.0e0, 4.0e3),  # K_IC, N m s
}


@dataclass(frozen=True)
class ImpedanceParams:
    """The knee's target impedance and gains, and the MC gains of Table II.

    ``inertia``, ``damping``, ``stiffness``: one value (constant) or ``l >= 3`` spline knots over
    the stride. All must be > 0.
    """

    inertia: tuple[float, ...]
    damping: tuple[float, ...]
    stiffness: tuple[float, ...]
    lam_ic: float
    k_ic: float
    lam_mc: tuple[float, float] = (155.0, 155.0)  # Table II, 1/s
    k_mc: tuple[float, float] = (155.0, 150.0)  # Table II, N s/m and N m s
    compensator_a: float = -20.0  # Table II's A, 1/s
    grf_cutoff_hz: float = 0.0  # first-order low-pass of the measured belt force; 0 = none

    def __post_init__(self) -> None:
        for name in ("inertia", "damping", "stiffness"):
            values = getattr(self, name)
            if len(values) not in (1,) and len(values) < 3:
                raise ParameterError(name, list(values), "must be 1 value or >= 3 spline knots")
            if not all(math.isfinite(v) and v > 0.0 for v in values):
                raise ParameterError(name, list(values), "every entry must be finite and > 0")
        for name in ("lam_ic", "k_ic"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, value, "must be finite and > 0")
        for name in ("lam_mc", "k_mc"):
            values = getattr(self, name)
            if len(values) != 2 or not all(math.isfinite(v) and v > 0.0 for v in values):
                raise ParameterError(name, list(values), "must be 2 finite values > 0")
        if not (math.isfinite(self.grf_cutoff_hz) and self.grf_cutoff_hz >= 0.0):
            raise ParameterError("grf_cutoff_hz", self.grf_cutoff_hz, "must be >= 0 (0: none)")
        if not (math.isfinite(self.compensator_a) and self.compensator_a < 0.0):
            raise ParameterError("compensator_a", self.compensator_a, "must be finite and < 0")

    def outside_search_domain(self) -> list[str]:
        """One line per parameter outside Table III's domain (accepted, but worth a warning)."""
        out = []
        for name, (low, high) in SEARCH_DOMAIN.items():
            value = getattr(self, name)
            values = value if isinstance(value, tuple) else (value,)
            bad = [v for v in values if not low <= v <= high]
            if bad:
                out.append(f"{name} = {bad} is outside Table III's search domain [{low}, {high}]")
        return out


def compensator_gains(
    inertia: float, damping: float, stiffness: float, lam_ic: float, a: float
) -> tuple[float, float, float, float]:
    """``(F_r, k_d, k_p, k_f)`` of eq. 17 that make eq. 16 the target impedance of eq. 7."""
    return (
        1.0 / inertia,
        damping - inertia * lam_ic + a * inertia,
        stiffness + a * inertia * lam_ic,
        1.0,
    )


# K_IC dt / M33 above this makes the sampled knee loop chatter (measured on prosthesis3 with
# Table V P1: clean at 0.49, i.e. 20 kHz; chattering with |r3| saturating at 0.98, 10 kHz).
SAMPLED_LOOP_LIMIT = 0.5


class PeriodicProfile:
    """A constant, or a periodic cubic spline through equally spaced knots over one period."""

    def __init__(self, knots: Sequence[float], period_s: float) -> None:
        self.period_s = period_s
        self.constant = float(knots[0]) if len(knots) == 1 else None
        if self.constant is None:
            n = len(knots)
            t = np.arange(n + 1) * (period_s / n)
            y = np.append(np.asarray(knots, dtype=float), knots[0])
            self._spline = CubicSpline(t, y, bc_type="periodic")

    def __call__(self, t_s: float) -> float:
        """The value at ``t_s`` (periodic)."""
        if self.constant is not None:
            return self.constant
        return float(self._spline(t_s % self.period_s))

    def many(self, t_s: FloatArray) -> FloatArray:
        """Values at many times."""
        if self.constant is not None:
            return np.full(len(t_s), self.constant)
        return np.asarray(self._spline(np.asarray(t_s) % self.period_s))


class ImpedanceLaw(TrackingLaw):
    """Eqs 5 and 7-17 on the controller's copy of ``prosthesis3``."""

    def __init__(
        self,
        model: Prosthesis3Model,
        reference: Reference,
        params: ImpedanceParams,
        control_period_s: float | None = None,
    ) -> None:
        super().__init__(model, reference, control_period_s)
        self.robot = model
        self.params = params
        stride = float(getattr(reference, "stride_s", reference.phase_duration_s))
        self.inertia = PeriodicProfile(params.inertia, stride)
        self.damping = PeriodicProfile(params.damping, stride)
        self.stiffness = PeriodicProfile(params.stiffness, stride)
        # Lambda and K of eqs 10-13 and 9, per joint (MC, MC, IC), as floats: command's.
        self._lam = (*map(float, params.lam_mc), float(params.lam_ic))
        self._k = (*map(float, params.k_mc), float(params.k_ic))
        self._a = params.compensator_a
        self._back_emf = model.drive.back_emf_damping
        self._grf = (0.0, 0.0)
        self.reset()

    def reset(self) -> None:
        """Zero the compensator (a fresh start, or taking over from another controller)."""
        self.z = 0.0
        self._z_t_ns: int | None = None
        self._z_input = 0.0
        self._grf_filtered: tuple[float, float] | None = None

    def set_ground_reaction(self, fx_n: float, fz_n: float) -> None:
        """The measured belt force on the foot (N, x forward, z up) for the next command."""
        self._grf = (fx_n, fz_n)

    def _filtered_grf(self, dt_s: float) -> tuple[float, float]:
        """The belt force through the first-order low-pass (exact for a held input)."""
        cutoff = self.params.grf_cutoff_hz
        if cutoff <= 0.0 or self._grf_filtered is None:
            self._grf_filtered = self._grf
            return self._grf
        alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff * dt_s)
        fx, fz = self._grf_filtered
        self._grf_filtered = (fx + alpha * (self._grf[0] - fx), fz + alpha * (self._grf[1] - fz))
        return self._grf_filtered

    def _advance_z(self, t_ns: int) -> float:
        """Bring ``z`` from the last command's time to ``t_ns`` (ZOH of its input); the step, s."""
        if self._z_t_ns is None or t_ns <= self._z_t_ns:
            if self._z_t_ns is None:
                self._z_t_ns = t_ns
            return 0.0
        dt = (t_ns - self._z_t_ns) / NS_PER_S
        decay = math.exp(self._a * dt)
        self.z = decay * self.z + (decay - 1.0) / self._a * self._z_input
        self._z_t_ns = t_ns
        return dt

    def command(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``[F_hip, tau_thigh, u3]`` for the measured state and the last ground reaction.

        Written in floats, joint by joint, with the operations of the vector form (eqs 9-13,
        17) in the same order: float and numpy arithmetic round alike, so the commands are
        the vector form's to the bit (``exo_controllers/test/test_impedance_floats.py``), at a
        third of its cost (numpy's per-call overhead on 3-vectors was most of the law).
        """
        grf = self._filtered_grf(self._advance_z(t_ns))
        q0, qd0, _ = self.reference_at(t_ns)
        qdd0 = self.reference_acc_at(t_ns)
        q1, q2, q3 = q.tolist()
        d1, d2, d3 = qd.tolist()
        r1, r2, r3 = q0.tolist()
        rd1, rd2, rd3 = qd0.tolist()
        ra1, ra2, ra3 = qdd0.tolist()
        e1, e2, e3 = q1 - r1, q2 - r2, q3 - r3
        ed1, ed2, ed3 = d1 - rd1, d2 - rd2, d3 - rd3
        t_s = t_ns / NS_PER_S
        inertia, b, k = self.inertia(t_s), self.damping(t_s), self.stiffness(t_s)
        a_c, z = self._a, self.z
        lam1, lam2, lam3 = self._lam
        k1, k2, k3 = self._k
        robot = self.robot
        te1, te2, te3 = robot.treadmill.external_torque_parts(q2, q3, *grf)
        f_r, kd, kp, kf = compensator_gains(inertia, b, k, lam3, a_c)
        w = kp * e3 + kd * ed3 + kf * te3  # eq. 8's input
        zd = a_c * z + w
        v1, v2, v3 = rd1 - lam1 * e1, rd2 - lam2 * e2, rd3 - lam3 * e3
        a1, a2, a3 = ra1 - lam1 * ed1, ra2 - lam2 * ed2, ra3 - lam3 * ed3
        v3 -= f_r * z
        a3 -= f_r * zd
        m1, m2, m3 = robot.closed_form.passivity_parts(q2, q3, d2, d3, v2, v3, a1, a2, a3)
        f1, f2, f3 = robot.friction_parts(d1, d2, d3)
        self._z_input = w
        return np.array(
            [
                m1 + f1 - k1 * (d1 - v1) + te1,
                m2 + f2 - k2 * (d2 - v2) + te2,
                m3 + f3 - k3 * (d3 - v3) + te3 + self._back_emf * d3,  # eq. 5
            ]
        )

    def warnings(self) -> list[str]:
        """What is accepted but doubtful: Table III's domain, and the sampled knee loop."""
        period = self.grid_ns / NS_PER_S if self.grid_ns else None
        return impedance_warnings(self.params, self.robot, period)

    def target_impedance_at(self, t_s: float) -> tuple[float, float, float]:
        """``(I, b, k)`` at ``t_s``."""
        return self.inertia(t_s), self.damping(t_s), self.stiffness(t_s)


def impedance_warnings(
    params: ImpedanceParams, robot: Prosthesis3Model, control_period_s: float | None
) -> list[str]:
    """One line per doubtful setting.

    Outside Table III's domain, or a knee loop too fast for the control period
    (``K_IC dt / M33 > SAMPLED_LOOP_LIMIT``).
    """
    out = params.outside_search_domain()
    if control_period_s:
        m33 = robot.closed_form.m33
        ratio = params.k_ic * control_period_s / m33
        if ratio > SAMPLED_LOOP_LIMIT:
            fastest = params.k_ic / (SAMPLED_LOOP_LIMIT * m33)
            out.append(
                f"k_ic = {params.k_ic} at a {control_period_s * 1e3:g} ms control period gives "
                f"K_IC dt / M33 = {ratio:.2f} > {SAMPLED_LOOP_LIMIT}: the sampled knee loop "
                f"chatters; run at >= {fastest / 1000:.1f} kHz or lower k_ic"
            )
    return out
