"""Pareto-front utilities (Khademi et al. 2018, eqs 34, 35, Table VII) on hand-computed cases."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from pymoo.mcdm.pseudo_weights import PseudoWeights

from exo_core.errors import ParameterError
from exo_tuner.optim.fronts import (
    closest_weights,
    hypervolume,
    non_dominated,
    normalized_hypervolume,
    paper_normalized_hypervolume,
    pseudo_weights,
    relative_coverage,
    select_by_pseudo_weight,
    weakly_dominated_count,
)

STAIRCASE = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0]])


# --- hypervolume -----------------------------------------------------------------------------


def test_hypervolume_2d_staircase() -> None:
    # strips of width 1 under the reference (4, 4): heights 1, 2, 3
    assert hypervolume(STAIRCASE, [4.0, 4.0]) == pytest.approx(6.0)


def test_hypervolume_ignores_dominated_points_and_points_beyond_the_reference() -> None:
    extra = np.vstack((STAIRCASE, [[2.5, 2.5], [0.5, 5.0]]))
    assert hypervolume(extra, [4.0, 4.0]) == pytest.approx(6.0)


def test_hypervolume_3d() -> None:
    assert hypervolume([[1.0, 1.0, 1.0]], [2.0, 3.0, 4.0]) == pytest.approx(6.0)
    # boxes 2*2*1 = 4 and 1*1*2 = 2 overlapping in [1,2]^3 = 1
    two = np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    assert hypervolume(two, [2.0, 2.0, 2.0]) == pytest.approx(5.0)


def test_normalized_hypervolume_hand_case_and_scale_invariance() -> None:
    a = np.array([[0.0, 1.0], [1.0, 0.0]])
    b = np.array([[0.5, 0.5]])
    # ideal (0, 0), worst (1, 1), reference 1.1: a = 1 * 0.1 + 0.1 * 1.1, b = 0.6 * 0.6
    hv_a, hv_b = normalized_hypervolume(a, b)
    assert hv_a == pytest.approx(0.21)
    assert hv_b == pytest.approx(0.36)
    scale, shift = np.array([100.0, 1.0]), np.array([0.0, 7.0])
    again = normalized_hypervolume(a * scale + shift, b * scale + shift)
    assert again == pytest.approx((hv_a, hv_b))


def test_normalized_hypervolume_of_identical_fronts_is_equal() -> None:
    hv_a, hv_b = normalized_hypervolume(STAIRCASE, STAIRCASE.copy())
    assert hv_a == hv_b > 0.0


# --- relative coverage -----------------------------------------------------------------------


def test_relative_coverage_hand_sets() -> None:
    A = np.array([[1.0, 2.0], [2.0, 1.0]])
    B = np.array([[1.0, 2.0], [1.5, 2.5], [0.5, 3.0], [3.0, 0.5], [2.0, 1.5]])
    # covered: (1, 2) by its equal, (1.5, 2.5) by (1, 2), (2, 1.5) by (2, 1)
    assert weakly_dominated_count(A, B) == 3
    assert relative_coverage(A, B) == pytest.approx(0.6)
    # (1, 2) is in B; nothing in B is <= (2, 1)
    assert weakly_dominated_count(B, A) == 1
    assert relative_coverage(B, A) == pytest.approx(0.5)


def test_identical_fronts_cover_each_other_fully() -> None:
    assert relative_coverage(STAIRCASE, STAIRCASE.copy()) == 1.0


def test_a_dominating_front_covers_and_is_not_covered() -> None:
    better = STAIRCASE - 0.5
    assert relative_coverage(better, STAIRCASE) == 1.0
    assert relative_coverage(STAIRCASE, better) == 0.0


# --- pseudo-weights (eq. 34) -----------------------------------------------------------------


def test_pseudo_weights_2d_hand_case() -> None:
    F = np.array([[0.0, 1.0], [0.25, 0.5], [1.0, 0.0]])
    # middle: (0.75, 0.5) / 1.25
    np.testing.assert_allclose(pseudo_weights(F), [[1.0, 0.0], [0.6, 0.4], [0.0, 1.0]])


def test_pseudo_weights_rows_sum_to_one_and_extremes_get_one() -> None:
    F = np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0], [0.5, 0.2, 0.7]])
    w = pseudo_weights(F)
    np.testing.assert_allclose(w.sum(axis=1), 1.0)
    np.testing.assert_allclose(w[:3], np.eye(3))
    # each point best in two objectives and worst in one: the paper's (0.5, 0, 0.5) pattern
    np.testing.assert_allclose(pseudo_weights(np.eye(3)), (1.0 - np.eye(3)) / 2.0)


def test_pseudo_weights_of_a_random_front_match_pymoo() -> None:
    rng = np.random.default_rng(0)
    x = np.sort(rng.random(20))
    F = np.column_stack((x, 1.0 - np.sqrt(x), rng.random(20)))
    w = pseudo_weights(F)
    np.testing.assert_allclose(w.sum(axis=1), 1.0)
    assert np.all(w >= 0.0)
    for target in ([0.36, 0.15, 0.49], [0.5, 0.0, 0.5], [0.0, 1.0, 0.0]):
        assert select_by_pseudo_weight(F, target) == PseudoWeights(np.array(target)).do(F)


def test_pseudo_weights_degenerate_cases() -> None:
    # constant second objective: weight 0; the row worst in the other gets the uniform 1 / M
    np.testing.assert_allclose(pseudo_weights([[0.0, 5.0], [1.0, 5.0]]), [[1.0, 0.0], [0.5, 0.5]])
    np.testing.assert_allclose(pseudo_weights([[2.0, 3.0, 4.0]]), [[1 / 3, 1 / 3, 1 / 3]])


def test_select_by_pseudo_weight() -> None:
    F = np.array([[0.0, 1.0], [0.25, 0.5], [1.0, 0.0]])
    assert select_by_pseudo_weight(F, [1.0, 0.0]) == 0
    assert select_by_pseudo_weight(F, (0.55, 0.45)) == 1
    assert select_by_pseudo_weight(F, [0.0, 1.0]) == 2


def test_a_tie_in_l1_goes_to_the_euclidean_nearest_whatever_the_last_bits() -> None:
    """Table V's P3 over a front whose third weight is 0 throughout: every point with
    0.36 <= w_1 <= 0.85 is at L1 distance 0.98. The choice must not come down to rounding:
    one ulp more or less on any of them leaves it on the point nearest (0.605, 0.395)."""
    target = (0.36, 0.15, 0.49)
    w1 = np.array([0.95, 0.776, 0.716, 0.644, 0.611, 0.575, 0.534, 0.476, 0.405, 0.2])
    weights = np.column_stack((w1, 1.0 - w1, np.zeros_like(w1)))
    assert closest_weights(weights, target) == 4
    rng = np.random.default_rng(3)
    for _ in range(50):
        ulps = rng.integers(-2, 3, size=weights.shape)
        noisy = weights + ulps * np.spacing(weights)
        assert closest_weights(noisy, target) == 4
    # Without a tie it is pymoo's L1 choice; only allowed rows; NaN rows never win.
    assert closest_weights(weights, (0.9, 0.1, 0.0)) == 0
    assert closest_weights(weights, target, weights[:, 0] < 0.6) == 5
    holed = weights.copy()
    holed[4] = np.nan
    assert closest_weights(holed, target) == 5


# --- eq. 35 and the first front --------------------------------------------------------------


def test_paper_normalized_hypervolume_eq35() -> None:
    F = np.array([[1.0, 2.0, 3.0], [-1.0, 2.0, 0.5]])
    assert paper_normalized_hypervolume(F) == pytest.approx((6.0 - 1.0) / 2.0)
    # with -energy (J) as an objective the value goes negative, as in Table VII
    assert paper_normalized_hypervolume([[0.02, -200.0, 0.05]]) == pytest.approx(-0.2)


def test_non_dominated_keeps_equal_points() -> None:
    F = np.array([[1.0, 1.0], [2.0, 2.0], [1.0, 1.0], [0.5, 1.5], [0.5, 2.0]])
    assert non_dominated(F).tolist() == [0, 2, 3]


# --- bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: pseudo_weights(np.empty((0, 2))), "F"),
        (lambda: pseudo_weights([1.0, 2.0]), "F"),
        (lambda: non_dominated([[np.nan, 1.0]]), "F"),
        (lambda: hypervolume(STAIRCASE, [4.0]), "ref_point"),
        (lambda: select_by_pseudo_weight(STAIRCASE, [1.0, 0.0, 0.0]), "target_w"),
        (lambda: normalized_hypervolume(STAIRCASE, STAIRCASE, reference=1.0), "reference"),
        (lambda: normalized_hypervolume(STAIRCASE, [[1.0, 2.0, 3.0]]), "F_a, F_b"),
        (lambda: relative_coverage(STAIRCASE, np.empty((0, 2))), "B"),
    ],
)
def test_bad_input_names_the_parameter(call: Callable[[], object], name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        call()
