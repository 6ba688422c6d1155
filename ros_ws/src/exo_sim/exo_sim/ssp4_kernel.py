"""The batched ``ssp4`` loop, compiled: closed-form dynamics, RK4 and the tabulated feedback.

``batch.run_batch`` prepares every scenario's tables (reference, feedforward, gains, sensor
noise, all per control step, as its ``ControlLaw`` and ``PlantCore`` would give them) and this
kernel steps each scenario to the end in machine code (numba): one scenario no longer pays
Python's per-call cost at every step, so a single headless run is as fast as the batch.

The dynamics are ``exo_plant.models.ssp4_batch.Ssp4Batch.acceleration`` for one state, written
out in scalars (the same lever matrix ``A``, weights ``Y``, inertias, damping and gravity), with
the Cholesky solve of ``solve_spd``; the step is ``exo_plant.integrators.rk4_step``'s scheme.
``exo_sim/test/test_batch.py`` checks the result against ``simulate`` of each scenario
(Pinocchio).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from exo_plant.models.small_linalg import cholesky_solve

NQ = 4


@njit(cache=True, error_model="numpy")
def _acceleration(
    a: np.ndarray,
    y: np.ndarray,
    inertia: np.ndarray,
    damping: np.ndarray,
    g: float,
    q: np.ndarray,
    qd: np.ndarray,
    u: np.ndarray,
    out: np.ndarray,
    m: np.ndarray,
    work: np.ndarray,
) -> None:
    """``qdd`` of one state into ``out``.

    ``m`` (4 x 4) and ``work`` (3 x 4) are scratch, passed in so that the step allocates nothing.
    """
    c, s, rhs = work[0], work[1], work[2]
    for k in range(NQ):
        c[k] = math.cos(q[k])
        s[k] = math.sin(q[k])
    for k in range(NQ):
        acc = 0.0
        for j in range(NQ):
            m[k, j] = a[k, j] * (c[k] * c[j] + s[k] * s[j])
            acc += a[k, j] * (s[j] * c[k] - s[k] * c[j]) * (qd[j] * qd[j])
        m[k, k] += inertia[k]
        rhs[k] = u[k] + acc + g * y[k] * s[k] - damping[k] * qd[k]
    cholesky_solve(m, rhs, out)


@njit(cache=True, error_model="numpy")
def _axpy(x: np.ndarray, scale: float, rate: np.ndarray, out: np.ndarray) -> None:
    """``out = x + scale * rate`` (one RK4 stage's state)."""
    for i in range(NQ):
        out[i] = x[i] + scale * rate[i]


@njit(cache=True, error_model="numpy")
def run_many(
    a: np.ndarray,
    y: np.ndarray,
    inertia: np.ndarray,
    damping: np.ndarray,
    g: float,
    q0: np.ndarray,
    qd0: np.ndarray,
    q_ref: np.ndarray,
    qd_ref: np.ndarray,
    u_ff: np.ndarray,
    gains: np.ndarray,
    noise: np.ndarray,
    limit: np.ndarray,
    substeps: int,
    h: float,
    phase_steps: np.ndarray,
    jump_q: np.ndarray,
    jump_qd: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(q, qd, effort, command)`` of every scenario at every step, each ``(B, rows, 4)``.

    Scenario ``b`` starts at ``q0[b], qd0[b]``; at step ``k`` its command is
    ``u_ff[b, k] - gains[b, k] @ [q + noise[b, k] - q_ref[b, k], qd - qd_ref[b, k]]``, clipped to
    ``limit[b]``, and held over ``substeps`` RK4 steps of ``h``. ``phase_steps[k]`` is 1 when
    the phase changes after step ``k`` (the skipped double support: the state jumps by
    ``jump_q, jump_qd``). The last row's command is NaN (no step follows it).
    """
    batch, rows = q_ref.shape[0], q_ref.shape[1]
    out_q = np.zeros((batch, rows, NQ))
    out_qd = np.zeros((batch, rows, NQ))
    out_eff = np.zeros((batch, rows, NQ))
    out_cmd = np.zeros((batch, rows, NQ))
    q, qd, effort = np.empty(NQ), np.empty(NQ), np.empty(NQ)
    qs, vs = np.empty(NQ), np.empty(NQ)
    a1, a2, a3, a4 = np.empty(NQ), np.empty(NQ), np.empty(NQ), np.empty(NQ)
    v2, v3, v4 = np.empty(NQ), np.empty(NQ), np.empty(NQ)
    m = np.empty((NQ, NQ))
    work = np.empty((3, NQ))
    err = np.empty(2 * NQ)
    half, sixth = 0.5 * h, h / 6.0
    for b in range(batch):
        q[:] = q0[b]
        qd[:] = qd0[b]
        effort[:] = 0.0
        for k in range(rows):
            out_q[b, k], out_qd[b, k], out_eff[b, k] = q, qd, effort
            if k == rows - 1:
                out_cmd[b, k] = np.nan
                break
            for i in range(NQ):
                err[i] = q[i] + noise[b, k, i] - q_ref[b, k, i]
                err[NQ + i] = qd[i] - qd_ref[b, k, i]
            for i in range(NQ):
                fb = 0.0
                for j in range(2 * NQ):
                    fb += gains[b, k, i, j] * err[j]
                u = u_ff[b, k, i] - fb
                out_cmd[b, k, i] = u
                effort[i] = min(max(u, -limit[b]), limit[b])
            for _ in range(substeps):
                _acceleration(a, y, inertia, damping, g, q, qd, effort, a1, m, work)
                _axpy(qd, half, a1, v2)
                _axpy(q, half, qd, qs)
                _acceleration(a, y, inertia, damping, g, qs, v2, effort, a2, m, work)
                _axpy(qd, half, a2, v3)
                _axpy(q, half, v2, qs)
                _acceleration(a, y, inertia, damping, g, qs, v3, effort, a3, m, work)
                _axpy(qd, h, a3, v4)
                _axpy(q, h, v3, qs)
                _acceleration(a, y, inertia, damping, g, qs, v4, effort, a4, m, work)
                for i in range(NQ):
                    vs[i] = qd[i] + sixth * (a1[i] + a4[i] + 2.0 * (a2[i] + a3[i]))
                    q[i] = q[i] + sixth * (qd[i] + v4[i] + 2.0 * (v2[i] + v3[i]))
                    qd[i] = vs[i]
            if phase_steps[k]:
                for i in range(NQ):
                    q[i] += jump_q[i]
                    qd[i] += jump_qd[i]
    return out_q, out_qd, out_eff, out_cmd
