"""NSBBO: biogeography-based optimization with non-dominated sorting, as a pymoo algorithm.

Khademi et al. (2018) tune the knee impedance with NSBBO (section V; Table IV: population 50,
mutation rate 0.04, 2 elites, 400 or 700 generations). BBO is Simon's (2013, ch. 14): every
candidate is an island, a better island shares its features (decision variables) more often
and receives them less often; non-dominated sorting (ch. 20) supplies "better" for several
objectives. One generation here:

1. **Rank.** The population is ordered best first by non-dominated rank (pymoo's
   ``NonDominatedSorting``), ties within a front broken by larger crowding distance (NSGA-II's,
   computed per front), remaining ties by position; ``rank_and_crowding_order``. With
   constraints (``n_ieq_constr`` or ``n_eq_constr`` > 0) pymoo's feasibility-first rule applies:
   the feasible points, ranked as above, come before every infeasible one, and the infeasible
   ones are ordered by constraint violation CV. The paper itself turns its hyperextension
   constraint into a third objective (static penalty, eqs 25-27, ``exo_scoring.penalty``), so
   its problem is unconstrained and only the first rule acts.
2. **Migration rates**, linear in the rank position ``k = 0 .. N-1`` (0 best): immigration
   ``lambda_k = k / N`` and emigration ``mu_k = 1 - lambda_k``. The best island never
   immigrates (``lambda_0 = 0``) and the worst still emigrates (``mu_{N-1} = 1 / N > 0``).
3. **Migration.** Every island k, elites included, yields one candidate: each feature is, with
   probability ``lambda_k``, replaced by that feature of an emigrating island j != k drawn by
   roulette wheel on ``mu`` (probability ``mu_j / sum_{i != k} mu_i``). Donors are read from the
   generation's population as it was before any migration (no island receives a feature that
   was itself just immigrated).
4. **Mutation.** Each feature of each candidate is, with probability ``mutation_rate``, redrawn
   uniformly within the problem's bounds (so the problem needs finite bounds).
5. **Evaluation** of the candidates that differ from each other and from the population
   (pymoo's duplicate elimination, on by default: an unchanged best island costs nothing). A
   generation therefore evaluates at most N points, often fewer.
6. **Survival.** The ``n_elites`` first islands of step 1 pass unchanged. The other
   ``N - n_elites`` places go to the best of the rest of the population together with the new
   candidates, chosen by pymoo's ``RankAndCrowding`` (NSGA-II survival: whole fronts, the front
   that does not fit cut by crowding distance; feasibility first with constraints). With
   ``n_elites = 0`` this is exactly NSGA-II's (mu + lambda) survival. An elite is kept even when
   a new candidate dominates it (classic BBO elitism); the reported optimum
   (``algorithm.opt``, ``result().F``) is still only the non-dominated points.

Every random draw comes from the algorithm's ``random_state`` (a ``numpy.random.Generator`` that
pymoo builds from ``seed`` in ``setup``): the same seed gives the same front, and a copied or
pickled algorithm continues exactly as the original would (tested). Population size, mutation
rate and elites are set here; the number of generations is the caller's termination, e.g.
``minimize(problem, NSBBO(), ("n_gen", 400), seed=1)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pymoo.algorithms.base.genetic import GeneticAlgorithm
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.operators.survival.rank_and_crowding import RankAndCrowding
from pymoo.operators.survival.rank_and_crowding.metrics import get_crowding_function
from pymoo.util.display.multi import MultiObjectiveOutput
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from exo_core.errors import ParameterError

FloatArray = NDArray[np.float64]
IndexArray = NDArray[np.intp]

POP_SIZE = 50  # Table IV
MUTATION_RATE = 0.04  # Table IV, per feature
N_ELITES = 2  # Table IV


def rank_and_crowding_order(
    F: ArrayLike, cv: ArrayLike | None = None, feasible: ArrayLike | None = None
) -> IndexArray:
    """Indices of the rows of ``F``, best first, by non-dominated rank and crowding distance.

    Within a front, a larger crowding distance (NSGA-II's, computed on that front alone; infinite
    for its extreme points) comes first; equal rank and crowding keep their row order. When
    ``feasible`` is given, the feasible rows (ordered so) precede the infeasible ones, which are
    ordered by ``cv`` ascending (pymoo's feasibility-first rule).

    Args:
        F: Objectives, shape (N, M), minimized.
        cv: Constraint violation per row, shape (N,); needed with ``feasible``.
        feasible: Feasibility per row, shape (N,); ``None`` means all feasible.

    Returns:
        A permutation of ``range(N)``.
    """
    f = np.asarray(F, dtype=float)
    n = len(f)
    if feasible is None:
        return _order_by_rank(f)
    ok = np.asarray(feasible, dtype=bool).reshape(n)
    violation = np.asarray(cv, dtype=float).reshape(n)
    good, bad = np.flatnonzero(ok), np.flatnonzero(~ok)
    bad = bad[np.argsort(violation[bad], kind="stable")]
    return np.concatenate((good[_order_by_rank(f[good])], bad)).astype(np.intp)


def _order_by_rank(f: FloatArray) -> IndexArray:
    n = len(f)
    if n == 0:
        return np.empty(0, dtype=np.intp)
    rank = np.empty(n, dtype=np.intp)
    crowding = np.empty(n)
    crowding_function = get_crowding_function("cd")
    for k, front in enumerate(NonDominatedSorting().do(f)):
        rank[front] = k
        crowding[front] = crowding_function.do(f[front], n_remove=0)
    # np.lexsort: the last key is the primary one.
    return np.lexsort((np.arange(n), -crowding, rank)).astype(np.intp)


def migrate(
    X: FloatArray, rng: np.random.Generator, mutation_rate: float, xl: FloatArray, xu: FloatArray
) -> FloatArray:
    """One BBO migration and mutation step on a population sorted best first (steps 2-4).

    Args:
        X: Decision variables, shape (N, D), row 0 the best island.
        rng: Source of every random draw.
        mutation_rate: Probability that a feature is redrawn uniformly in ``[xl, xu]``.
        xl: Lower bounds, shape (D,).
        xu: Upper bounds, shape (D,).

    Returns:
        The N candidates, row k from island k.
    """
    n, d = X.shape
    lam = np.arange(n) / n
    mu = 1.0 - lam
    immigrate = rng.random((n, d)) < lam[:, None]
    out = X.copy()
    for k in range(n):
        features = np.flatnonzero(immigrate[k])
        if features.size == 0:
            continue
        p = mu.copy()
        p[k] = 0.0
        donors = rng.choice(n, size=features.size, p=p / p.sum())
        out[k, features] = X[donors, features]
    mutate = rng.random((n, d)) < mutation_rate
    redraw = xl + (xu - xl) * rng.random((n, d))
    out[mutate] = redraw[mutate]
    return out


class NSBBO(GeneticAlgorithm):  # type: ignore[misc]
    """Non-dominated sorting biogeography-based optimization (module docstring: the steps).

    A pymoo algorithm: it runs under ``pymoo.optimize.minimize`` with any termination, ``seed``,
    callback, ``save_history`` or ask-and-tell, and can be copied or pickled between
    generations.
    """

    pop: Population  # the islands of the current generation (pymoo's attribute)

    def __init__(
        self,
        pop_size: int = POP_SIZE,
        mutation_rate: float = MUTATION_RATE,
        n_elites: int = N_ELITES,
        sampling: Any = None,
        eliminate_duplicates: bool = True,
        **kwargs: Any,
    ) -> None:
        """Configure; nothing random happens until pymoo calls ``setup`` with the seed.

        Args:
            pop_size: Number of islands N, >= 1 (Table IV: 50).
            mutation_rate: Per-feature probability of a uniform redraw, in [0, 1] (Table IV:
                0.04).
            n_elites: Islands passed unchanged to the next generation, 0 <= n_elites <
                pop_size (Table IV: 2). ``n_elites == pop_size`` is refused because no new
                candidate could ever survive.
            sampling: Initial population as pymoo accepts it (a ``Sampling``, an array of X or
                a ``Population``); default uniform within the bounds.
            eliminate_duplicates: Skip evaluating candidates equal to one another or to a
                member of the population.
            **kwargs: pymoo ``Algorithm`` options (``termination``, ``callback``, ``seed``,
                ``verbose``, ``save_history``, ...).

        Raises:
            ParameterError: A parameter breaks its rule; the message names it.
        """
        _check_parameters(pop_size, mutation_rate, n_elites)
        kwargs.setdefault("output", MultiObjectiveOutput())
        super().__init__(
            pop_size=pop_size,
            sampling=FloatRandomSampling() if sampling is None else sampling,
            survival=RankAndCrowding(),
            eliminate_duplicates=eliminate_duplicates,
            advance_after_initial_infill=True,
            **kwargs,
        )
        self.mutation_rate = float(mutation_rate)
        self.n_elites = n_elites

    def _setup(self, problem: Problem, **kwargs: Any) -> None:
        bounded = problem.has_bounds()
        if bounded:
            xl, xu = (
                np.broadcast_to(np.asarray(b, dtype=float), (problem.n_var,))
                for b in problem.bounds()
            )
            bounded = bool(np.all(np.isfinite(xl)) and np.all(np.isfinite(xu)) and np.all(xl <= xu))
        if not bounded:
            raise ParameterError(
                "problem",
                type(problem).__name__,
                "NSBBO mutates by a uniform redraw within the bounds, so xl and xu must be "
                "finite with xl <= xu",
            )
        self._xl, self._xu = xl.copy(), xu.copy()

    def _order(self, pop: Population) -> IndexArray:
        F = pop.get("F")
        if not self.problem.has_constraints():
            return rank_and_crowding_order(F)
        cv, feasible = pop.get("CV", "FEAS")
        return rank_and_crowding_order(F, cv[:, 0], feasible[:, 0])

    def _infill(self) -> Population | None:
        order = self._order(self.pop)
        X = np.asarray(self.pop.get("X"), dtype=float)[order]
        candidates = migrate(X, self.random_state, self.mutation_rate, self._xl, self._xu)
        off = Population.new(X=candidates)
        off = self.repair(self.problem, off, random_state=self.random_state)
        off = self.eliminate_duplicates.do(off, self.pop)
        if len(off) == 0:
            return None  # nothing new this generation; the next one draws again
        return off

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        order = self._order(self.pop)
        n_keep = min(self.n_elites, len(order))
        elites, rest = self.pop[order[:n_keep]], self.pop[order[n_keep:]]
        pool = rest if infills is None else Population.merge(rest, infills)
        survivors = self.survival.do(
            self.problem,
            pool,
            n_survive=self.pop_size - n_keep,
            algorithm=self,
            random_state=self.random_state,
            **kwargs,
        )
        self.pop = Population.merge(elites, survivors)


def _check_parameters(pop_size: int, mutation_rate: float, n_elites: int) -> None:
    if isinstance(pop_size, bool) or not isinstance(pop_size, int | np.integer) or pop_size < 1:
        raise ParameterError("pop_size", pop_size, "must be an integer >= 1")
    if not (isinstance(mutation_rate, int | float | np.floating) and 0.0 <= mutation_rate <= 1.0):
        raise ParameterError("mutation_rate", mutation_rate, "must be a probability in [0, 1]")
    if isinstance(n_elites, bool) or not isinstance(n_elites, int | np.integer) or n_elites < 0:
        raise ParameterError("n_elites", n_elites, "must be an integer >= 0")
    if n_elites >= pop_size:
        raise ParameterError(
            "n_elites",
            n_elites,
            f"must be < pop_size = {pop_size} (with every island an elite no new candidate "
            "could survive)",
        )
