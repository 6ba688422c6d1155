"""ssp4's dynamics for one state, compiled (numba), and the RK4 step the plant integrates with.

The dynamics are ``Ssp4Batch.acceleration`` (the closed form of ``ssp4_batch``: eq. 14's mass
matrix ``M_kj = A_kj cos(q_j - q_k) + delta_kj I_k``, its velocity products, gravity
``-g Y_k sin(q_k)`` and the joint damping) for one state, written out in scalars over the same
tables, with the Cholesky solve of ``small_linalg``. The fore-aft hip force enters as
``Ssp4Model.hip_generalized_force``: ``-L cos(phi) f`` on ``phi`` alone.

``step`` is what ``PlantCore`` calls: the plant keeps Pinocchio's relative coordinates
``x = [D q + o, D qd]`` (``Ssp4Model.internal_state``), so the step maps ``x`` to the paper's
absolute ``(q, qd)``, takes ``steps`` classical RK4 steps there (``rk4_step``'s scheme; RK4 is
linear-covariant, so in exact arithmetic it is the same step in either coordinates) and maps
back. It equals the reference (RK4 on ``Ssp4Model.rhs``, Pinocchio's ABA) to round-off:
``exo_plant/test/test_ssp4_kernel.py``. ``exo_sim.ssp4_kernel``, the batched loop of the
tuners, steps with ``rk4`` too, so the two compiled paths are one definition.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from exo_plant.models.small_linalg import cholesky_solve

NQ = 4


class KernelTables(NamedTuple):
    """The closed form's constants (``Ssp4Batch``'s), and the coordinates' map ``q_rel = D q + o``.

    ``d_inv`` is ``D^-1`` (lower-triangular ones), ``offset`` is ``o``; ``leg_m`` the stance
    leg's length (the hip force's lever).
    """

    a: np.ndarray
    y: np.ndarray
    inertia: np.ndarray
    damping: np.ndarray
    g: float
    leg_m: float
    offset: np.ndarray


def kernel_tables(params: object) -> KernelTables:
    """The tables of ``params`` (``Ssp4Params``), from ``Ssp4Batch``: one geometry."""
    from exo_plant.models.ssp4_batch import Ssp4Batch

    b = Ssp4Batch(params)  # type: ignore[arg-type]
    return KernelTables(
        b.a.copy(),
        b.y.copy(),
        b.inertia.copy(),
        b.damping.copy(),
        float(b.g),
        float(b.leg_m),
        np.array([0.0, 0.0, 0.0, -math.pi / 2]),
    )


@njit(cache=True, error_model="numpy")
def acceleration(
    a: np.ndarray,
    y: np.ndarray,
    inertia: np.ndarray,
    damping: np.ndarray,
    g: float,
    hip: float,
    q: np.ndarray,
    qd: np.ndarray,
    u: np.ndarray,
    out: np.ndarray,
    m: np.ndarray,
    work: np.ndarray,
) -> None:
    """``qdd`` of one state into ``out``; ``hip`` is ``-L f``, the hip force times its lever.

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
    if hip != 0.0:
        rhs[0] += hip * c[0]
    cholesky_solve(m, rhs, out, NQ)


@njit(cache=True, error_model="numpy")
def _axpy(x: np.ndarray, scale: float, rate: np.ndarray, out: np.ndarray) -> None:
    """``out = x + scale * rate`` (one RK4 stage's state)."""
    for i in range(NQ):
        out[i] = x[i] + scale * rate[i]


@njit(cache=True, error_model="numpy")
def rk4(
    a: np.ndarray,
    y: np.ndarray,
    inertia: np.ndarray,
    damping: np.ndarray,
    g: float,
    hip: float,
    q: np.ndarray,
    qd: np.ndarray,
    u: np.ndarray,
    h: float,
    substeps: int,
    scratch: np.ndarray,
    m: np.ndarray,
) -> None:
    """``substeps`` classical RK4 steps of ``h`` of ``(q, qd)``, in place, holding ``u``.

    ``scratch`` is 12 x 4 and ``m`` 4 x 4: work arrays, so that a step allocates nothing.
    """
    a1, a2, a3, a4 = scratch[0], scratch[1], scratch[2], scratch[3]
    v2, v3, v4, qs, vs = scratch[4], scratch[5], scratch[6], scratch[7], scratch[8]
    work = scratch[9:12]
    half, sixth = 0.5 * h, h / 6.0
    for _ in range(substeps):
        acceleration(a, y, inertia, damping, g, hip, q, qd, u, a1, m, work)
        _axpy(qd, half, a1, v2)
        _axpy(q, half, qd, qs)
        acceleration(a, y, inertia, damping, g, hip, qs, v2, u, a2, m, work)
        _axpy(qd, half, a2, v3)
        _axpy(q, half, v2, qs)
        acceleration(a, y, inertia, damping, g, hip, qs, v3, u, a3, m, work)
        _axpy(qd, h, a3, v4)
        _axpy(q, h, v3, qs)
        acceleration(a, y, inertia, damping, g, hip, qs, v4, u, a4, m, work)
        for i in range(NQ):
            vs[i] = qd[i] + sixth * (a1[i] + a4[i] + 2.0 * (a2[i] + a3[i]))
            q[i] = q[i] + sixth * (qd[i] + v4[i] + 2.0 * (v2[i] + v3[i]))
            qd[i] = vs[i]


@njit(cache=True, error_model="numpy")
def _step(
    a: np.ndarray,
    y: np.ndarray,
    inertia: np.ndarray,
    damping: np.ndarray,
    g: float,
    leg_m: float,
    offset: np.ndarray,
    x: np.ndarray,
    u: np.ndarray,
    hip_force_x_n: float,
    h: float,
    substeps: int,
) -> np.ndarray:
    q, qd = np.empty(NQ), np.empty(NQ)
    # q = D^-1 (x_q - o), qd = D^-1 x_v: running sums (D^-1 is lower-triangular ones).
    sq, sv = 0.0, 0.0
    for k in range(NQ):
        sq += x[k] - offset[k]
        sv += x[NQ + k]
        q[k], qd[k] = sq, sv
    scratch = np.empty((12, NQ))
    m = np.empty((NQ, NQ))
    rk4(a, y, inertia, damping, g, -leg_m * hip_force_x_n, q, qd, u, h, substeps, scratch, m)
    out = np.empty(2 * NQ)
    out[0], out[NQ] = q[0] + offset[0], qd[0]
    for k in range(1, NQ):  # D q + o: differences of consecutive angles
        out[k] = q[k] - q[k - 1] + offset[k]
        out[NQ + k] = qd[k] - qd[k - 1]
    return out


def step(
    t: KernelTables, x: np.ndarray, u: np.ndarray, hip_force_x_n: float, h: float, steps: int
) -> np.ndarray:
    """``steps`` RK4 steps of ``h`` from the plant's state ``x`` (relative coordinates)."""
    return _step(
        t.a, t.y, t.inertia, t.damping, t.g, t.leg_m, t.offset, x, u, hip_force_x_n, h, steps
    )
