"""Closed-form ``ssp4`` dynamics vectorized over many scenarios at once (the tuner's fast path).

Pinocchio (``ssp4.py``) stays the reference model; this module exists because a Python loop pays
about a microsecond per call whatever the call does, so one scenario at a time cannot run much
faster than ~20x real time at 1 kHz. Here one numpy call advances every scenario of a batch.

Derivation (absolute angles make the planar chain simple): every centre of mass is
``p_i = sum_j R(q_j) w_ij`` with constant lever vectors ``w_ij`` (zero when body ``i`` does not
hang below segment ``j``). With ``R' = R J`` and ``J^T R J = R``, Lagrange's equations give

    M_kj = A_kj cos(q_j - q_k) + B_kj sin(q_j - q_k) + delta_kj I_k
    h_k  = -sum_j (A_kj sin(q_j - q_k) - B_kj cos(q_j - q_k)) qd_j^2 + g (R(q_k) J G_k)_y + c_k qd_k

with ``A_kj = sum_i m_i w_ik . w_ij``, ``B_kj = sum_i m_i w_ik^T J w_ij``, ``G_k = sum_i m_i w_ik``
and ``I_k`` the rotational inertia turning with ``q_k``. For ``ssp4`` every lever is vertical in its
segment frame, so ``B = 0`` and the gravity term is ``-g Y_k sin(q_k)`` with ``G_k = (0, Y_k)``.
``exo_sim/test/test_batch.py`` checks M, h and the accelerations against Pinocchio.
"""

from __future__ import annotations

import numpy as np

from exo_core.units import FloatArray
from exo_plant.models.ssp4 import Ssp4Params


class Ssp4Batch:
    """``qdd`` for a batch of states: arrays of shape ``(batch, 4)``; one parameter set."""

    def __init__(self, params: Ssp4Params | None = None) -> None:
        p = params if params is not None else Ssp4Params()
        leg = p.l_shank_m + p.l_thigh_m
        # Vertical lever y_ij of each body's centre of mass along coordinate j (segment frame).
        bodies = [  # (mass, levers along phi, theta1, theta2, thetaA, own rotational inertia)
            (p.m_shank_kg, (p.l_shank_m / 2, 0, 0, 0), p.m_shank_kg * p.l_shank_m**2 / 12, 0),
            (
                p.m_thigh_kg,
                (p.l_shank_m + p.l_thigh_m / 2, 0, 0, 0),
                p.m_thigh_kg * p.l_thigh_m**2 / 12,
                0,
            ),
            (p.m_upper_body_kg, (leg, 0, 0, 0), 0.0, 0),
            (p.m_thigh_kg, (leg, -p.l_thigh_m / 2, 0, 0), p.m_thigh_kg * p.l_thigh_m**2 / 12, 1),
            (
                p.m_shank_kg,
                (leg, -p.l_thigh_m, -p.l_shank_m / 2, 0),
                p.m_shank_kg * p.l_shank_m**2 / 12,
                2,
            ),
            (
                p.m_foot_kg,
                (leg, -p.l_thigh_m, -p.l_shank_m, -p.l_foot_m / 2),
                p.m_foot_kg * p.l_foot_m**2 / 12,
                3,
            ),
        ]
        self.a = np.zeros((4, 4))
        self.y = np.zeros(4)
        self.inertia = np.zeros(4)
        for mass, levers, izz, segment in bodies:
            w = np.array(levers, dtype=float)
            self.a += mass * np.outer(w, w)
            self.y += mass * w
            self.inertia[segment] += izz
        self.damping = np.array(p.damping_n_m_s, dtype=float)
        self.g = p.gravity_m_s2
        self.leg_m = leg
        self._diag = np.diag(self.inertia)

    def _trig(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``cos(q_j - q_k)`` and ``sin(q_j - q_k)`` as ``[b, k, j]``, two trig calls per angle."""
        c, s = np.cos(q), np.sin(q)
        cos_d = (
            c[:, :, np.newaxis] * c[:, np.newaxis, :] + s[:, :, np.newaxis] * s[:, np.newaxis, :]
        )
        sin_d = (
            s[:, np.newaxis, :] * c[:, :, np.newaxis] - c[:, np.newaxis, :] * s[:, :, np.newaxis]
        )
        return cos_d, sin_d

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """``M(q)``, shape ``(batch, 4, 4)``."""
        cos_d, _ = self._trig(q)
        return np.asarray(self.a * cos_d + self._diag)

    def bias(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``h(q, qd)``: velocity products, gravity and damping, shape ``(batch, 4)``."""
        _, sin_d = self._trig(q)
        centripetal = ((self.a * sin_d) @ (qd * qd)[:, :, np.newaxis])[:, :, 0]
        return np.asarray(-centripetal - self.g * self.y * np.sin(q) + self.damping * qd)

    def acceleration(
        self, q: FloatArray, qd: FloatArray, u: FloatArray, hip_force_x_n: FloatArray | None = None
    ) -> FloatArray:
        """Forward dynamics of every scenario; ``hip_force_x_n`` has shape ``(batch,)``."""
        c, s = np.cos(q), np.sin(q)
        cc = c[:, :, np.newaxis] * c[:, np.newaxis, :]
        ss = s[:, :, np.newaxis] * s[:, np.newaxis, :]
        sc = s[:, np.newaxis, :] * c[:, :, np.newaxis]  # [b, k, j] = sin(q_j) cos(q_k)
        m = self.a * (cc + ss) + self._diag
        sin_d = sc - np.swapaxes(sc, 1, 2)
        rhs = (
            u
            + ((self.a * sin_d) @ (qd * qd)[:, :, np.newaxis])[:, :, 0]
            + self.g * self.y * s
            - self.damping * qd
        )
        if hip_force_x_n is not None:
            rhs[:, 0] -= self.leg_m * c[:, 0] * hip_force_x_n
        return solve_spd(m, rhs)


def solve_spd(m: FloatArray, rhs: FloatArray) -> FloatArray:
    """Solve ``m x = rhs`` for a batch of small symmetric positive definite matrices.

    Cholesky written out over the (tiny) matrix size and vectorized over the batch: numpy's
    batched ``linalg.solve`` calls LAPACK once per matrix (about 1.5 us each), this costs a few
    vector operations per entry for the whole batch.
    """
    n = m.shape[1]
    col = [[m[:, i, j] for j in range(n)] for i in range(n)]
    low: list[list[FloatArray]] = [[] for _ in range(n)]
    inv_diag: list[FloatArray] = []
    for j in range(n):
        acc = col[j][j]
        for k in range(j):
            acc = acc - low[j][k] * low[j][k]
        d = np.sqrt(acc)
        inv_diag.append(1.0 / d)
        low[j].append(d)
        for i in range(j + 1, n):
            acc = col[i][j]
            for k in range(j):
                acc = acc - low[i][k] * low[j][k]
            low[i].append(acc * inv_diag[j])
    y: list[FloatArray] = []
    for i in range(n):
        acc = rhs[:, i]
        for k in range(i):
            acc = acc - low[i][k] * y[k]
        y.append(acc * inv_diag[i])
    x: list[FloatArray] = [y[0]] * n
    for i in range(n - 1, -1, -1):
        acc = y[i]
        for k in range(i + 1, n):
            acc = acc - low[k][i] * x[k]
        x[i] = acc * inv_diag[i]
    return np.stack(x, axis=1)
