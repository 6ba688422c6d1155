"""The batched ``ssp4`` loop, compiled: closed-form dynamics, RK4 and the tabulated feedback.

``batch.run_batch`` prepares every scenario's tables (reference, feedforward, gains, sensor
noise, all per control step, as its ``ControlLaw`` and ``PlantCore`` would give them) and this
kernel steps each scenario to the end in machine code (numba): one scenario no longer pays
Python's per-call cost at every step, so a single headless run is as fast as the batch.

The dynamics and the step are the plant's own compiled ones (``exo_plant.models.ssp4_kernel``:
``Ssp4Batch.acceleration`` for one state, in scalars, and ``rk4_step``'s scheme), so the tuners
and the plant step by one definition.
``exo_sim/test/test_batch.py`` checks the result against ``simulate`` of each scenario
(Pinocchio).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from exo_plant.models.ssp4_kernel import NQ, rk4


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
    scratch = np.empty((12, NQ))
    m = np.empty((NQ, NQ))
    err = np.empty(2 * NQ)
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
            rk4(a, y, inertia, damping, g, 0.0, q, qd, effort, h, substeps, scratch, m)
            if phase_steps[k]:
                for i in range(NQ):
                    q[i] += jump_q[i]
                    qd[i] += jump_qd[i]
    return out_q, out_qd, out_eff, out_cmd
