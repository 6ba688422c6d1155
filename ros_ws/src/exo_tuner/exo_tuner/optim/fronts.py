"""Comparing and choosing from Pareto fronts (Khademi et al. 2018, section VII; eqs 34, 35).

Every objective is minimized, and an objective matrix ``F`` has one row per point and one column
per objective.

* ``pseudo_weights`` (eq. 34) and ``select_by_pseudo_weight``: the paper's way to pick a point
  (``closest_weights``: the distance it picks by, ties included).
* ``paper_normalized_hypervolume`` (eq. 35): the number Table VII reports, which despite its name
  is neither normalized nor a hypervolume; ``hypervolume`` and ``normalized_hypervolume`` are the
  real indicator (pymoo's HV) for comparing fronts.
* ``relative_coverage`` and ``weakly_dominated_count``: Table VII's other two columns.
* ``non_dominated``: the first front of a set.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pymoo.indicators.hv import HV
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from exo_core.errors import ParameterError

FloatArray = NDArray[np.float64]
IndexArray = NDArray[np.intp]

HV_REFERENCE = 1.1  # per axis, on objectives scaled to [0, 1] by the union's ideal / worst point


def pseudo_weights(F: ArrayLike) -> FloatArray:
    """Eq. 34: ``w_i = ((f_i^max - f_i) / (f_i^max - f_i^min)) / sum_m (same for m)``.

    ``f^max`` and ``f^min`` are taken over the rows of ``F``. A point gets weight 1 on an
    objective when it is best in that objective and worst in all the others (an extreme point of
    a two-objective front has ``W = (1, 0)`` or ``(0, 1)``).

    Choices where eq. 34 divides by zero:

    * an objective with ``f^max == f^min`` (constant over the set) tells the points apart in
      nothing and gets weight 0 in every row;
    * a row whose terms are then all zero (``F`` holds a single distinct point, or the row is
      worst in every objective, i.e. weakly dominated by all others) gets the uniform ``1 / M``.

    Args:
        F: Objectives, shape (N, M), finite.

    Returns:
        Weights, shape (N, M); each row is >= 0 and sums to 1.

    Raises:
        ParameterError: ``F`` is not a non-empty finite 2-D array.
    """
    f = _front("F", F)
    f_max, f_min = f.max(axis=0), f.min(axis=0)
    span = f_max - f_min
    varies = span > 0.0
    terms = np.zeros_like(f)
    terms[:, varies] = (f_max[varies] - f[:, varies]) / span[varies]
    total = terms.sum(axis=1)
    weights = np.full_like(f, 1.0 / f.shape[1])
    ok = total > 0.0
    weights[ok] = terms[ok] / total[ok, None]
    return weights


TIE_TOL = 1e-9
"""L1 distances to the wanted weights this close to the least are a tie (``closest_weights``)."""


def closest_weights(
    weights: FloatArray,
    target_w: Sequence[float] | FloatArray,
    allowed: NDArray[np.bool_] | None = None,
) -> int:
    """The row of ``weights`` closest to ``target_w``: L1 first, then L2 among the tied.

    L1, as pymoo's ``PseudoWeights`` decision maker (the paper does not say which distance).
    The L1 distance is flat wherever the target's weights cannot all be met: with Table V's P3
    ``(0.36, 0.15, 0.49)`` and a front whose third weight is 0 throughout (the constant
    impedance's hyperextension is 0 on every eligible point), every point with
    ``0.36 <= w_1 <= 0.85`` is at L1 distance 0.98, and which of them was least came down to the
    last bit of their weights, which moved between two machines (the seed-1 front at the paper's
    budget chose its 7th point on one and its 11th on another, the same front). So distances
    within ``TIE_TOL`` of the least are a tie, broken by the Euclidean distance (the point
    nearest the target's projection onto what the front can reach), then by the first row.
    Without a tie the row is pymoo's.

    Args:
        weights: Pseudo-weights (eq. 34), shape (N, M); NaN rows never win.
        target_w: Wanted weights, M values, used as given (not renormalized).
        allowed: Rows that may be chosen; None or none allowed: every row.

    Returns:
        Row index into ``weights``.
    """
    w = np.asarray(weights, dtype=float)
    target = np.asarray(target_w, dtype=float)
    with np.errstate(invalid="ignore"):
        l1 = np.abs(w - target).sum(axis=1)
        l2 = np.sqrt(((w - target) ** 2).sum(axis=1))
    ok = ~np.isnan(l1)
    if allowed is not None and np.any(allowed & ok):
        ok &= allowed
    if not ok.any():
        return 0
    least = l1[ok].min()
    tied = ok & (l1 <= least + TIE_TOL)
    l2_least = l2[tied].min()
    return int(np.flatnonzero(tied & (l2 <= l2_least + TIE_TOL))[0])


def select_by_pseudo_weight(F: ArrayLike, target_w: Sequence[float] | FloatArray) -> int:
    """The row of ``F`` whose pseudo-weight vector is closest to ``target_w``.

    Closest as ``closest_weights`` says: in the L1 norm, as pymoo's ``PseudoWeights`` decision
    maker (the paper does not say), L1 distances within ``TIE_TOL`` broken by the Euclidean one,
    then by the first row. ``target_w`` is used as given, not renormalized.

    Args:
        F: Objectives, shape (N, M).
        target_w: Wanted weights, M values (e.g. ``(0.36, 0.15, 0.49)`` of Table V).

    Returns:
        Row index into ``F``.

    Raises:
        ParameterError: ``F`` is not a non-empty finite 2-D array, or ``target_w`` does not have
            M finite values.
    """
    w = pseudo_weights(F)
    target = np.asarray(target_w, dtype=float)
    if target.shape != (w.shape[1],) or not np.all(np.isfinite(target)):
        raise ParameterError(
            "target_w", target.tolist(), f"need {w.shape[1]} finite weights, one per objective"
        )
    return closest_weights(w, target)


def paper_normalized_hypervolume(F: ArrayLike) -> float:
    """Eq. 35 exactly as printed: ``(1 / NP) sum_j prod_i f_i(x_j)``.

    The mean over the points of the product of their objective values, on the raw objectives.
    It is not a hypervolume (no reference point, no union of boxes, not invariant to shifting
    an objective), it is not normalized, and with an objective of either sign it can be
    negative: Table VII's -9.387 and -24.23 come from minimizing ``-f2`` (energy, J), which is
    negative for most points. The paper reads "smaller is better". Use ``hypervolume`` or
    ``normalized_hypervolume`` for a real comparison; this is here to reproduce Table VII.

    Args:
        F: Objectives, shape (NP, M).

    Returns:
        The value of eq. 35, in the product of the objectives' units.

    Raises:
        ParameterError: ``F`` is not a non-empty finite 2-D array.
    """
    f = _front("F", F)
    return float(np.mean(np.prod(f, axis=1)))


def hypervolume(F: ArrayLike, ref_point: Sequence[float] | FloatArray) -> float:
    """The volume dominated by ``F`` and bounded by ``ref_point`` (pymoo's ``HV``, moocore).

    Points that do not strictly dominate ``ref_point`` add nothing; dominated points add
    nothing either. No normalization: the value is in the product of the objectives' units.

    Args:
        F: Objectives, shape (N, M).
        ref_point: M finite values, the corner of the region measured.

    Returns:
        Hypervolume, >= 0.

    Raises:
        ParameterError: ``F`` is not a non-empty finite 2-D array, or ``ref_point`` does not
            have M finite values.
    """
    f = _front("F", F)
    ref = np.asarray(ref_point, dtype=float)
    if ref.shape != (f.shape[1],) or not np.all(np.isfinite(ref)):
        raise ParameterError(
            "ref_point", ref.tolist(), f"need {f.shape[1]} finite values, one per objective"
        )
    return float(HV(ref_point=ref).do(f))


def normalized_hypervolume(
    F_a: ArrayLike, F_b: ArrayLike, reference: float = HV_REFERENCE
) -> tuple[float, float]:
    """Hypervolumes of two fronts on one common scale, for comparing them; larger is better.

    Both fronts are mapped by ``(f - z_ideal) / (z_worst - z_ideal)``, with ``z_ideal`` and
    ``z_worst`` the component-wise best and worst values over the union of the two sets (for two
    non-dominated fronts ``z_worst`` is the union's nadir point taken over all its points, so
    that no point of either front lies outside the reference box). An objective constant over
    the union maps to 0. The reference point is ``reference`` (1.1) on every axis, so each
    value lies in ``[0, 1.1^M]`` and the extreme points of the union still count.

    Args:
        F_a: First front, shape (N_a, M).
        F_b: Second front, shape (N_b, M).
        reference: Reference coordinate on every normalized axis, > 1.

    Returns:
        ``(HV(F_a), HV(F_b))`` in normalized units.

    Raises:
        ParameterError: A front is not a non-empty finite 2-D array, the fronts have different
            numbers of objectives, or ``reference`` is not > 1.
    """
    a, b = _pair(F_a, F_b)
    if not (np.isfinite(reference) and reference > 1.0):
        raise ParameterError(
            "reference", reference, "must be > 1 so that the worst point of the union adds volume"
        )
    union = np.vstack((a, b))
    ideal, worst = union.min(axis=0), union.max(axis=0)
    span = worst - ideal
    span[span == 0.0] = 1.0
    ref = np.full(a.shape[1], reference)
    return hypervolume((a - ideal) / span, ref), hypervolume((b - ideal) / span, ref)


def weakly_dominated_count(A: ArrayLike, B: ArrayLike) -> int:
    """How many points of ``B`` are weakly dominated by at least one point of ``A``.

    ``a`` weakly dominates ``b`` when ``a_i <= b_i`` in every objective (Simon 2013, ch. 20), so
    a point of ``B`` that also appears in ``A`` counts. Table VII's "number of dominated points"
    of PF_C is ``weakly_dominated_count(PF_V, PF_C)`` (128 of 134).

    Args:
        A: The covering set, shape (N_a, M).
        B: The covered set, shape (N_b, M).

    Returns:
        A count in ``[0, N_b]``.

    Raises:
        ParameterError: A set is not a non-empty finite 2-D array, or the sets have different
            numbers of objectives.
    """
    a, b = _pair(A, B, names=("A", "B"))
    covered = np.all(a[:, None, :] <= b[None, :, :], axis=2).any(axis=0)
    return int(covered.sum())


def relative_coverage(A: ArrayLike, B: ArrayLike) -> float:
    """The share of ``B`` weakly dominated by at least one point of ``A``, in ``[0, 1]``.

    Zitzler's set coverage ``C(A, B)``; Table VII prints it in percent (PF_C: 95.5 %, i.e.
    ``relative_coverage(PF_V, PF_C) = 128 / 134``). Identical sets cover each other fully (1.0);
    the measure is not symmetric, so compare both directions.

    Args:
        A: The covering set, shape (N_a, M).
        B: The covered set, shape (N_b, M).

    Returns:
        ``weakly_dominated_count(A, B) / N_b``.

    Raises:
        ParameterError: As ``weakly_dominated_count``.
    """
    return weakly_dominated_count(A, B) / len(_front("B", B))


def non_dominated(F: ArrayLike) -> IndexArray:
    """Indices of the rows of ``F`` that no other row dominates, ascending.

    Domination is strict Pareto domination (no worse in all objectives, better in one), so equal
    rows are all kept.

    Args:
        F: Objectives, shape (N, M).

    Returns:
        Row indices of the first front.

    Raises:
        ParameterError: ``F`` is not a non-empty finite 2-D array.
    """
    f = _front("F", F)
    first = NonDominatedSorting().do(f, only_non_dominated_front=True)
    return np.sort(np.asarray(first, dtype=np.intp))


def _front(name: str, F: ArrayLike) -> FloatArray:
    f = np.asarray(F, dtype=float)
    if f.ndim != 2 or f.shape[0] < 1 or f.shape[1] < 1 or not np.all(np.isfinite(f)):
        raise ParameterError(
            name,
            f"an array of shape {f.shape}",
            "need a finite 2-D array with one row per point and one column per objective, at "
            "least one of each",
        )
    return f


def _pair(
    A: ArrayLike, B: ArrayLike, names: tuple[str, str] = ("F_a", "F_b")
) -> tuple[FloatArray, FloatArray]:
    a, b = _front(names[0], A), _front(names[1], B)
    if a.shape[1] != b.shape[1]:
        raise ParameterError(
            f"{names[0]}, {names[1]}",
            f"{a.shape[1]} and {b.shape[1]} objectives",
            "fronts compare only on the same objectives",
        )
    return a, b
