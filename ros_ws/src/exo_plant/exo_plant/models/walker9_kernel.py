"""walker9's dynamics for one state, compiled (numba), and the two steps the plant integrates with.

The dynamics are ``Walker9Batch.acceleration`` (Kane's equations of the planar chain, see
``walker9_batch``) for one state: ``walker9_dynamics``, straight-line code that
``walker9_codegen`` writes from ``Walker9Batch``'s structure (which coordinates move which
point), reading the geometry's numbers (segment vectors, masses, the rotational inertia matrix)
from the ``KernelTables`` so that the geometry has one definition, with the contact law of
``contact.contact_force``, the passive moments of ``passive_joint_moments`` and the fore-aft hip
force at the trunk's centre of mass. ``exo_plant/test/test_walker9_kernel.py`` checks it
against Pinocchio.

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

Tables are the arrays of ``kernel_tables``; a run's loop keeps one ``Work`` (``work()``) and
steps it in place (``step_in_place``), allocating nothing per step; no function has Python per
call once compiled (``cache=True``: compiled once per machine). The 9 x 9 solves are
``small_linalg``'s, compiled for ``NQ``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from exo_plant.models.small_linalg import cholesky_solve, lu_factor, lu_solve
from exo_plant.models.walker9 import Walker9Params
from exo_plant.models.walker9_batch import Walker9Batch
from exo_plant.models.walker9_dynamics import mass_and_forces

NQ = 9
NX = 2 * NQ
ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


class KernelTables(NamedTuple):
    """The numbers the compiled functions read; built once per model by ``kernel_tables``.

    ``vec_local``: local segment vectors ``(2, 15)``; ``mass`` (7); ``m_rot`` (9, 9);
    ``consts``: gravity, the contact law's k, b, mu, v0, the passive law's k1, k2, b, and the
    flags passive, contact (1.0 or 0.0); ``lower``, ``upper`` (6) the passive ranges. The
    chain's structure, which no parameter changes, is written into ``walker9_dynamics``.
    """

    vec_local: np.ndarray
    mass: np.ndarray
    m_rot: np.ndarray
    consts: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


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


class Work(NamedTuple):
    """The arrays a step writes into, made once per run (``work()``): a step allocates nothing.

    ``x`` (18) is the state being stepped, in place. The Rosenbrock step's matrices: ``mass``
    at ``x_n``, ``mass2`` at the second stage, ``tau_q``, ``tau_v`` and the factor ``lu``
    (9, 9), ``piv``; its vectors (9) and ``x2``, the second stage's state; RK4's stages ``k1``
    to ``k4`` and ``s`` (18); the dynamics' ``rhs``.
    """

    x: np.ndarray
    x2: np.ndarray
    mass: np.ndarray
    mass2: np.ndarray
    tau_q: np.ndarray
    tau_v: np.ndarray
    lu: np.ndarray
    piv: np.ndarray
    rhs: np.ndarray
    k1q: np.ndarray
    k1v: np.ndarray
    k2q: np.ndarray
    k2v: np.ndarray
    rv: np.ndarray
    a2: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    s: np.ndarray


@njit(cache=True, error_model="numpy")
def work() -> Work:
    """A ``Work`` for one run (its ``x`` zero until the caller sets it)."""
    return Work(
        np.zeros(NX),
        np.zeros(NX),
        np.zeros((NQ, NQ)),
        np.zeros((NQ, NQ)),
        np.zeros((NQ, NQ)),
        np.zeros((NQ, NQ)),
        np.zeros((NQ, NQ)),
        np.zeros(NQ, dtype=np.int64),
        np.zeros(NQ),
        np.zeros(NQ),
        np.zeros(NQ),
        np.zeros(NQ),
        np.zeros(NQ),
        np.zeros(NQ),
        np.zeros(NQ),
        np.zeros(NX),
        np.zeros(NX),
        np.zeros(NX),
        np.zeros(NX),
        np.zeros(NX),
    )


@njit(cache=True, error_model="numpy")
def acceleration(
    t: KernelTables, q: np.ndarray, qd: np.ndarray, u: np.ndarray, hip_force_x_n: float
) -> np.ndarray:
    """``qdd`` (9) for the six joint torques ``u`` and the fore-aft hip force, N."""
    w = work()
    w.x[:NQ] = q
    w.x[NQ:] = qd
    _rate(t, w.x, u, hip_force_x_n, w.k1, w)
    return w.k1[NQ:].copy()


@njit(cache=True, error_model="numpy")
def _rate(
    t: KernelTables, x: np.ndarray, u: np.ndarray, hip: float, out: np.ndarray, w: Work
) -> None:
    """``out = f(x) = [qd, M^-1 rhs]`` (18), with ``w``'s ``mass`` and ``rhs``."""
    for i in range(NQ):
        out[i] = x[NQ + i]
    mass_and_forces(t, x, u, hip, w.mass, w.rhs, w.tau_q, w.tau_v, False)
    cholesky_solve(w.mass, w.rhs, out[NQ:], NQ)


