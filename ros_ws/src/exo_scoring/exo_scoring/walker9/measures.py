"""RMS over a run and the state error of walker9's scores (sections 2.3.1 and 2.5).

Effort (section 2.5): "the RMS of the torque signal at each joint across an entire simulation,
and then summed across all six leg joints", for the total torque ``u`` and the feedback torque
``v = u - u_o`` alike: ``sum_k sqrt(mean_t u_k(t)^2)`` (the sum of per-joint RMS values, not the
RMS of the summed torque). ``u`` is the torque the plant applied over each control period (after
saturation), held constant over it, so with equal periods the mean over periods is the exact
time mean. State errors (Table 2, first column): ``sqrt(mean_t y_j(t)^2)`` per state ``j``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from exo_core.errors import ScoringError
from exo_core.units import FloatArray
from exo_scoring.walker9.coordinates import NQ, checked_array


def rms(values: ArrayLike) -> FloatArray:
    """RMS of each column over time (axis 0): ``sqrt(mean_t v^2)``.

    Raises:
        ScoringError: ``values`` is not a non-empty (n, m) array.
    """
    v = checked_array("values", values, (None, None))
    if v.shape[0] == 0:
        raise ScoringError("values has no samples")
    return np.asarray(np.sqrt(np.mean(v**2, axis=0)), dtype=np.float64)


def summed_rms(torque: ArrayLike) -> float:
    """The paper's effort: each joint's RMS over the run, summed over the joints, N m."""
    return float(np.sum(rms(torque)))


def state_error(q: ArrayLike, qd: ArrayLike, q_ref: ArrayLike, qd_ref: ArrayLike) -> FloatArray:
    """``y = x - x_o`` with ``x = [q, qd]``: shape (n, 18) (section 2.3.1).

    Raises:
        ScoringError: An array is not (n, 9) or they disagree in n.
    """
    arrays = [
        checked_array(name, a, (None, NQ))
        for name, a in zip(("q", "qd", "q_ref", "qd_ref"), (q, qd, q_ref, qd_ref), strict=True)
    ]
    n = arrays[0].shape[0]
    if any(a.shape[0] != n for a in arrays):
        raise ScoringError(f"q, qd, q_ref, qd_ref disagree in length: {[a.shape for a in arrays]}")
    q_, qd_, q_ref_, qd_ref_ = arrays
    return np.hstack((q_ - q_ref_, qd_ - qd_ref_))
