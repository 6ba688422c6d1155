"""NSBBO (Khademi et al. 2018, section V): pymoo integration, BBO operators, determinism, resume.

Also the penalty terms the paper folds into its objectives (eqs 23, 25-27, 33).
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from pymoo.core.callback import Callback
from pymoo.core.problem import Problem
from pymoo.indicators.igd import IGD
from pymoo.optimize import minimize
from pymoo.problems import get_problem

from exo_core.errors import ParameterError
from exo_scoring.penalty import (
    BETA,
    RHO_KNEE_RAD,
    THRESHOLDS,
    WEIGHTS,
    StaticPenalty,
    constraint_violation,
    penalty_weight,
    static_penalty,
    voltage_penalty,
)
from exo_tuner.optim.fronts import non_dominated
from exo_tuner.optim.nsbbo import NSBBO, migrate, rank_and_crowding_order

ZDT1 = get_problem("zdt1", n_var=5)
XL, XU = ZDT1.bounds()


def _front(seed: int, n_gen: int) -> np.ndarray:
    res = minimize(ZDT1, NSBBO(), ("n_gen", n_gen), seed=seed)
    return np.asarray(res.F)


# --- the algorithm under pymoo ---------------------------------------------------------------


def test_zdt1_front_approaches_the_true_front() -> None:
    res = minimize(ZDT1, NSBBO(), ("n_gen", 100), seed=1)
    igd = IGD(ZDT1.pareto_front())
    start = minimize(ZDT1, NSBBO(), ("n_gen", 1), seed=1)
    # Measured with seed 1: IGD 0.87 for the random start, 0.030 after 100 generations (between
    # 0.010 and 0.048 over seeds 0-19); NSGA-II with pop 50 and 100 generations reaches 0.009.
    assert igd(start.F) > 0.5
    assert igd(res.F) < 0.1
    assert len(res.F) >= 30
    assert len(non_dominated(res.F)) == len(res.F)
    assert np.all((XL <= res.X) & (XU >= res.X))


def test_same_seed_same_front_other_seed_other_front() -> None:
    a, b, c = _front(7, 20), _front(7, 20), _front(8, 20)
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_resume_from_pickled_algorithm_equals_uninterrupted_run() -> None:
    whole = minimize(ZDT1, NSBBO(), ("n_gen", 25), seed=3)

    algorithm = NSBBO()
    algorithm.setup(ZDT1, termination=("n_gen", 25), seed=3)
    for _ in range(10):
        algorithm.next()
    blob = pickle.dumps(algorithm)  # what a checkpoint file holds (cf. lqr_weights)
    del algorithm
    resumed = pickle.loads(blob)
    while resumed.has_next():
        resumed.next()
    res = resumed.result()

    assert resumed.n_gen == whole.algorithm.n_gen
    np.testing.assert_array_equal(res.F, whole.F)
    np.testing.assert_array_equal(res.X, whole.X)
    assert resumed.evaluator.n_eval == whole.algorithm.evaluator.n_eval


def test_callback_sees_every_generation() -> None:
    class Record(Callback):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__()
            self.generations: list[int] = []

        def notify(self, algorithm: NSBBO) -> None:
            self.generations.append(int(algorithm.n_gen))

    record = Record()
    minimize(ZDT1, NSBBO(pop_size=10), ("n_gen", 5), seed=0, callback=record)
    assert record.generations == [1, 2, 3, 4, 5]


def _elites_after_a_dominating_generation(n_elites: int) -> tuple[np.ndarray, np.ndarray]:
    """The parents' best three and the next population, when every candidate beats every parent."""
    algorithm = NSBBO(pop_size=20, mutation_rate=1.0, n_elites=n_elites)
    algorithm.setup(ZDT1, seed=5)
    algorithm.next()  # the initial population
    pop = algorithm.pop
    best = pop.get("X")[rank_and_crowding_order(pop.get("F"))[:3]]
    off = algorithm.ask()
    assert len(off) == 20
    pareto_set = np.zeros((20, ZDT1.n_var))
    pareto_set[:, 0] = np.linspace(0.0, 1.0, 20)  # ZDT1's optimum: x2..xn = 0
    off.set("X", pareto_set)
    algorithm.evaluator.eval(ZDT1, off)
    algorithm.tell(infills=off)
    return best, algorithm.pop.get("X")


