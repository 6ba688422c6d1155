"""prosthesis3's dynamics for one state, compiled (numba), and the RK4 step the plant takes.

The formulas are those of ``ClosedForm.terms``/``solve`` (the rigid body), ``Treadmill``'s
``generalized_parts`` (eqs 29-32) and ``KneeDrive`` (eqs 3-6, 19) as ``Prosthesis3Model.rhs``
has them, written out for one state in scalars with the same order of operations, so that
they equal it to rounding. The state is the model's: ``q1 q2 q3``, their rates, the
capacitor's charge, then the knee's work, the copper loss and the supply's energy (their
integrals); the input is the drive input ``[F_hip, tau_thigh, r3, supply_v]`` of
``Prosthesis3Model.drive_input``, held over the step.

``step`` is what ``PlantCore`` calls, ``rk4_step``'s scheme in place; the tuners' batched walk
(``exo_sim.prosthesis_kernel``) steps the same ``rhs``, so the dynamics have one definition.
``exo_plant/test/test_prosthesis3_kernel.py`` checks both against the model's own ``rhs``.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
from numba import njit

from exo_plant.models.prosthesis3 import GRAVITY_M_S2, V_COULOMB_M_S, Prosthesis3Model

# Indices into the constants vector ``p`` (``plant_constants``); the tuners' kernel appends its
# own (limits and law gains) after ``N_PLANT_CONSTANTS``.
(
    MT,
    M2C2,
    M3L2,
    M3C3,
    H0,
    M22,
    M23,
    M33,
    L2,
    L3,
    STANDOFF,
    BELT_K,
    BELT_MU,
    BELT_V,
    BELT_V0,
    COULOMB,
    B2,
    B3,
    A_T,
    RES,
    BACK_EMF,
    CAP,
    THRESHOLD,
    BACKUP_V,
) = range(24)
N_PLANT_CONSTANTS = 24
N_STATE = 10  # q1 q2 q3, rates, capacitor charge, knee work, copper loss, supply energy

_G = GRAVITY_M_S2
_VC = V_COULOMB_M_S


def plant_constants(robot: Prosthesis3Model, out: np.ndarray | None = None) -> np.ndarray:
    """The model's, belt's and drive's constants as ``p`` (into ``out``'s first entries)."""
    cf, tm, drive = robot.closed_form, robot.treadmill, robot.drive
    belt = tm.params
    p = np.empty(N_PLANT_CONSTANTS) if out is None else out
    p[MT], p[M2C2], p[M3L2], p[M3C3], p[H0] = cf.mt, cf.m2c2, cf.m3l2, cf.m3c3, cf.h0
    p[M22], p[M23], p[M33] = cf.m22, cf.m23, cf.m33
    p[L2], p[L3], p[STANDOFF] = tm.l2, tm.l3, belt.standoff_m
    p[BELT_K], p[BELT_MU], p[BELT_V0] = belt.stiffness_n_m, belt.friction, belt.v0_m_s
    p[BELT_V] = belt.belt_direction * belt.belt_speed_m_s
    p[COULOMB] = robot.params.coulomb1_n
    p[B2], p[B3] = float(robot._damping[1]), float(robot._damping[2])
    p[A_T], p[RES], p[BACK_EMF] = (
        drive.torque_constant,
        drive.resistance_ohm,
        drive.back_emf_damping,
    )
    p[CAP] = drive.params.capacitance_f
    p[THRESHOLD], p[BACKUP_V] = drive.params.backup_threshold_v, drive.params.backup_supply_v
    return p


# Where ``tanh`` is exactly +-1: glibc's ``tanh`` returns ``1 - tiny`` (1.0 once rounded) for
# ``|x| >= 22`` without computing (its ``s_tanh.c``); the true value is then within 2e-19 of 1,
# so any faithful ``tanh`` rounds it to 1.0 there too.
TANH_SATURATED = 22.0


@njit(cache=True, inline="always", error_model="numpy")
def tanh(x: float) -> float:
    """``math.tanh(x)``, bit for bit, without the call where it is +-1 (``TANH_SATURATED``).

    The tuners' walk spends almost half of its time in libm's ``sincos`` and ``tanh`` (``perf``,
    docs/results/2026-12-24.md); the Coulomb term's ``tanh(qd1 / 0.01)`` saturates whenever the
    hip moves faster than 0.22 m/s.
    """
    if x >= TANH_SATURATED:
        return 1.0
    if x <= -TANH_SATURATED:
        return -1.0
    return math.tanh(x)


@njit(cache=True, inline="always", error_model="numpy")
def belt(
    p: np.ndarray, q1: float, s2: float, c2: float, s23: float, c23: float, d2: float, d3: float
) -> tuple[float, float, float]:
    """``(T_e1, T_e2, T_e3)`` of ``Treadmill.generalized_parts``.

    Off the belt (``depth <= 0``, ``fz`` a signed zero) the friction's ``tanh`` is replaced by
    a zero of its sign, which gives ``fx`` the very zero (and sign) that the product with the
    ``tanh`` gives, without computing it: the result is the same to the bit.
    """
    l2, l3 = p[L2], p[L3]
    depth = q1 + l2 * s2 + l3 * s23 - p[STANDOFF]
    fz = p[BELT_K] * depth * (1.0 if depth > 0.0 else 0.0)
    vw = -d2 * (l2 * s2 + l3 * s23) - d3 * l3 * s23
    slip = (vw - p[BELT_V]) / (2.0 * p[BELT_V0])
    fx = -p[BELT_MU] * fz * (tanh(slip) if depth > 0.0 else math.copysign(0.0, slip))
    return (
        fz,
        fz * (l2 * c2 + l3 * c23) + fx * (l2 * s2 + l3 * s23),
        fz * l3 * c23 + fx * l3 * s23,
    )


@njit(cache=True, inline="always", error_model="numpy")
def terms(
    p: np.ndarray, s2: float, c2: float, s23: float, c23: float, s3: float, cos3: float
) -> tuple[float, float, float, float, float, float, float]:
    """``(M12, M13, M22, M23, P2, P3, h)`` of ``ClosedForm.terms`` (G2 = M12, G3 = M13)."""
    m13 = p[M3C3] * c23
    m12 = p[M2C2] * c2 + p[M3L2] * c2 + m13
    p3 = p[M3C3] * s23
    p2 = p[M2C2] * s2 + p[M3L2] * s2 + p3
    h = p[H0] * s3
    return m12, m13, p[M22] + 2.0 * p[H0] * cos3, p[M23] + p[H0] * cos3, p2, p3, h


@njit(cache=True, inline="always", error_model="numpy")
def trig(q2: float, q3: float) -> tuple[float, float, float, float, float, float]:
    """``(sin q2, cos q2, sin q3, cos q3, sin(q2 + q3), cos(q2 + q3))``: two ``sincos``."""
    s2, c2, s3, c3 = math.sin(q2), math.cos(q2), math.sin(q3), math.cos(q3)
    return s2, c2, s3, c3, s2 * c3 + c2 * s3, c2 * c3 - s2 * s3  # four calls instead of six


@njit(cache=True, inline="always", error_model="numpy")  # inlined: 8 % off the tuners' walk
def rhs(
    p: np.ndarray, s: np.ndarray, u1: float, u2: float, r3: float, supply: float, out: np.ndarray
) -> None:
    """``Prosthesis3Model.rhs`` of one state ``s`` into ``out`` (the drive input held)."""
    s2, c2, s3, c3, s23, c23 = trig(s[1], s[2])
    t1, t2, t3 = belt(p, s[0], s2, c2, s23, c23, s[4], s[5])
    rhs_from(p, s, u1, u2, r3, supply, out, s2, c2, s3, c3, s23, c23, t1, t2, t3, tanh(s[3] / _VC))


@njit(cache=True, inline="always", error_model="numpy")
def rhs_from(
    p: np.ndarray,
    s: np.ndarray,
    u1: float,
    u2: float,
    r3: float,
    supply: float,
    out: np.ndarray,
    s2: float,
    c2: float,
    s3: float,
    cos3: float,
    s23: float,
    c23: float,
    t1: float,
    t2: float,
    t3: float,
    coulomb_tanh: float,
) -> None:
    """``rhs`` given the state's ``trig``, ``belt`` and ``tanh(qd1 / V_c)``.

    The tuners' walk has them from the impedance law, which needs them at the same state
    (its first RK4 stage): computing them once is bit for bit the same.
    """
    d1, d2, d3, charge = s[3], s[4], s[5], s[6]
    a_t, res = p[A_T], p[RES]
    volts = supply if supply > 0.0 else charge / p[CAP]
    current = (r3 * volts - a_t * d3) / res
    tau_m = a_t * current
    m12, m13, m22, m23, p2, p3, h = terms(p, s2, c2, s23, c23, s3, cos3)
    mt = p[MT]
    # ClosedForm.solve: qdd for the joint forces by LDL^T of M.
    b1 = (u1 - p[COULOMB] * coulomb_tanh - t1) + p2 * d2 * d2
    b1 = b1 + 2.0 * p3 * d2 * d3 + p3 * d3 * d3 + _G * mt
    b2 = (u2 - p[B2] * d2 - t2) + h * (2.0 * d2 * d3 + d3 * d3) + _G * m12
    b3 = (tau_m - p[B3] * d3 - t3) - h * d2 * d2 + _G * m13
    l21, l31 = m12 / mt, m13 / mt
    dd2 = m22 - l21 * m12
    l32 = (m23 - l31 * m12) / dd2
    dd3 = p[M33] - l31 * m13 - l32 * l32 * dd2
    y2 = b2 - l21 * b1
    y3 = b3 - l31 * b1 - l32 * y2
    x3 = y3 / dd3
    x2 = y2 / dd2 - l32 * x3
    out[0], out[1], out[2] = d1, d2, d3
    out[3], out[4], out[5] = b1 / mt - l21 * x2 - l31 * x3, x2, x3
    out[6] = 0.0 if supply > 0.0 else -r3 * current
    out[7] = tau_m * d3
    out[8] = res * current * current
    out[9] = r3 * supply * current if supply > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def _step(p: np.ndarray, x: np.ndarray, u: np.ndarray, h: float, substeps: int) -> np.ndarray:
    """``substeps`` RK4 steps of ``h`` from ``x`` holding the drive input ``u``; a new array."""
    u1, u2, r3, supply = u[0], u[1], u[2], u[3]
    y = x.copy()
    tmp = np.empty(N_STATE)
    k1, k2, k3, k4 = np.empty(N_STATE), np.empty(N_STATE), np.empty(N_STATE), np.empty(N_STATE)
    half, sixth = 0.5 * h, h / 6.0
    for _ in range(substeps):
        rhs(p, y, u1, u2, r3, supply, k1)
        for m in range(N_STATE):
            tmp[m] = y[m] + half * k1[m]
        rhs(p, tmp, u1, u2, r3, supply, k2)
        for m in range(N_STATE):
            tmp[m] = y[m] + half * k2[m]
        rhs(p, tmp, u1, u2, r3, supply, k3)
        for m in range(N_STATE):
            tmp[m] = y[m] + h * k3[m]
        rhs(p, tmp, u1, u2, r3, supply, k4)
        for m in range(N_STATE):  # rk4_step's order of operations
            y[m] = y[m] + sixth * (k1[m] + k4[m] + 2.0 * (k2[m] + k3[m]))
    return y


def step(
    p: np.ndarray, x: np.ndarray, u: np.ndarray, hip_force_x_n: float, h: float, steps: int
) -> np.ndarray:
    """``steps`` RK4 steps of ``h`` (``PlantCore``'s compiled step; no hip force here)."""
    del hip_force_x_n  # prosthesis3's hip is driven by its own actuator (``u[0]``)
    return _step(p, x, u, h, steps)


def compiled_step(robot: Prosthesis3Model) -> partial[np.ndarray]:
    """``step`` on ``robot``'s constants."""
    return partial(step, plant_constants(robot))
