"""Time-to-fall of a walker9 run, by the paper's rule and by hip height (section 2.5).

"A fall was defined as the instance the hip Y-position deviates from its optimal trajectory by
more than 20 standard deviations from the mean", i.e. the first ``t_k`` with
``|y_hip(t_k) - y_hip,o(t_k)| > 20 sigma_y``. ``sigma_y`` is the standard deviation of the
optimal hip height about its mean over one gait cycle: the only standard deviation the paper
defines is that of section 2.3.3 (eqs. 9-10), "the standard deviation (sigma) from the mean of
the optimal trajectory for each state", and the fall definition repeats its wording "from the
mean". For the project's gait (the default reference) ``sigma_y = 14.46 mm``
(``optimal_state_sd``; the original gait's: 13.08 mm), so the band is +-0.289 m about the
optimal hip height (which itself spans 0.895 to 0.936 m). Also reported: the first ``t_k`` with
the hip below 0.75 m (``FALL_HEIGHT_M``), a reporting threshold of this project, not the
paper's. The band's lower edge (0.606 to 0.647 m) lies below 0.75 m and above 0.6 m. The plant
ends a walker9 run the first time the hip is below ``Walker9Model.fall_height_m`` = 0.6 m, past
both rules, so a run the plant ended in a fall has both times, and for a fall down the 0.75 m
one <= the 20-sigma one <= the end of the run. That end is ``RunData.time_to_fall_s`` (the
plant's ``plant/fall`` diagnostic in a bag, ``Trajectory.fallen_ns`` headless): when the run
stopped, not the time of either rule.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np
from numpy.typing import ArrayLike

from exo_core.errors import ScoringError
from exo_core.units import FloatArray
from exo_scoring.walker9.coordinates import HIP_Y, OptimalGait, checked_array, packaged_gait

# The hip-height rule, m: reported beside the paper's; the plant runs on to 0.6 m
# (Walker9Model.fall_height_m) so that both can be observed.
FALL_HEIGHT_M: Final = 0.75
FALL_N_SD: Final = 20.0  # section 2.5


def optimal_state_sd(reference: OptimalGait | None = None, n_samples: int = 800) -> FloatArray:
    """Standard deviation of each optimal-gait state about its mean over one cycle (eq. 9's sigma).

    Sampled at ``n_samples`` equally spaced times over one cycle (population SD, ``ddof=0``);
    the default 800 is a multiple of both packaged gaits' node grids (100 and 800 per cycle),
    where the spline equals the nodes. The
    hip x SD includes the forward progression over the cycle, as the paper's node series does.

    Args:
        reference: The optimal gait (default: the packaged one).
        n_samples: Samples over the cycle, >= 2.

    Returns:
        18 values: m, m, rad (x7), then m/s, m/s, rad/s (x7).

    Raises:
        ScoringError: ``n_samples`` < 2.
    """
    if n_samples < 2:
        raise ScoringError(f"n_samples must be >= 2, got {n_samples}")
    gait = packaged_gait() if reference is None else reference
    t = np.arange(n_samples, dtype=np.float64) * (gait.phase_duration_s / n_samples)
    sample = gait.sample_many(t)
    x = np.hstack((np.asarray(sample.q), np.asarray(sample.qd)))
    return np.asarray(np.std(x, axis=0), dtype=np.float64)


def hip_height_sd_m(reference: OptimalGait | None = None) -> float:
    """``sigma_y`` of the fall rule: SD of the optimal hip height over one cycle, m."""
    return float(optimal_state_sd(reference)[HIP_Y])


def time_to_fall_sd(
    t_s: ArrayLike,
    hip_y: ArrayLike,
    hip_y_ref: ArrayLike,
    sd: float,
    n_sd: float = FALL_N_SD,
) -> float | None:
    """First time the hip height leaves the optimal curve by more than ``n_sd`` SDs (section 2.5).

    ``min {t_k : |hip_y_k - hip_y_ref_k| > n_sd * sd}``, at the samples (no interpolation), the
    inequality strict ("by more than"), both directions. The paper's ``sd`` is the optimal hip
    height's SD about its mean (``hip_height_sd_m``; see the module docstring for why). NaN
    samples never count as a fall.

    Args:
        t_s: Sample times, s, shape (n,).
        hip_y: Hip height, m, shape (n,).
        hip_y_ref: Optimal hip height at the same times, m, shape (n,).
        sd: The standard deviation, m, > 0.
        n_sd: How many of them, > 0 (the paper: 20).

    Returns:
        The time of the first sample beyond the band, s, or ``None`` if there is none.

    Raises:
        ScoringError: Shapes disagree, or ``sd`` or ``n_sd`` is not a positive finite number.
    """
    t = checked_array("t_s", t_s, (None,))
    y = checked_array("hip_y", hip_y, t.shape)
    y_ref = checked_array("hip_y_ref", hip_y_ref, t.shape)
    for name, value in (("sd", sd), ("n_sd", n_sd)):
        if not (math.isfinite(value) and value > 0.0):
            raise ScoringError(f"{name} must be finite and > 0, got {value}")
    beyond = np.flatnonzero(np.abs(y - y_ref) > n_sd * sd)
    return float(t[beyond[0]]) if beyond.size else None


def time_to_fall_height(
    t_s: ArrayLike, hip_y: ArrayLike, threshold_m: float = FALL_HEIGHT_M
) -> float | None:
    """First time the hip is below ``threshold_m`` (strictly: ``q[1] < 0.75`` by default).

    Args:
        t_s: Sample times, s, shape (n,).
        hip_y: Hip height, m, shape (n,).
        threshold_m: The fall height, m, finite.

    Returns:
        The time of the first sample below, s, or ``None``.

    Raises:
        ScoringError: Shapes disagree or the threshold is not finite.
    """
    t = checked_array("t_s", t_s, (None,))
    y = checked_array("hip_y", hip_y, t.shape)
    if not math.isfinite(threshold_m):
        raise ScoringError(f"threshold_m must be finite, got {threshold_m}")
    below = np.flatnonzero(y < threshold_m)
    return float(t[below[0]]) if below.size else None