def _contains(rows: np.ndarray, x: np.ndarray) -> bool:
    return bool(np.any(np.all(rows == x, axis=1)))


def test_elites_survive_even_when_dominated() -> None:
    best, after = _elites_after_a_dominating_generation(n_elites=3)
    assert len(after) == 20
    assert all(_contains(after, x) for x in best)
    # without elitism the same step keeps none of them: rank-and-crowding alone would drop them
    best, after = _elites_after_a_dominating_generation(n_elites=0)
    assert not any(_contains(after, x) for x in best)


def test_elites_survive_every_generation() -> None:
    algorithm = NSBBO(pop_size=20, n_elites=3)
    algorithm.setup(ZDT1, termination=("n_gen", 15), seed=5)
    algorithm.next()  # the initial population
    while algorithm.has_next():
        pop = algorithm.pop
        elites = pop.get("X")[rank_and_crowding_order(pop.get("F"))[:3]]
        algorithm.next()
        after = algorithm.pop.get("X")
        assert len(after) == 20
        assert all(_contains(after, x) for x in elites)


def test_mutation_rate_zero_only_recombines_existing_features() -> None:
    algorithm = NSBBO(pop_size=20, mutation_rate=0.0)
    algorithm.setup(ZDT1, seed=2)
    algorithm.next()
    parents = algorithm.pop.get("X")
    off = algorithm.ask().get("X")
    assert 0 < len(off) <= 20
    for d in range(ZDT1.n_var):
        assert set(off[:, d]) <= set(parents[:, d])
    # duplicate elimination: nothing evaluated twice
    assert not np.any(np.all(off[:, None, :] == parents[None, :, :], axis=2))


def test_mutation_rate_one_redraws_every_feature_within_bounds() -> None:
    algorithm = NSBBO(pop_size=20, mutation_rate=1.0)
    algorithm.setup(ZDT1, seed=2)
    algorithm.next()
    parents = algorithm.pop.get("X")
    off = algorithm.ask().get("X")
    assert len(off) == 20
    assert np.all((off >= XL) & (off <= XU))
    for d in range(ZDT1.n_var):
        assert not set(off[:, d]) & set(parents[:, d])


def test_migration_rates_are_linear_in_rank_and_donors_follow_mu() -> None:
    n, d = 5, 4000
    X = np.arange(n, dtype=float)[:, None] * np.ones(d)  # row k holds only the value k
    out = migrate(X, np.random.default_rng(0), 0.0, np.zeros(d), np.full(d, 10.0))
    changed = (out != X).mean(axis=1)
    np.testing.assert_allclose(changed, np.arange(n) / n, atol=0.03)  # lambda_k = k / N
    mu = 1.0 - np.arange(n) / n
    donors = out[n - 1][out[n - 1] != n - 1]
    share = np.bincount(donors.astype(int), minlength=n)[: n - 1] / len(donors)
    np.testing.assert_allclose(share, mu[: n - 1] / mu[: n - 1].sum(), atol=0.03)


def test_single_island_without_mutation_is_unchanged() -> None:
    X = np.array([[0.3, 0.7]])
    out = migrate(X, np.random.default_rng(1), 0.0, np.zeros(2), np.ones(2))
    np.testing.assert_array_equal(out, X)


def test_rank_and_crowding_order_hand_case() -> None:
    F = np.array([[1.0, 1.0], [0.0, 2.0], [2.0, 0.0], [2.0, 2.0], [1.5, 1.5]])
    # front 0 = {0, 1, 2}: the extremes 1 and 2 (infinite crowding, by index) before 0;
    # front 1 = {4}; front 2 = {3}
    assert rank_and_crowding_order(F).tolist() == [1, 2, 0, 4, 3]
    feasible = np.array([True, True, False, True, False])
    cv = np.array([0.0, 0.0, 0.5, 0.0, 0.1])
    # feasible {0, 1, 3} ranked among themselves, then the infeasible by violation
    assert rank_and_crowding_order(F, cv, feasible).tolist() == [0, 1, 3, 4, 2]


