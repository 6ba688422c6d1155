"""walker9's dynamics for one state, compiled (numba), and the two steps the plant integrates with.

The dynamics are ``Walker9Batch.acceleration`` (Kane's equations of the planar chain, see
``walker9_batch``) for one state, written out in loops over the same tables (segment vectors,
paths, chain masks, masses and the rotational inertia matrix, taken from a ``Walker9Batch``
so that the geometry has one definition), with the contact law of ``contact.contact_force``,
the passive moments of ``passive_joint_moments`` and the fore-aft hip force at the trunk's
centre of mass. ``exo_plant/test/test_walker9_kernel.py`` checks it against Pinocchio.

Two steps of ``xdot = f(x)``, ``x = [q, qd]``, with the input held over the step:

* ``rk4``: the reference scheme (``exo_plant.integrators.rk4_step``), four evaluations.
* ``rosenbrock``: the two-stage Rosenbrock-W method ROS2 of Verwer, Spee, Blom & Hundsdorfer
  (1999, SIAM J. Sci. Comput. 20(4), 1456-1480), ``gamma = 1 + 1/sqrt(2)``::

      (I - gamma h W) k1 = f(x_n)
      (I - gamma h W) k2 = f(x_n + h k1) - 2 k1
      x_{n+1} = x_n + h (3/2 k1 + 1/2 k2)

  A W-method is second order for ANY matrix ``W``, and L-stable when ``W`` is the exact Jacobian;
  here ``W`` holds the stiff part of it only: the contact law's partials at the ten points
  (``contact.contact_partials``; normal stiffness ``3 k d^2 + 1``, damping, and friction's
  ``mu Fy / 2 v0`` near zero slip, which sets walker9's fastest eigenvalue, -1.14e4 1/s) and
  the passive joints' stiffness and damping, mapped to the coordinates as
  ``tau_q = sum J^T F_p J``, ``tau_v = sum J^T F_v J``, with the mass matrix frozen at ``x_n``
  (``W = [[0, I], [M^-1 tau_q, M^-1 tau_v]]``). The terms of the exact Jacobian it leaves out
  (the derivatives of ``M``, of the velocity products and of the Jacobians' own dependence on
  ``q``) are slow, so they cost accuracy, not stability: the step is stable at 1 ms in stance,
  where RK4 needs 0.2 ms. With ``x = [q, v]`` the 18 x 18 system reduces to one 9 x 9 solve per
  stage: ``(M - gamma h tau_v - gamma^2 h^2 tau_q) k_v = M r_v + gamma h tau_q r_q``,
  ``k_q = r_q + gamma h k_v``. Two dynamics evaluations and one LU factorization per step.

  Accuracy, measured 2026-12-23 against RK4 at 20 substeps (converged to 2e-4 rad) over one gait
  cycle: at 0.25 ms (4 substeps, walker9's default) within 1.2e-4 rad under the periodic LQR and
  4.3e-4 rad under PD, where RK4 at 5 substeps is within 6.4e-3 and 1.2e-2 rad; at 0.5 ms within
  4.7e-4 and 1.4e-3 rad and at 1 ms within 2.1e-3 and 8.1e-3 rad, but then a hard push (the
  golden ``step`` case) takes another branch of its thrashing walk (docs/models/walker9.md).

Tables are the arrays of ``kernel_tables``; every function is allocation-light and has no
Python per call once compiled (``cache=True``: compiled once per machine).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from exo_plant.models.small_linalg import cholesky_solve as _cholesky_solve
from exo_plant.models.walker9 import Walker9Params
from exo_plant.models.walker9_batch import Walker9Batch

NQ = 9
NX = 2 * NQ
_N_BODIES = 7
_N_POINTS = 17  # 7 centres of mass, then the 10 contact points
_N_CONTACT = 10
_N_VEC = 15
ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


class KernelTables(NamedTuple):
    """The numbers the compiled functions read; built once per model by ``kernel_tables``.

    ``vec_local``: local segment vectors ``(2, 15)``; ``mass`` (7); ``m_rot`` (9, 9);
    ``consts``: gravity, the contact law's k, b, mu, v0, the passive law's k1, k2, b, and the
    flags passive, contact (1.0 or 0.0); ``lower``, ``upper`` (6) the passive ranges. The
    chain's structure, which no parameter changes, is the module's constants (``_structure``).
    """

    vec_local: np.ndarray
    mass: np.ndarray
    m_rot: np.ndarray
    consts: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


def _sparse_rows(dense: np.ndarray, width: int, first: tuple[int, ...] = ()) -> np.ndarray:
    """Each row's nonzero columns (after ``first``), padded with -1 to ``width``."""
    out = np.full((dense.shape[0], width), -1, dtype=np.int64)
    for r, row in enumerate(dense):
        cols = [*first, *np.flatnonzero(row).tolist()]
        out[r, : len(cols)] = cols
    return out


