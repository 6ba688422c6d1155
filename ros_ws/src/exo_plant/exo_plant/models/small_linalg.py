"""Small dense solves for the compiled kernels (numba), written once.

``cholesky_solve`` is the solve of ssp4's and walker9's mass matrices (symmetric positive
definite, 4 x 4 and 9 x 9) in the kernels' loops, where LAPACK's per-call cost would dominate;
``lu_factor`` and ``lu_solve`` that of walker9's Rosenbrock matrix (not symmetric).

Each takes the size ``n`` as an argument: a caller passes its module constant (``NQ``), numba
inlines the call, and the loops are compiled for that size, unrolled (a 9 x 9 LU and solve
0.31 us against 0.50 us with ``n = a.shape[0]``, the Cholesky solve 0.32 against 0.40; the same
operations in the same order, so the same bits).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def cholesky_solve(a: np.ndarray, b: np.ndarray, out: np.ndarray, n: int) -> None:
    """``out = a^-1 b`` for a symmetric positive definite ``n x n`` ``a`` (its factor after)."""
    for j in range(n):
        d = a[j, j]
        for k in range(j):
            d -= a[j, k] * a[j, k]
        d = math.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, n):
            v = a[i, j]
            for k in range(j):
                v -= a[i, k] * a[j, k]
            a[i, j] = v / d
    for i in range(n):
        v = b[i]
        for k in range(i):
            v -= a[i, k] * out[k]
        out[i] = v / a[i, i]
    for i in range(n - 1, -1, -1):
        v = out[i]
        for k in range(i + 1, n):
            v -= a[k, i] * out[k]
        out[i] = v / a[i, i]


@njit(cache=True, error_model="numpy")
def lu_factor(a: np.ndarray, piv: np.ndarray, n: int) -> None:
    """LU with partial pivoting of the ``n x n`` ``a`` in place (``piv[i]``: row swapped, ``i``)."""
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
def lu_solve(lu: np.ndarray, piv: np.ndarray, b: np.ndarray, n: int) -> None:
    """Solve in place with the factor of ``lu_factor``."""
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
