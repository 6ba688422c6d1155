"""Small dense solves for the compiled kernels (numba), written once.

``cholesky_solve`` is the solve of ssp4's and walker9's mass matrices (symmetric positive
definite, 4 x 4 and 9 x 9) in the kernels' loops, where LAPACK's per-call cost would dominate.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def cholesky_solve(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """``out = a^-1 b`` for a symmetric positive definite ``a`` (overwritten by its factor)."""
    n = a.shape[0]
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
