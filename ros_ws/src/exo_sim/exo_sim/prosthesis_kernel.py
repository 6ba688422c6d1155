"""The batched prosthesis walk, compiled: plant, knee drive and impedance law in one loop.

``prosthesis_batch.simulate_many`` prepares the constants, the reference at every control
step and the impedance profiles, and this kernel runs each candidate's walk to the end in
machine code (numba, no Python per step), keeping only the score accumulators. The tuner's
budget is 50 x 400 ten-second walks at 20 kHz, 4e9 plant steps: numpy's per-call overhead
(about 1 us a call, some 200 calls a step) put that at about 26 h on two cores, so the loop
has to be compiled; numba does it from this Python source, no C of our own.

The formulas are those of ``ClosedForm.terms``/``solve``/``passivity_parts`` (the rigid body),
``Treadmill.generalized_parts`` (eqs 29-32), ``KneeDrive`` (eqs 3-6, 19) and
``ImpedanceLaw.command`` (eqs 5, 7-17), written out for one state in scalars, with the same
order of operations so that the result equals the single-walk path to rounding
(``exo_sim/test/test_prosthesis_batch.py`` compares every score with ``simulate`` + the scoring).

A candidate whose state stops being finite stops there: its accumulators are set to NaN and
the tuner counts it as failed, as it would count the NaN the full walk ends with.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from exo_plant.models.prosthesis3 import GRAVITY_M_S2, V_COULOMB_M_S
from exo_plant.models.prosthesis3_kernel import (
    A_T,
    B2,
    B3,
    BACK_EMF,
    BACKUP_V,
    CAP,
    COULOMB,
    M33,
    MT,
    N_PLANT_CONSTANTS,
    N_STATE,
    RES,
    THRESHOLD,
)
from exo_plant.models.prosthesis3_kernel import belt as _belt
from exo_plant.models.prosthesis3_kernel import rhs as _rhs
from exo_plant.models.prosthesis3_kernel import rhs_from as _rhs_from
from exo_plant.models.prosthesis3_kernel import tanh as _tanh
from exo_plant.models.prosthesis3_kernel import terms as _terms
from exo_plant.models.prosthesis3_kernel import trig as _trig

# Indices into the constants vector ``p`` (see ``prosthesis_batch.kernel_constants``): the
# plant's (``exo_plant.models.prosthesis3_kernel``), then the limits and the law's gains.
(
    LIM1,
    LIM2,
    LIM3,
    A_C,
    LAM1,
    LAM2,
    K1,
    K2,
    DT,
) = range(N_PLANT_CONSTANTS, N_PLANT_CONSTANTS + 9)
N_CONSTANTS = N_PLANT_CONSTANTS + 9
# Columns of the kernel's result.
(
    SQ_ERR,
    KNEE_MIN,
    V_MIN,
    R3_MAX,
    R3_OVER,
    WORK,
    LOSS,
    CHARGE_END,
) = range(8)
N_RESULTS = 8
_G = GRAVITY_M_S2
_VC = V_COULOMB_M_S


@njit(cache=True, error_model="numpy")
def _clip(value: float, limit: float) -> float:
    return min(max(value, -limit), limit)


@njit(cache=True, error_model="numpy")
def walk_many(
    p: np.ndarray,
    x0: np.ndarray,
    substeps: int,
    ref_q: np.ndarray,
    ref_qd: np.ndarray,
    ref_qdd: np.ndarray,
    prof_c: np.ndarray,
    prof_i: np.ndarray,
    prof_dx: np.ndarray,
    lam_ic: np.ndarray,
    k_ic: np.ndarray,
) -> np.ndarray:
    """Score accumulators ``(N, N_RESULTS)`` of one walk per candidate.

    ``ref_*`` are ``(steps + 1, 3)``; the impedance profile ``j`` (inertia, damping,
    stiffness) of candidate ``n`` at step ``k`` is the cubic ``prof_c[j, :, prof_i[j, k], n]``
    at ``prof_dx[j, k]`` (a constant is one piece with zero slope and curvature).
    """
    n = lam_ic.shape[0]
    steps = ref_q.shape[0] - 1
    out = np.empty((n, N_RESULTS))
    x = np.empty(N_STATE)
    tmp = np.empty(N_STATE)
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    k3 = np.empty(N_STATE)
    k4 = np.empty(N_STATE)
    a_c, dt = p[A_C], p[DT]
    h = dt / substeps
    decay = math.exp(a_c * dt)
    a_t, res, back_emf, cap = p[A_T], p[RES], p[BACK_EMF], p[CAP]
    scale = res / a_t**2
    lam = np.empty(3)
    prof = np.empty(3)
    for c in range(n):
        x[:] = x0
        lam[0], lam[1], lam[2] = p[LAM1], p[LAM2], lam_ic[c]
        z = 0.0
        w_prev = 0.0
        sq_err = 0.0
        knee_min = np.inf
        v_min = np.inf
        r3_max = 0.0
        r3_over = 0.0
        work = 0.0
        loss = 0.0
        backup = False
        finite = True
        for k in range(steps + 1):
            volts_now = x[6] / cap
            sq_err += (x[2] - ref_q[k, 2]) ** 2
            knee_min = min(knee_min, x[2])
            v_min = min(v_min, volts_now)
            if k == steps:
                break
            for j in range(3):
                i, d = prof_i[j, k], prof_dx[j, k]
                cj = prof_c[j]
                prof[j] = ((cj[0, i, c] * d + cj[1, i, c]) * d + cj[2, i, c]) * d + cj[3, i, c]
            i_t, b_t, k_t = prof[0], prof[1], prof[2]
            if k:
                z = decay * z + (decay - 1.0) / a_c * w_prev
            q1, q2, q3, qd1, qd2, qd3 = x[0], x[1], x[2], x[3], x[4], x[5]
            s2, c2, s3, c3, s23, c23 = _trig(q2, q3)
            te1, te2, te3 = _belt(p, q1, s2, c2, s23, c23, qd2, qd3)
            coulomb_tanh = _tanh(qd1 / _VC)
            f_r = 1.0 / i_t
            kd = b_t - i_t * lam[2] + a_c * i_t
            kp = k_t + a_c * i_t * lam[2]
            w = kp * (q3 - ref_q[k, 2]) + kd * (qd3 - ref_qd[k, 2]) + te3
            zd = a_c * z + w
            v1 = ref_qd[k, 0] - lam[0] * (q1 - ref_q[k, 0])
            v2 = ref_qd[k, 1] - lam[1] * (q2 - ref_q[k, 1])
            v3 = ref_qd[k, 2] - lam[2] * (q3 - ref_q[k, 2]) - f_r * z
            a1 = ref_qdd[k, 0] - lam[0] * (qd1 - ref_qd[k, 0])
            a2 = ref_qdd[k, 1] - lam[1] * (qd2 - ref_qd[k, 1])
            a3 = ref_qdd[k, 2] - lam[2] * (qd3 - ref_qd[k, 2]) - f_r * zd
            m12, m13, m22, m23, p2, p3, hh = _terms(p, s2, c2, s23, c23, s3, c3)
            # ClosedForm.passivity_parts: M a + C(q, qd) v + g.
            mt = p[MT]
            m1 = mt * a1 + m12 * a2 + m13 * a3 - (p2 * qd2 + p3 * qd3) * v2
            m1 = m1 - p3 * (qd2 + qd3) * v3 - _G * mt
            m2 = m12 * a1 + m22 * a2 + m23 * a3 - hh * qd3 * v2 - hh * (qd2 + qd3) * v3 - _G * m12
            m3 = m13 * a1 + m23 * a2 + p[M33] * a3 + hh * qd2 * v2 - _G * m13
            u1 = m1 + p[COULOMB] * coulomb_tanh - p[K1] * (qd1 - v1) + te1
            u2 = m2 + p[B2] * qd2 - p[K2] * (qd2 - v2) + te2
            u3 = m3 + p[B3] * qd3 - k_ic[c] * (qd3 - v3) + te3 + back_emf * qd3
            w_prev = w
            # The plant: saturation, then the knee drive (eq. 6) at this step's voltage.
            u1 = _clip(u1, p[LIM1])
            u2 = _clip(u2, p[LIM2])
            u3 = _clip(u3, p[LIM3])
            backup = backup or volts_now < p[THRESHOLD]
            supply = p[BACKUP_V] if backup else 0.0
            drive_v = p[BACKUP_V] if backup else volts_now
            ratio = u3 * res / (a_t * drive_v)
            r3_max = max(r3_max, min(abs(ratio), 1.0))
            if abs(ratio) > 1.0:
                r3_over += 1.0
            r3 = min(max(ratio, -1.0), 1.0)
            u3_real = a_t * r3 * drive_v / res
            tau0 = u3_real - back_emf * qd3
            rate0 = qd3
            for sub in range(substeps):
                if sub == 0:  # at the law's state: its trig, belt and Coulomb term, once
                    _rhs_from(
                        p, x, u1, u2, r3, supply, k1,
                        s2, c2, s3, c3, s23, c23, te1, te2, te3, coulomb_tanh,
                    )  # fmt: skip
                else:
                    _rhs(p, x, u1, u2, r3, supply, k1)
                for m in range(N_STATE):
                    tmp[m] = x[m] + 0.5 * h * k1[m]
                _rhs(p, tmp, u1, u2, r3, supply, k2)
                for m in range(N_STATE):
                    tmp[m] = x[m] + 0.5 * h * k2[m]
                _rhs(p, tmp, u1, u2, r3, supply, k3)
                for m in range(N_STATE):
                    tmp[m] = x[m] + h * k3[m]
                _rhs(p, tmp, u1, u2, r3, supply, k4)
                for m in range(N_STATE):
                    x[m] = x[m] + (h / 6.0) * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
            rate1 = x[5]
            tau1 = u3_real - back_emf * rate1
            work += 0.5 * (tau0 * rate0 + tau1 * rate1) * dt
            loss += 0.5 * scale * (tau0**2 + tau1**2) * dt
            if not (math.isfinite(x[0] + x[1] + x[2] + x[3] + x[4] + x[5] + x[6])):
                finite = False
                break
        if finite:
            out[c, SQ_ERR], out[c, KNEE_MIN], out[c, V_MIN] = sq_err, knee_min, v_min
            out[c, R3_MAX], out[c, R3_OVER] = r3_max, r3_over
            out[c, WORK], out[c, LOSS], out[c, CHARGE_END] = work, loss, x[6]
        else:
            out[c, :] = np.nan
    return out


@njit(cache=True, error_model="numpy")
def periodic_spline_range(y: np.ndarray, inverse: np.ndarray) -> tuple[float, float]:
    """Least and greatest value of the periodic cubic spline through ``y`` on unit spacing.

    ``inverse`` is that of the cyclic matrix (4 on the diagonal, 1 beside it), so that the
    knots' second derivatives are ``m = inverse @ 6 (y[i-1] - 2 y[i] + y[i+1])``; on piece
    ``i`` the slope is ``(m[i+1] - m[i]) / 2 t^2 + m[i] t + y[i+1] - y[i] - m[i] / 3 -
    m[i+1] / 6`` for ``t`` in [0, 1], and the extrema are among the knots and its roots
    (``exo_tuner.impedance.variables.profile_range``).
    """
    n = y.shape[0]
    rhs = np.empty(n)
    for i in range(n):
        rhs[i] = 6.0 * (y[i - 1] - 2.0 * y[i] + y[(i + 1) % n])
    m = inverse @ rhs
    least, most = y.min(), y.max()
    for i in range(n):
        j = (i + 1) % n
        qa, qb = 0.5 * (m[j] - m[i]), m[i]
        qc = y[j] - y[i] - m[i] / 3.0 - m[j] / 6.0
        roots = np.empty(2)
        count = 0
        if abs(qa) < 1e-300:
            if qb != 0.0:
                roots[0] = -qc / qb
                count = 1
        else:
            disc = qb * qb - 4.0 * qa * qc
            if disc >= 0.0:
                sq = math.sqrt(disc)
                roots[0] = (-qb - sq) / (2.0 * qa)
                roots[1] = (-qb + sq) / (2.0 * qa)
                count = 2
        for r in range(count):
            t = roots[r]
            if 0.0 <= t <= 1.0:
                u = 1.0 - t
                v = u * y[i] + t * y[j] + (u**3 - u) * m[i] / 6.0 + (t**3 - t) * m[j] / 6.0
                least = min(least, v)
                most = max(most, v)
    return least, most