@njit(cache=True, error_model="numpy")
def _rk4(t: KernelTables, w: Work, u: np.ndarray, hip: float, h: float, steps: int) -> None:
    """``steps`` classical RK4 steps of ``h`` of ``w.x`` in place (``integrators.rk4_step``)."""
    x, k1, k2, k3, k4, s = w.x, w.k1, w.k2, w.k3, w.k4, w.s
    for _ in range(steps):
        _rate(t, x, u, hip, k1, w)
        for i in range(NX):
            s[i] = x[i] + 0.5 * h * k1[i]
        _rate(t, s, u, hip, k2, w)
        for i in range(NX):
            s[i] = x[i] + 0.5 * h * k2[i]
        _rate(t, s, u, hip, k3, w)
        for i in range(NX):
            s[i] = x[i] + h * k3[i]
        _rate(t, s, u, hip, k4, w)
        for i in range(NX):
            x[i] = x[i] + (h / 6.0) * (k1[i] + k4[i] + 2.0 * (k2[i] + k3[i]))


@njit(cache=True, error_model="numpy")
def _rosenbrock(t: KernelTables, w: Work, u: np.ndarray, hip: float, h: float, steps: int) -> None:
    """``steps`` ROS2 steps of ``h`` of ``w.x`` in place (the module's scheme, the stiff ``W``)."""
    x, x2, mass, m2, tau_q, tau_v, lu = w.x, w.x2, w.mass, w.mass2, w.tau_q, w.tau_v, w.lu
    rhs, k1q, k1v, k2q, k2v, rv, a2 = w.rhs, w.k1q, w.k1v, w.k2q, w.k2v, w.rv, w.a2
    piv = w.piv
    gh = ROS2_GAMMA * h
    for _ in range(steps):
        mass_and_forces(t, x, u, hip, mass, rhs, tau_q, tau_v, True)
        for i in range(NQ):
            for j in range(NQ):
                lu[i, j] = mass[i, j] - gh * tau_v[i, j] - gh * gh * tau_q[i, j]
        lu_factor(lu, piv, NQ)
        # Stage 1: r = f(x_n) = [v, M^-1 rhs], so M r_v = rhs.
        for i in range(NQ):
            acc = rhs[i]
            for j in range(NQ):
                acc += gh * tau_q[i, j] * x[NQ + j]
            k1v[i] = acc
        lu_solve(lu, piv, k1v, NQ)
        for i in range(NQ):
            k1q[i] = x[NQ + i] + gh * k1v[i]
        # Stage 2: r = f(x_n + h k1) - 2 k1.
        for i in range(NQ):
            x2[i] = x[i] + h * k1q[i]
            x2[NQ + i] = x[NQ + i] + h * k1v[i]
        mass_and_forces(t, x2, u, hip, m2, rhs, tau_q, tau_v, False)
        cholesky_solve(m2, rhs, a2, NQ)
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
        lu_solve(lu, piv, k2v, NQ)
        for i in range(NQ):
            k2q[i] = k2q[i] + gh * k2v[i]
        for i in range(NQ):
            x[i] = x[i] + h * (1.5 * k1q[i] + 0.5 * k2q[i])
            x[NQ + i] = x[NQ + i] + h * (1.5 * k1v[i] + 0.5 * k2v[i])


@njit(cache=True, error_model="numpy")
def step_in_place(
    t: KernelTables, method: int, w: Work, u: np.ndarray, hip: float, h: float, steps: int
) -> None:
    """``steps`` steps of ``h`` of ``w.x`` by ``INTEGRATORS[method]``, in place (a run's loop)."""
    if method == 0:
        _rk4(t, w, u, hip, h, steps)
    else:
        _rosenbrock(t, w, u, hip, h, steps)


@njit(cache=True, error_model="numpy")
def step(
    t: KernelTables, method: int, x: np.ndarray, u: np.ndarray, hip: float, h: float, steps: int
) -> np.ndarray:
    """``steps`` steps of ``h`` from ``x`` by ``INTEGRATORS[method]`` (a new array).

    It makes its ``Work`` inside (about 1 us): passing one in from Python would cost more, as
    numba types each of its twenty arrays at every call (6.3 against 4.1 us a call, measured).
    """
    w = work()
    w.x[:] = x
    step_in_place(t, method, w, u, hip, h, steps)
    return w.x