def kernel_tables(
    params: Walker9Params, passive: bool = True, contact: bool = True
) -> KernelTables:
    """The kernel's tables for a walker (``Walker9Batch``'s geometry, the YAML's constants)."""
    b = Walker9Batch(params, passive, contact)
    c, pp = params.contact, params.passive
    consts = np.array(
        [
            params.gravity_m_s2,
            c.stiffness_n_m3,
            c.damping_s_m,
            c.friction_mu,
            c.velocity_v0_m_s,
            pp.k1_n_m_rad,
            pp.k2_n_m_rad2,
            pp.b_n_m_s_rad,
            1.0 if passive else 0.0,
            1.0 if contact else 0.0,
        ]
    )
    lower, upper = pp.limits_rad()
    return KernelTables(
        np.ascontiguousarray(b._vec_local),
        np.ascontiguousarray(b._mass),
        np.ascontiguousarray(b._m_rot),
        consts,
        np.ascontiguousarray(lower),
        np.ascontiguousarray(upper),
    )


def _structure(b: Walker9Batch) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The chain's structure: ``Walker9Batch`` builds it from the segment tree, no parameter.

    ``vec_seg`` (15) the segment of each vector; ``chain`` (7, 7) coordinate ``q[2 + i]`` ->
    segment; ``path_index`` (24, 3) the vectors summed to each point and joint origin
    (``Walker9Batch``'s paths, -1: none); ``columns`` (17, 6) the coordinates each point's
    Jacobian has (``0, 1`` and its chain, from ``Walker9Batch``'s mask; -1: none).
    """
    return (
        np.ascontiguousarray(b._vec_seg, dtype=np.int64),
        np.ascontiguousarray(b._chain),
        _sparse_rows(b._paths, 3),
        _sparse_rows(b._mask, 6, (0, 1)),
    )


# The structure as module constants: numba compiles a global array into the code as constants,
# so the loops over paths and Jacobian columns have known bounds and indices (a Rosenbrock step
# about 10 % faster than with the same tables passed in, docs/results/2026-12-24.md).
_VEC_SEG, _CHAIN, _PATHS, _COLUMNS = _structure(Walker9Batch(Walker9Params.from_yaml()))


# Rows of the scratch array ``ws`` (``scratch()``): per segment (angle, rate), (cos, sin); the
# 15 turned vectors; the 9 joint origins; the 17 bias accelerations.
_WS_SEG, _WS_TRIG, _WS_VEC, _WS_ORIGIN, _WS_BIAS = 0, 7, 14, 29, 38
_WS_ROWS = 55


@njit(cache=True, error_model="numpy")
def scratch() -> np.ndarray:
    """The work array the dynamics write into (so that a step allocates it once)."""
    return np.zeros((_WS_ROWS, 2))


@njit(cache=True, error_model="numpy")
def _kinematics(
    t: KernelTables,
    q: np.ndarray,
    qd: np.ndarray,
    pos: np.ndarray,
    jac: np.ndarray,
    ws: np.ndarray,
) -> None:
    """Positions (17, 2), Jacobians (17, 2, 9) and, in ``ws``, the bias accelerations (17, 2)."""
    for s in range(7):
        ws[_WS_SEG + s, 0] = 0.0
        ws[_WS_SEG + s, 1] = 0.0
    for i in range(7):
        for s in range(7):
            if _CHAIN[i, s] != 0.0:
                ws[_WS_SEG + s, 0] += q[2 + i]
                ws[_WS_SEG + s, 1] += qd[2 + i]
    for s in range(7):
        ws[_WS_TRIG + s, 0] = math.cos(ws[_WS_SEG + s, 0])
        ws[_WS_TRIG + s, 1] = math.sin(ws[_WS_SEG + s, 0])
    for v in range(_N_VEC):
        s = _VEC_SEG[v]
        c, sn = ws[_WS_TRIG + s, 0], ws[_WS_TRIG + s, 1]
        lx, ly = t.vec_local[0, v], t.vec_local[1, v]
        ws[_WS_VEC + v, 0] = lx * c - ly * sn
        ws[_WS_VEC + v, 1] = lx * sn + ly * c
    n_rows = _PATHS.shape[0]
    for p in range(n_rows):
        px, py, bx, by = q[0], q[1], 0.0, 0.0
        for c in range(_PATHS.shape[1]):
            v = _PATHS[p, c]
            if v < 0:
                break
            vx, vy = ws[_WS_VEC + v, 0], ws[_WS_VEC + v, 1]
            rate = ws[_WS_SEG + _VEC_SEG[v], 1]
            px += vx
            py += vy
            bx -= rate * rate * vx
            by -= rate * rate * vy
        if p < _N_POINTS:
            pos[p, 0], pos[p, 1] = px, py
            ws[_WS_BIAS + p, 0], ws[_WS_BIAS + p, 1] = bx, by
        else:
            ws[_WS_ORIGIN + p - _N_POINTS + 2, 0] = px
            ws[_WS_ORIGIN + p - _N_POINTS + 2, 1] = py
    jac[:, :, :] = 0.0
    for p in range(_N_POINTS):
        jac[p, 0, 0] = 1.0
        jac[p, 1, 1] = 1.0
        for c in range(2, _COLUMNS.shape[1]):
            j = _COLUMNS[p, c]
            if j < 0:
                break
            jac[p, 0, j] = ws[_WS_ORIGIN + j, 1] - pos[p, 1]
            jac[p, 1, j] = pos[p, 0] - ws[_WS_ORIGIN + j, 0]


@njit(cache=True, error_model="numpy")
def _point_velocity(
    t: KernelTables, p: int, jac: np.ndarray, qd: np.ndarray
) -> tuple[float, float]:
    """World velocity ``J_p qd`` of point ``p`` (its Jacobian's columns only)."""
    xd, yd = 0.0, 0.0
    for cj in range(_COLUMNS.shape[1]):
        j = _COLUMNS[p, cj]
        if j < 0:
            break
        xd += jac[p, 0, j] * qd[j]
        yd += jac[p, 1, j] * qd[j]
    return xd, yd


@njit(cache=True, error_model="numpy")
def _mass_and_forces(
    t: KernelTables,
    q: np.ndarray,
    qd: np.ndarray,
    u: np.ndarray,
    hip_force_x_n: float,
    mass: np.ndarray,
    rhs: np.ndarray,
    pos: np.ndarray,
    jac: np.ndarray,
    ws: np.ndarray,
    tau_q: np.ndarray,
    tau_v: np.ndarray,
    partials: bool,
) -> None:
    """``M`` (9, 9) and the generalized forces ``rhs`` (9) with ``M qdd = rhs``; fills pos, jac.

    ``partials``: also the stiff part of the forces' Jacobian into ``tau_q``, ``tau_v`` (9, 9):
    per contact point ``J^T F_p J`` and ``J^T F_v J`` with ``F_p = [[0, dFx/dy], [0, dFy/dy]]``
    and ``F_v = [[dFx/dxd, dFx/dyd], [0, dFy/dyd]]`` (``contact.contact_partials``), then the
    passive moments' diagonal stiffness and ``-B``; computed in the same pass as the forces.
    """
    _kinematics(t, q, qd, pos, jac, ws)
    bias = ws[_WS_BIAS:]
    g = t.consts[0]
    for i in range(NQ):
        for j in range(NQ):
            mass[i, j] = t.m_rot[i, j]
        rhs[i] = 0.0
    width = _COLUMNS.shape[1]
    for b in range(_N_BODIES):
        m = t.mass[b]
        wx, wy = -bias[b, 0] * m, (-g - bias[b, 1]) * m
        for ci in range(width):
            i = _COLUMNS[b, ci]
            if i < 0:
                break
            ji0, ji1 = jac[b, 0, i], jac[b, 1, i]
            rhs[i] += ji0 * wx + ji1 * wy
            for cj in range(ci, width):
                j = _COLUMNS[b, cj]
                if j < 0:
                    break
                mass[i, j] += m * (ji0 * jac[b, 0, j] + ji1 * jac[b, 1, j])
    for i in range(NQ):
        for j in range(i + 1, NQ):
            mass[j, i] = mass[i, j]
    for i in range(6):
        rhs[3 + i] += u[i]
    if t.consts[8] != 0.0:
        k1, k2, bp = t.consts[5], t.consts[6], t.consts[7]
        for i in range(6):
            th = q[3 + i]
            over = max(th - t.upper[i], 0.0)
            under = min(th - t.lower[i], 0.0)
            rhs[3 + i] += -k1 * th - bp * qd[3 + i] - k2 * (over * over - under * under)
    if partials:
        tau_q[:, :] = 0.0
        tau_v[:, :] = 0.0
    k, bc, mu, v0 = t.consts[1], t.consts[2], t.consts[3], t.consts[4]
    use_contact = t.consts[9] != 0.0
    for c in range(_N_CONTACT):
        p = _N_BODIES + c
        fx, fy = 0.0, 0.0
        if use_contact:
            xd, yd = _point_velocity(t, p, jac, qd)
            y = pos[p, 1]
            d = 0.5 * (abs(y) - y)
            spring = k * d * d * d - y
            damping = 1.0 - bc * yd
            fy = spring * damping
            s = math.tanh(xd / (2.0 * v0))
            fx = -mu * fy * s
            if partials:
                dfy_dy = -(3.0 * k * d * d + 1.0) * damping
                dfy_dyd = -bc * spring
                dfx_dy = -mu * s * dfy_dy
                dfx_dxd = -mu * fy * (1.0 - s * s) / (2.0 * v0)
                dfx_dyd = -mu * s * dfy_dyd
                for ci in range(width):
                    i = _COLUMNS[p, ci]
                    if i < 0:
                        break
                    jx, jy = jac[p, 0, i], jac[p, 1, i]
                    for cj in range(width):
                        j = _COLUMNS[p, cj]
                        if j < 0:
                            break
                        ax, ay = jac[p, 0, j], jac[p, 1, j]
                        tau_q[i, j] += (jx * dfx_dy + jy * dfy_dy) * ay
                        tau_v[i, j] += jx * (dfx_dxd * ax + dfx_dyd * ay) + jy * dfy_dyd * ay
        if c == 0:
            fx += hip_force_x_n
        for cj in range(width):
            j = _COLUMNS[p, cj]
            if j < 0:
                break
            rhs[j] += jac[p, 0, j] * fx + jac[p, 1, j] * fy
    if partials and t.consts[8] != 0.0:
        k1, k2, bp = t.consts[5], t.consts[6], t.consts[7]
        for i in range(6):
            th = q[3 + i]
            over = max(th - t.upper[i], 0.0)
            under = min(th - t.lower[i], 0.0)
            tau_q[3 + i, 3 + i] += -k1 - 2.0 * k2 * (over - under)
            tau_v[3 + i, 3 + i] -= bp


@njit(cache=True, error_model="numpy")
def _lu_factor(a: np.ndarray, piv: np.ndarray) -> None:
    """LU with partial pivoting in place (``piv[i]``: the row swapped with ``i``)."""
    n = a.shape[0]
    for k in range(n):
        best, row = abs(a[k, k]), k
        for i in range(k + 1, n):
            if abs(a[i, k]) > best:
                best, row = abs(a[i, k]), i
        piv[k] = row
        if row != k:
            for j in range(n):
                a[k, j], a[row, j] = a[row, j], a[k, j]
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            f = a[i, k]
            for j in range(k + 1, n):
                a[i, j] -= f * a[k, j]


@njit(cache=True, error_model="numpy")
def _lu_solve(lu: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve in place with the factor of ``_lu_factor``."""
    n = lu.shape[0]
    for k in range(n):
        r = piv[k]
        if r != k:
            b[k], b[r] = b[r], b[k]
    for i in range(n):
        v = b[i]
        for k in range(i):
            v -= lu[i, k] * b[k]
        b[i] = v
    for i in range(n - 1, -1, -1):
        v = b[i]
        for k in range(i + 1, n):
            v -= lu[i, k] * b[k]
        b[i] = v / lu[i, i]


@njit(cache=True, error_model="numpy")
def acceleration(
    t: KernelTables, q: np.ndarray, qd: np.ndarray, u: np.ndarray, hip_force_x_n: float
) -> np.ndarray:
    """``qdd`` (9) for the six joint torques ``u`` and the fore-aft hip force, N."""
    out = np.empty(NQ)
    _acceleration(t, q, qd, u, hip_force_x_n, out, scratch())
    return out


@njit(cache=True, error_model="numpy")
def _acceleration(
    t: KernelTables,
    q: np.ndarray,
    qd: np.ndarray,
    u: np.ndarray,
    hip_force_x_n: float,
    out: np.ndarray,
    ws: np.ndarray,
) -> None:
    mass = np.empty((NQ, NQ))
    rhs = np.empty(NQ)
    pos = np.empty((_N_POINTS, 2))
    jac = np.empty((_N_POINTS, 2, NQ))
    _mass_and_forces(t, q, qd, u, hip_force_x_n, mass, rhs, pos, jac, ws, mass, mass, False)
    _cholesky_solve(mass, rhs, out)


@njit(cache=True, error_model="numpy")
def _rate(
    t: KernelTables, x: np.ndarray, u: np.ndarray, hip: float, out: np.ndarray, ws: np.ndarray
) -> None:
    out[:NQ] = x[NQ:]
    _acceleration(t, x[:NQ], x[NQ:], u, hip, out[NQ:], ws)


@njit(cache=True, error_model="numpy")
def rk4(
    t: KernelTables, x: np.ndarray, u: np.ndarray, hip: float, h: float, steps: int
) -> np.ndarray:
    """``steps`` classical RK4 steps of ``h`` (``integrators.rk4_step``'s scheme)."""
    x = x.copy()
    k1, k2, k3, k4, s = np.empty(NX), np.empty(NX), np.empty(NX), np.empty(NX), np.empty(NX)
    ws = scratch()
    for _ in range(steps):
        _rate(t, x, u, hip, k1, ws)
        for i in range(NX):
            s[i] = x[i] + 0.5 * h * k1[i]
        _rate(t, s, u, hip, k2, ws)
        for i in range(NX):
            s[i] = x[i] + 0.5 * h * k2[i]
        _rate(t, s, u, hip, k3, ws)
        for i in range(NX):
            s[i] = x[i] + h * k3[i]
        _rate(t, s, u, hip, k4, ws)
        for i in range(NX):
            x[i] = x[i] + (h / 6.0) * (k1[i] + k4[i] + 2.0 * (k2[i] + k3[i]))
    return x


@njit(cache=True, error_model="numpy")
def rosenbrock(
    t: KernelTables, x: np.ndarray, u: np.ndarray, hip: float, h: float, steps: int
) -> np.ndarray:
    """``steps`` ROS2 steps of ``h`` (the module's scheme and its Jacobian's stiff part)."""
    x = x.copy()
    # Few allocations per call (each costs about 0.1 us): views of three work arrays.
    matrices = np.empty((5, NQ, NQ))
    mass, m2, tau_q, tau_v, lu = matrices[0], matrices[1], matrices[2], matrices[3], matrices[4]
    vectors = np.empty((7, NQ))
    rhs, k1q, k1v, k2q, k2v, rv, a2 = (
        vectors[0], vectors[1], vectors[2], vectors[3], vectors[4], vectors[5], vectors[6]
    )  # fmt: skip
    x2 = np.empty(NX)
    pos = np.empty((_N_POINTS, 2))
    jac = np.empty((_N_POINTS, 2, NQ))
    piv = np.empty(NQ, dtype=np.int64)
    ws = scratch()
    gh = ROS2_GAMMA * h
    for _ in range(steps):
        q, v = x[:NQ], x[NQ:]
        _mass_and_forces(t, q, v, u, hip, mass, rhs, pos, jac, ws, tau_q, tau_v, True)
        for i in range(NQ):
            for j in range(NQ):
                lu[i, j] = mass[i, j] - gh * tau_v[i, j] - gh * gh * tau_q[i, j]
        _lu_factor(lu, piv)
        # Stage 1: r = f(x_n) = [v, M^-1 rhs], so M r_v = rhs.
        for i in range(NQ):
            acc = rhs[i]
            for j in range(NQ):
                acc += gh * tau_q[i, j] * v[j]
            k1v[i] = acc
        _lu_solve(lu, piv, k1v)
        for i in range(NQ):
            k1q[i] = v[i] + gh * k1v[i]
        # Stage 2: r = f(x_n + h k1) - 2 k1.
        for i in range(NQ):
            x2[i] = x[i] + h * k1q[i]
            x2[NQ + i] = x[NQ + i] + h * k1v[i]
        _mass_and_forces(t, x2[:NQ], x2[NQ:], u, hip, m2, rhs, pos, jac, ws, tau_q, tau_v, False)
        _cholesky_solve(m2, rhs, a2)
        for i in range(NQ):
            rv[i] = a2[i] - 2.0 * k1v[i]
        for i in range(NQ):
            rq = x2[NQ + i] - 2.0 * k1q[i]
            k2q[i] = rq  # r_q, until k_v is known
        for i in range(NQ):
            acc = 0.0
            for j in range(NQ):
                acc += mass[i, j] * rv[j] + gh * tau_q[i, j] * k2q[j]
            k2v[i] = acc
        _lu_solve(lu, piv, k2v)
        for i in range(NQ):
            k2q[i] = k2q[i] + gh * k2v[i]
        for i in range(NQ):
            x[i] = x[i] + h * (1.5 * k1q[i] + 0.5 * k2q[i])
            x[NQ + i] = x[NQ + i] + h * (1.5 * k1v[i] + 0.5 * k2v[i])
    return x


@njit(cache=True, error_model="numpy")
def step(
    t: KernelTables, method: int, x: np.ndarray, u: np.ndarray, hip: float, h: float, steps: int
) -> np.ndarray:
    """``steps`` steps of ``h`` by ``INTEGRATORS[method]``."""
    if method == 0:
        return rk4(t, x, u, hip, h, steps)
    return rosenbrock(t, x, u, hip, h, steps)
