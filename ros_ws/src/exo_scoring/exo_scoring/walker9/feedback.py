"""The feedback gain of a walker9 law and what each state contributes through it (Table 2).

Section 2.3.3's law ``v = -K y``: the torque that state ``j`` produces at joint ``k`` is
``-K_kj(t) y_j(t)``; its RMS over the run is ``C_kj = sqrt(mean_t (K_kj(t) y_j(t))^2)`` N m, and
the share of state ``j`` in all torques is ``sum_k C_kj / sum_kj C_kj`` (Table 2's "% all torque
contributions", sums of RMS values as in Table 3: the paper's percentages are 100 x row sum /
grand total of its three torque columns, to 0.005 points).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from exo_core.errors import ScoringError
from exo_core.units import FloatArray
from exo_scoring.walker9.coordinates import N_JOINTS, N_STATES, NQ, checked_array

if TYPE_CHECKING:
    from exo_controllers.config import ControllerConfig


def pd_gain_matrix(kp: ArrayLike, kd: ArrayLike) -> FloatArray:
    """The joint PD law as a full-state gain ``K`` (6 x 18) with ``v = -K y``.

    ``PdLaw``: ``u = u_o + Kp (q_o - q) + Kd (qd_o - qd)`` on the six joints, so
    ``K[k, 3 + k] = kp[k]`` and ``K[k, 12 + k] = kd[k]``, all else zero (no feedback from the hip
    position or the trunk, which is what the paper's PD comparison lacks).

    Args:
        kp: Six position gains, N m/rad.
        kd: Six velocity gains, N m s/rad.

    Raises:
        ScoringError: Not six gains each.
    """
    p = checked_array("kp", kp, (N_JOINTS,))
    d = checked_array("kd", kd, (N_JOINTS,))
    gain = np.zeros((N_JOINTS, N_STATES))
    joints = np.arange(N_JOINTS)
    gain[joints, 3 + joints] = p
    gain[joints, NQ + 3 + joints] = d
    return gain


def feedback_gain(controller: ControllerConfig, t_s: ArrayLike) -> FloatArray | None:
    """The full-state feedback gain ``K`` of ``controller``'s law at the run's sample times.

    ``pd``: its joint gains as a constant (6, 18) ``K`` (``pd_gain_matrix``); a scheduled gain
    (``periodic_lqr``): ``K(t_k)`` per sample, (n, 6, 18), exactly as the law applied it.
    Other laws have no such gain: ``None``.
    """
    from exo_controllers.config import build_law
    from exo_controllers.laws.lqr import ScheduledGainLaw
    from exo_controllers.laws.pd import PdLaw

    law = build_law(controller)
    if isinstance(law, PdLaw):
        return pd_gain_matrix(law.kp, law.kd)
    if isinstance(law, ScheduledGainLaw):
        stamps = np.round(np.asarray(t_s, dtype=np.float64) * 1e9).astype(np.int64)
        return law.gains_many(stamps)
    return None


def _gain_series(gain: ArrayLike, n: int) -> FloatArray:
    """``gain`` as (n, 6, 18): a constant (6, 18) gain repeated, or a per-sample one checked."""
    k = np.asarray(gain, dtype=np.float64)
    if k.shape == (N_JOINTS, N_STATES):
        return np.broadcast_to(k, (n, N_JOINTS, N_STATES))
    if k.shape == (n, N_JOINTS, N_STATES):
        return k
    raise ScoringError(
        f"gain has shape {k.shape}, expected ({N_JOINTS}, {N_STATES}) or "
        f"({n}, {N_JOINTS}, {N_STATES}) (one per sample)"
    )


def feedback_torque(gain: ArrayLike, error: ArrayLike) -> FloatArray:
    """``v = -K y`` at each sample: shape (n, 6), N m.

    Args:
        gain: ``K``, (6, 18) constant or (n, 6, 18) per sample (time-varying LQR).
        error: ``y``, (n, 18).
    """
    y = checked_array("error", error, (None, N_STATES))
    k = _gain_series(gain, y.shape[0])
    return np.asarray(-np.einsum("nkj,nj->nk", k, y), dtype=np.float64)


def feedback_contributions(gain: ArrayLike, error: ArrayLike) -> FloatArray:
    """RMS torque each feedback state produces at each joint: ``C_kj``, shape (6, 18), N m.

    ``C_kj = sqrt(mean_t (K_kj(t) y_j(t))^2)``; for a constant gain ``|K_kj| RMS(y_j)``.

    Args:
        gain: ``K``, (6, 18) constant or (n, 6, 18) per sample.
        error: ``y``, (n, 18), n >= 1.

    Raises:
        ScoringError: Shapes disagree or there are no samples.
    """
    y = checked_array("error", error, (None, N_STATES))
    if y.shape[0] == 0:
        raise ScoringError("error has no samples")
    k = _gain_series(gain, y.shape[0])
    per_sample = k * y[:, np.newaxis, :]
    return np.asarray(np.sqrt(np.mean(per_sample**2, axis=0)), dtype=np.float64)


def contribution_shares(contributions: ArrayLike) -> FloatArray:
    """Share of each state in all feedback torques: ``sum_k C_kj / sum_kj C_kj``, sums to 1.

    NaN everywhere when there is no feedback torque at all (zero error or zero gain).

    Raises:
        ScoringError: ``contributions`` is not (6, 18).
    """
    c = checked_array("contributions", contributions, (N_JOINTS, N_STATES))
    per_state = np.sum(c, axis=0)
    total = float(np.sum(per_state))
    if not total > 0.0:
        return np.full(N_STATES, np.nan)
    return np.asarray(per_state / total, dtype=np.float64)
