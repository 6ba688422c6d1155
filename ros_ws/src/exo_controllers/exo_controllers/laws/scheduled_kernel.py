"""The gain-scheduled law's step on the control grid, compiled (numba): eq. 17 for one state.

``u = u0_k - K_q,k (q - q0_k) - K_qd,k (qd - qd0_k)``, the law of ``ScheduledGainLaw.command``
at grid row ``k``. In numpy it is a dozen calls on 4- to 18-element arrays; each costs about a
microsecond, and in the lockstep graph (where the plant's and the controller's Python share the
caches) the law took 29.5 us of a 198 us ssp4 step (``/tmp`` timers around the nodes' methods,
2026-12-24). Compiled it is one call.

The same numbers, not just the same formula: the element-wise differences are IEEE operations
either way, and the two products are ``np.dot``, which numba hands to the same BLAS ``dgemv``
numpy's ``@`` uses (``exo_controllers/test/test_scheduled_kernel.py`` compares the two to the
bit on random states of every model's schedule). A loop of our own would sum in another order
than OpenBLAS's kernel and move results by up to 1e-11 (measured: 2 of 3 random ssp4 states).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def scheduled_command(
    u0: np.ndarray,
    gain_q: np.ndarray,
    gain_qd: np.ndarray,
    q0: np.ndarray,
    qd0: np.ndarray,
    k: int,
    q: np.ndarray,
    qd: np.ndarray,
) -> np.ndarray:
    """``u0[k] - gain_q[k] @ (q - q0[k]) - gain_qd[k] @ (qd - qd0[k])``.

    ``u0`` is ``(rows, m)``; ``gain_q`` and ``gain_qd`` ``(rows, m, n)``, each C-contiguous (the
    feedback on the positions and on the velocities, split once from ``(rows, m, 2n)``);
    ``q0``, ``qd0`` ``(rows, n)``.
    """
    u: np.ndarray = u0[k] - np.dot(gain_q[k], q - q0[k]) - np.dot(gain_qd[k], qd - qd0[k])
    return u
