"""leg7's ``paper_load`` movement: a periodic reference with the paper's peak torques.

Hasan & Dhingra (2022) give their trajectories only as figures, but Table 5 gives the peak
torque of every joint under the feedback-linearized LQR (``PAPER_PEAK_TORQUES_N_M``; its
tracking errors are below 0.6 deg, so these are the reference's own inverse-dynamics peaks to a
few percent). The out-and-back raised cosines of ``Leg7Reference`` need about 8 times less hip
torque. Raised-cosine families (one period, per-joint amplitudes, timing or harmonics) cannot
meet the paper's ankle inversion torque (0.41 N m): the other joints' motion alone couples about
0.64 N m into it (measured 2026-12-23).

So each joint here follows a two-harmonic Fourier series of one common period ``T``,

    q_j(t) = c_j + sum_{k=1,2} (a_jk cos(k w t) + b_jk sin(k w t)),   w = 2 pi / T,

and ``fit_paper_load`` chooses ``T``, the offsets and the coefficients (36 numbers) by
least squares on ``log(peak_j / paper_j)`` over the seven joints (scipy's ``least_squares``),
with every sample inside 95 % of Kurz's ranges of motion (``JOINT_LIMITS_DEG``) as a penalty.
With its own second harmonic each joint can cancel the torque the others couple into it, which
the raised cosines could not. Peaks are taken over 100 samples of a period in the fit and checked
on 400 (``peak_ratios``). Random starts differ; the packaged result
(``exo_plant/data/leg7_paper_load.yaml``) is the best of the starts of ``fit_paper_load()``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from exo_core.units import FloatArray
from exo_plant.models.leg7 import Leg7Model
from exo_plant.references.base import ReferenceSample
from exo_plant.references.leg7 import JOINT_LIMITS_DEG, FourierMovement

# Table 5 (FL-LQR), |peak torque| per joint, N m.
PAPER_PEAK_TORQUES_N_M = (73.832, 156.716, 17.109, 77.294, 4.011, 6.086, 0.410)
HARMONICS = 2
FIT_SAMPLES = 100
CHECK_SAMPLES = 400
LIMIT_MARGIN = 0.95  # the fit keeps every sample inside this share of each range


@dataclass(frozen=True)
class LoadFit:
    """A fitted movement and how near it came.

    Attributes:
        movement: the reference (one period; ``FourierMovement``).
        ratios: frictionless peak torque / the paper's, per joint (on ``CHECK_SAMPLES``).
        starts: the random starts tried; ``seed`` the generator's seed.
    """

    movement: FourierMovement
    ratios: tuple[float, ...]
    starts: int
    seed: int


def _period(movement: FourierMovement, samples: int) -> ReferenceSample:
    """``samples`` evenly spaced points of one period."""
    t = np.linspace(0.0, movement.phase_duration_s, samples, endpoint=False)
    return movement.sample_many(t)


def _peaks(bare: Leg7Model, s: ReferenceSample) -> FloatArray:
    """|peak| per joint of ``bare``'s inverse dynamics over the samples ``s``."""
    tau = np.array(
        [bare.inverse_dynamics(q, qd, qdd) for q, qd, qdd in zip(s.q, s.qd, s.qdd, strict=True)]
    )
    peaks: FloatArray = np.abs(tau).max(axis=0)
    return peaks


def peak_torques(movement: FourierMovement, model: Leg7Model, samples: int) -> FloatArray:
    """Frictionless inverse-dynamics |peak| per joint over ``samples`` points of one period."""
    return _peaks(model.with_friction(None), _period(movement, samples))


def peak_ratios(movement: FourierMovement, model: Leg7Model) -> FloatArray:
    """``peak_torques / PAPER_PEAK_TORQUES_N_M`` on ``CHECK_SAMPLES`` points."""
    ratios: FloatArray = peak_torques(movement, model, CHECK_SAMPLES) / np.array(
        PAPER_PEAK_TORQUES_N_M
    )
    return ratios


def _movement(p: FloatArray) -> FourierMovement:
    return FourierMovement(float(p[0]), p[1:8], p[8:].reshape(7, HARMONICS, 2), validate=False)


def fit_paper_load(model: Leg7Model, seed: int = 1, starts: int = 8) -> LoadFit:
    """The best of ``starts`` least-squares fits from random starts (the module's problem)."""
    lo, hi = np.radians(np.array(JOINT_LIMITS_DEG)).T
    span = hi - lo
    target = np.array(PAPER_PEAK_TORQUES_N_M)
    bare = model.with_friction(None)  # built once, not per residual

    def residuals(p: FloatArray) -> FloatArray:
        s = _period(_movement(p), FIT_SAMPLES)
        peaks, q = _peaks(bare, s), s.q
        over = np.maximum(q - LIMIT_MARGIN * hi, 0.0).max(axis=0)
        under = np.maximum(LIMIT_MARGIN * lo - q, 0.0).max(axis=0)
        return np.concatenate((np.log(peaks / target), 10.0 * (over + under)))

    rng = np.random.default_rng(seed)
    amplitude = np.tile(span[:, None, None], (1, HARMONICS, 2)).ravel()
    low = np.concatenate(([0.4], lo, -amplitude))
    high = np.concatenate(([3.0], hi, amplitude))
    best: tuple[float, FourierMovement, FloatArray] | None = None
    for _ in range(starts):
        period = rng.uniform(0.6, 2.0)
        offsets = 0.5 * (lo + hi) + rng.uniform(-0.2, 0.2, 7) * span
        coeffs = rng.normal(0.0, 0.03, (7, HARMONICS, 2)) * span[:, None, None]
        p0 = np.clip(np.concatenate(([period], offsets, coeffs.ravel())), low + 1e-9, high - 1e-9)
        sol = least_squares(residuals, p0, bounds=(low, high), max_nfev=3000, x_scale="jac")
        movement = _movement(sol.x)
        try:
            movement.check_limits()
        except ValueError:
            continue
        ratios = peak_ratios(movement, model)
        worst = float(np.abs(np.log(ratios)).max())
        if best is None or worst < best[0]:
            best = (worst, movement, ratios)
    if best is None:
        raise RuntimeError("no start of the leg7 load fit stayed inside the ranges of motion")
    return LoadFit(best[1], tuple(float(r) for r in best[2]), starts, seed)


def to_yaml_text(fit: LoadFit) -> str:
    """The packaged file's text: the movement's numbers with how they were made."""
    m = fit.movement
    lines = [
        "# leg7's paper_load movement (exo_tuner.optim.leg7_load): q_j(t) = offset_j +",
        "# sum_k (cos_jk cos(k w t) + sin_jk sin(k w t)), w = 2 pi / period_s; angles in rad.",
        f"# Made by fit_paper_load(seed={fit.seed}, starts={fit.starts}); frictionless peak",
        "# torque / Table 5's per joint: " + ", ".join(f"{r:.3f}" for r in fit.ratios),
        f"period_s: {m.period_s!r}",
        "offsets_rad: [" + ", ".join(repr(float(c)) for c in m.offsets) + "]",
        "harmonics_rad:  # per joint, per harmonic k = 1, 2: [cos, sin]",
    ]
    for row in m.coefficients:
        pairs = ", ".join("[" + ", ".join(repr(float(v)) for v in h) + "]" for h in row)
        lines.append(f"  - [{pairs}]")
    return "\n".join(lines) + "\n"


def worst_log_ratio(ratios: tuple[float, ...]) -> float:
    """``max |log ratio|``: 0.18 is within 20 % either way."""
    return max(abs(math.log(r)) for r in ratios)