def test_constrained_problem_uses_feasibility_first() -> None:
    problem = get_problem("bnh")
    res = minimize(problem, NSBBO(pop_size=30), ("n_gen", 30), seed=4)
    assert res.F is not None and len(res.F) > 5
    assert np.all(res.CV <= 0.0)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"pop_size": 0}, "pop_size"),
        ({"pop_size": -3}, "pop_size"),
        ({"pop_size": 2.5}, "pop_size"),
        ({"mutation_rate": -0.01}, "mutation_rate"),
        ({"mutation_rate": 1.5}, "mutation_rate"),
        ({"mutation_rate": math.nan}, "mutation_rate"),
        ({"n_elites": -1}, "n_elites"),
        ({"pop_size": 10, "n_elites": 11}, "n_elites"),
        ({"pop_size": 10, "n_elites": 10}, "n_elites"),
    ],
)
def test_bad_parameters_name_themselves(kwargs: dict[str, Any], name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        NSBBO(**kwargs)


def test_unbounded_problem_is_refused() -> None:
    class Unbounded(Problem):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__(n_var=2, n_obj=2)

    with pytest.raises(ParameterError, match="problem"):
        minimize(Unbounded(), NSBBO(), ("n_gen", 2), seed=0)


# --- penalty terms (eqs 23, 25-27, 33) -------------------------------------------------------


def test_voltage_penalty_eq23() -> None:
    assert voltage_penalty(19.5, 20.0) == pytest.approx(500.0)
    assert voltage_penalty(20.0, 20.0) == 0.0
    assert voltage_penalty(21.0, 20.0) == 0.0


def test_constraint_violation_eq26() -> None:
    assert constraint_violation(-0.05, -0.04, 1.5) == pytest.approx(0.01**1.5)  # 0.001
    assert constraint_violation(-0.05, -0.04, 2.0) == pytest.approx(1.0e-4)
    assert constraint_violation(-0.04, -0.04) == 0.0
    assert constraint_violation(0.3, -0.04) == 0.0


@pytest.mark.parametrize(
    ("G", "gamma"),
    [
        (0.0, 0.0),
        (0.005, 1.0),
        (0.01, 1.0),  # (0, T1] is closed on the right
        (0.0100001, 3.0),
        (0.02, 3.0),
        (0.03, 10.0),
        (0.05, 20.0),
        (0.07, 50.0),
        (0.09, 50.0),
        (0.5, 100.0),
    ],
)
def test_penalty_weight_eq27_with_eq33_levels(G: float, gamma: float) -> None:
    assert penalty_weight(G) == gamma
    assert penalty_weight(G, THRESHOLDS, WEIGHTS) == gamma


def test_static_penalty_eq25() -> None:
    # violation 0.1 rad -> G = 0.1^1.5 = 0.0316 in (0.02, 0.04] -> gamma = 10
    assert static_penalty(-0.14, -0.04) == pytest.approx(10.0 * 0.1**1.5)
    assert static_penalty(0.0, -0.04) == 0.0
    assert StaticPenalty().f3(-0.14, -0.04) == static_penalty(-0.14, -0.04)
    assert StaticPenalty() == StaticPenalty(BETA, THRESHOLDS, WEIGHTS)


def test_static_penalty_reproduces_table5_extreme_point() -> None:
    # Table V, W = (0, 1, 0): knee hyperextension 6.23 deg, constraint violation 0.0541
    f3 = static_penalty(math.radians(-6.23), RHO_KNEE_RAD)
    assert f3 == pytest.approx(0.0541, rel=0.01)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: constraint_violation(0.0, 0.0, 0.0), "beta"),
        (lambda: constraint_violation(math.nan, 0.0), "q_min"),
        (lambda: penalty_weight(-0.1), "G"),
        (lambda: penalty_weight(0.1, (0.02, 0.01), (1.0, 2.0, 3.0)), "thresholds"),
        (lambda: penalty_weight(0.1, (0.01, 0.02), (1.0, 2.0)), "weights"),
        (lambda: voltage_penalty(math.inf, 20.0), "v_min"),
        (lambda: StaticPenalty(beta=-1.0), "beta"),
        (lambda: StaticPenalty(weights=(1.0,)), "weights"),
    ],
)
def test_bad_penalty_parameters_name_themselves(call: Callable[[], object], name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        call()
