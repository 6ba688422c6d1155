"""LQR input weights for ``ssp4`` by NSGA-II (Gupta et al., section IV, Appendix, Table II).

Decision variables are the ten free entries ``x1 .. x10`` of the symmetric 4 x 4 R of eq. 20
(upper triangle row by row), bounded as eq. 22. R must be positive definite: eq. 21's leading
principal minors ``m_k > 0`` are the constraints, written for pymoo as ``g_k = -m_k / s^k <= 0``
with ``s = 10`` (the upper bound), because the k-th minor scales like R^k and unscaled the
determinant would dwarf the first minor.

Objectives are the normalized RMS tracking errors (%) of theta1, theta2 and thetaA (the paper
drops phi, which stayed under 1 %), from either

* the paper's own response surfaces, eqs 24-26 (``paper_surrogates``), which reproduce Table II;
* or response surfaces we fit ourselves (route ``doe``, the paper's route 1): a Box-Behnken design
  at the paper's levels, simulated, a full quadratic per objective; the front is re-simulated;
* or simulations of the ``ssp4`` scenario with the candidate R (``simulated_errors``), all of a
  generation in one batched run (``exo_sim.batch``); an R that is not positive definite is
  not simulated and scores ``INFEASIBLE_ERROR``.

The surrogates are quadratics fitted inside the paper's design box (diagonal 5-10, off-diagonal
0-2; ``DESIGN_LOW``, ``DESIGN_HIGH``) and the search bounds of eq. 22 reach far outside it: there
they extrapolate. Every point of Table II lies outside the box (its x1 is 0.079-5.344, its x5
0.005-9.927), so the paper searched eq. 22's bounds, and so do we by default (``bounds="paper"``;
``bounds="design"`` searches the box alone). Two readings where the paper is silent:

* **No negative errors.** Outside the box the surfaces go below zero (measured without this
  rule: 30-40 of a 100 x 100 front's points, down to R1 -0.37 %, R3 -2.2 %); an NRMSE cannot be
  negative, so a point whose objectives are negative is infeasible (three more constraints,
  ``-f <= 0``), not a better one. Simulated objectives are never negative, so the rule changes
  nothing there.
* **The default budget** (``default_budget``): 100 x 100 on the surfaces. Measured against Table
  II by dominance (``against_table2``, seeds 1-3, 2026-12-23): 40 x 30 leaves 37-39 of its 40
  points dominated by a printed Table II point (35-40 by Table II's own R on the same surfaces);
  100 x 100 leaves 12-16 of its 100 (2-12), and larger budgets do no better (200 x 500: 12-37 of
  200, 5-17), so 100 x 100 is where the front reaches the paper's (about 1.6 s). Inside the
  design's box alone no front reaches it (every point dominated; R2 stays above 6.1 %). A
  simulated evaluation costs a simulation (about 0.14 s on one core), so route ``simulation``
  keeps 40 x 30.

Each front point outside the box is marked (``TuneResult.outside_design_box``): its errors are
extrapolated and must be re-simulated before they are believed.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from functools import lru_cache, partial
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
from numpy.typing import NDArray
from pymoo.core.problem import Problem

from exo_controllers.config import ControllerConfig
from exo_controllers.laws.lqr import GainScheduledLqr, weight_matrix
from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_tuner.optim.checkpoint import load_checkpoint, save_checkpoint
from exo_tuner.optim.doe import QuadraticSurface, box_behnken, decode
from exo_tuner.optim.executors import evaluation_pool, worker_count

FloatArray = NDArray[np.float64]

LOWER = np.array([0.001, 0.0, 0.0, 0.0, 0.001, 0.0, 0.0, 0.001, 0.0, 0.001])  # eq. 22
UPPER = np.full(10, 10.0)
CONSTRAINT_SCALE = 10.0
INFEASIBLE_ERROR = 1.0e3  # %, the objective of an R that is not positive definite (not simulated)
DIAGONAL = (0, 4, 7, 9)  # x1, x5, x8, x10
# The Box-Behnken design's box (section IV.A): diagonal 5-10, off-diagonal 0-2.
DESIGN_LOW = np.where(np.isin(np.arange(10), DIAGONAL), 5.0, 0.0)
DESIGN_HIGH = np.where(np.isin(np.arange(10), DIAGONAL), 10.0, 2.0)
BOUNDS = ("paper", "design")  # eq. 22's bounds, or the design's box


def default_budget(route: str) -> tuple[int, int]:
    """Population and generations when none are given: see the module's docstring."""
    return (40, 30) if route == "simulation" else (100, 100)


def in_design_box(x: FloatArray) -> NDArray[np.bool_]:
    """Per row of ``x``: inside the box the response surfaces were fitted in (ends included)."""
    rows = np.atleast_2d(x)
    return np.asarray(((rows >= DESIGN_LOW) & (rows <= DESIGN_HIGH)).all(axis=1))


# Eqs 24-26: {monomial: coefficient}, a monomial being the 1-based variable indices multiplied.
_R1: dict[tuple[int, ...], float] = {
    (): 0.716, (1,): 0.024, (2,): 0.312, (3,): -0.065, (4,): 0.095, (5,): 0.087, (6,): 0.296,
    (7,): -0.106, (8,): -0.139, (9,): 0.14, (10,): -0.021, (1, 2): -0.03, (1, 3): 0.009,
    (1, 4): -0.011, (2, 3): -0.039, (2, 4): 0.032, (2, 5): 0.018, (2, 6): 0.017, (2, 7): -0.025,
    (2, 9): 0.024, (2, 10): -0.013, (3, 4): -0.022, (3, 5): -0.01, (3, 7): 0.016, (3, 8): 0.011,
    (3, 9): -0.020, (3, 10): 0.011, (4, 5): 0.018, (4, 8): -0.006, (4, 9): 0.022,
    (4, 10): -0.011, (5, 6): -0.01, (5, 8): -0.014, (5, 9): 0.026, (5, 10): -0.011,
    (6, 8): -0.015, (7, 8): 0.01, (7, 9): -0.024, (8, 9): -0.021, (8, 10): 0.008,
    (9, 10): -0.02, (2, 2): 0.024, (5, 5): 0.008, (8, 8): 0.009, (9, 9): 0.024, (10, 10): 0.003,
}  # fmt: skip
_R2: dict[tuple[int, ...], float] = {
    (): 7.354, (1,): 0.426, (2,): 0.097, (3,): -0.009, (4,): -0.272, (5,): -0.003, (6,): -0.04,
    (7,): 0.007, (8,): -0.335, (9,): -0.049, (10,): -0.037, (1, 2): 0.009, (1, 3): 0.009,
    (1, 4): 0.014, (1, 5): 0.001, (1, 7): -0.004, (1, 8): 0.003, (1, 9): -0.005, (1, 10): 0.001,
    (2, 5): -0.007, (2, 7): 0.016, (2, 8): -0.003, (2, 9): 0.005, (3, 4): 0.01, (3, 5): -0.004,
    (3, 6): -0.015, (3, 8): -0.004, (3, 10): -0.004, (4, 8): -0.003, (4, 10): 0.009,
    (5, 9): 0.004, (5, 10): -0.001, (6, 7): 0.006, (6, 8): -0.003, (6, 9): -0.007,
    (8, 9): -0.006, (8, 10): -0.002, (9, 10): 0.003, (1, 1): -0.019, (2, 2): -0.024,
    (3, 3): 0.014, (4, 4): -0.01, (6, 6): 0.024, (8, 8): 0.013, (9, 9): 0.022, (10, 10): 0.002,
}  # fmt: skip
_R3: dict[tuple[int, ...], float] = {
    (): 14.893, (1,): 0.973, (2,): 2.919, (3,): -1.124, (4,): 1.03, (5,): 1.615, (6,): -0.358,
    (7,): 0.588, (8,): -1.463, (9,): 1.607, (10,): -1.485, (1, 2): -0.092, (1, 3): 0.089,
    (1, 4): -0.071, (1, 5): 0.075, (1, 7): 0.022, (1, 8): -0.016, (1, 9): 0.018, (1, 10): -0.021,
    (2, 5): -0.029, (2, 6): 0.048, (2, 7): -0.05, (2, 10): -0.066, (3, 4): -0.054,
    (3, 6): -0.143, (3, 7): 0.073, (4, 6): 0.11, (4, 7): -0.08, (4, 8): -0.015, (5, 7): -0.056,
    (5, 10): -0.035, (6, 8): 0.045, (6, 10): -0.024, (7, 8): -0.015, (8, 9): -0.11,
    (8, 10): 0.057, (9, 10): -0.065, (1, 1): -0.049, (2, 2): -0.073, (4, 4): 0.092,
    (5, 5): -0.068, (7, 7): 0.084, (8, 8): 0.033, (9, 9): 0.162, (10, 10): 0.059,
}  # fmt: skip


def _polynomial(terms: dict[tuple[int, ...], float]) -> Callable[[FloatArray], FloatArray]:
    keys = list(terms)
    coeffs = np.array([terms[k] for k in keys])

    def evaluate(x: FloatArray) -> FloatArray:
        x = np.atleast_2d(x)
        cols = [np.prod(x[:, [i - 1 for i in k]], axis=1) if k else np.ones(len(x)) for k in keys]
        return np.asarray(np.column_stack(cols) @ coeffs)

    return evaluate


_SURROGATES = tuple(_polynomial(t) for t in (_R1, _R2, _R3))


def paper_surrogates(x: FloatArray) -> FloatArray:
    """Eqs 24-26: NRMSE (%) of theta1, theta2, thetaA for each row of ``x``, shape (N, 3)."""
    return np.column_stack([f(x) for f in _SURROGATES])


def r_matrix(x: FloatArray) -> FloatArray:
    """Eq. 20: the symmetric R of one decision vector."""
    r = np.zeros((4, 4))
    r[np.triu_indices(4)] = x
    return np.asarray(r + np.triu(r, 1).T)


def scaled_minor_constraints(x: FloatArray) -> FloatArray:
    """``-m_k / s^k`` for k = 1..4 (eq. 21), each row of ``x``; feasible when all are <= 0."""
    x = np.atleast_2d(x)
    out = np.empty((len(x), 4))
    for i, row in enumerate(x):
        r = r_matrix(row)
        for k in range(1, 5):
            out[i, k - 1] = -np.linalg.det(r[:k, :k]) / CONSTRAINT_SCALE**k
    return out


@lru_cache(maxsize=4)
def _template_law(controller: ControllerConfig) -> GainScheduledLqr:
    """The scenario's ``lqr`` law, made once per process; each R reweights it."""
    from exo_controllers.config import build_law

    law = build_law(controller)
    if not isinstance(law, GainScheduledLqr):
        raise ParameterError("controller", controller.controller, "the weights are lqr's")
    return law


def scenario_lqr(plant_config: PlantConfig) -> ControllerConfig:
    """The ``lqr`` controller of a scenario that names none but the plant (the defaults)."""
    return ControllerConfig(
        model=plant_config.model,
        phases=plant_config.phases,
        control_period_s=plant_config.control_period_s,
    )


def simulated_errors(
    x: FloatArray, plant_config: PlantConfig, controller: ControllerConfig | None = None
) -> FloatArray:
    """NRMSE (%) of theta1, theta2, thetaA from ``ssp4`` runs with each row's R, batched.

    ``controller``: the scenario's ``lqr`` (its Q, nodes, mass scale); each row replaces its R.
    None: ``scenario_lqr(plant_config)``.
    """
    from exo_core.records import run_data_from_trajectory
    from exo_scoring.metrics import score
    from exo_sim.batch import run_batch

    rows = np.atleast_2d(x)
    out = np.full((len(rows), 3), INFEASIBLE_ERROR)
    feasible = np.flatnonzero((scaled_minor_constraints(rows) < 0.0).all(axis=1))
    if not len(feasible):
        return out  # no R to design with: NSGA-II ranks these by their constraint violation
    template = _template_law(controller or scenario_lqr(plant_config))
    laws = [
        template.reweighted(
            template.q_weight, weight_matrix("R", tuple(float(v) for v in rows[i]), 4)
        )
        for i in feasible
    ]
    trajectories = run_batch([plant_config] * len(laws), laws)
    for i, traj in zip(feasible, trajectories, strict=True):
        table = score(run_data_from_trajectory(traj))
        out[i] = [table.joints[j].nrmse_percent for j in (1, 2, 3)]
    return out


def simulated_errors_on(
    x: FloatArray,
    plant_config: PlantConfig,
    executor: Executor | None,
    chunks: int = 1,
    controller: ControllerConfig | None = None,
) -> FloatArray:
    """``simulated_errors`` with the rows split into ``chunks`` batches mapped on ``executor``.

    Each row's batched simulation does not depend on the other rows in its batch (the batched
    core is row-wise), so the result equals the in-process one (tested).
    """
    rows = np.atleast_2d(x)
    if executor is None or chunks <= 1 or len(rows) < 2:
        return simulated_errors(rows, plant_config, controller)
    parts = np.array_split(rows, min(chunks, len(rows)))
    fn = partial(simulated_errors, plant_config=plant_config, controller=controller)
    return np.vstack(list(executor.map(fn, parts)))


class LqrWeightProblem(Problem):  # type: ignore[misc]
    """Minimize the three NRMSEs over ``x1 .. x10`` with R positive definite (eqs 20-22).

    Seven constraints: eq. 21's four minors, and the three objectives not negative (see the
    module's docstring). ``bounds``: eq. 22's (``paper``) or the design's box (``design``).
    """

    def __init__(
        self, objectives: Callable[[FloatArray], FloatArray], bounds: str = "paper"
    ) -> None:
        if bounds not in BOUNDS:
            raise ParameterError("bounds", bounds, f"must be one of {', '.join(BOUNDS)}")
        low, high = (LOWER, UPPER) if bounds == "paper" else (DESIGN_LOW, DESIGN_HIGH)
        super().__init__(n_var=10, n_obj=3, n_ieq_constr=7, xl=low, xu=high)
        self._objectives = objectives

    def _evaluate(self, x: FloatArray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        f = self._objectives(x)
        out["F"] = f
        out["G"] = np.hstack((scaled_minor_constraints(x), -f))


@dataclass(frozen=True)
class DoeFit:
    """Route 1's design, its simulations and the fitted response surfaces."""

    runs: int
    center_points: int
    r2: tuple[float, float, float]
    adjusted_r2: tuple[float, float, float]
    surfaces: tuple[QuadraticSurface, QuadraticSurface, QuadraticSurface]


@dataclass(frozen=True)
class TuneResult:
    """The non-dominated set: objectives ``f`` (N, 3), variables ``x`` (N, 10), and the pick.

    ``resimulated`` (route ``doe``): the front's errors from simulations, to set against the
    surrogate's ``f``. ``table2``: Table II's 11 R (``TABLE2_X``) under the same objectives, to
    compare the front with the paper's points on this route's terms. ``bounds``: the search's.
    """

    f: FloatArray
    x: FloatArray
    chosen: int
    route: str
    seed: int
    evaluations: int
    doe: DoeFit | None = None
    resimulated: FloatArray | None = None
    table2: FloatArray | None = None
    bounds: str = "paper"

    @property
    def outside_design_box(self) -> tuple[bool, ...]:
        """Per front point: outside the box the surfaces were fitted in (extrapolated errors)."""
        return tuple(bool(v) for v in ~in_design_box(self.x))


def fit_doe_surrogates(
    plant_config: PlantConfig,
    center_points: int = 6,
    executor: Executor | None = None,
    chunks: int = 1,
    controller: ControllerConfig | None = None,
) -> DoeFit:
    """The paper's route 1: design, simulate, fit.

    A Box-Behnken design over the ten entries at the paper's levels (diagonal 5 and 10,
    off-diagonal 0 and 2), one batched simulation of every run, and a full quadratic response
    surface per objective.
    """
    x = decode(box_behnken(10, center_points), DESIGN_LOW, DESIGN_HIGH)
    y = simulated_errors_on(x, plant_config, executor, chunks, controller)
    surfaces = tuple(QuadraticSurface.fit(x, y[:, j]) for j in range(3))
    return DoeFit(
        len(x),
        center_points,
        tuple(s.r2 for s in surfaces),  # type: ignore[arg-type]
        tuple(s.adjusted_r2 for s in surfaces),  # type: ignore[arg-type]
        surfaces,  # type: ignore[arg-type]
    )


def tune_lqr_weights(
    route: str,
    seed: int,
    pop_size: int | None = None,
    generations: int | None = None,
    plant_config: PlantConfig | None = None,
    progress: Callable[[int, int, FloatArray], None] | None = None,
    checkpoint: Path | None = None,
    resume: Path | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    controller: ControllerConfig | None = None,
    bounds: str = "paper",
) -> TuneResult:
    """NSGA-II (pymoo) on the paper's surrogates or on simulations; seeded, deterministic.

    ``pop_size``, ``generations``: None takes ``default_budget(route)``; ``bounds``: eq. 22's
    (``paper``) or the design's box (``design``).

    The chosen point minimizes the sum of the three normalized objectives (each divided by its
    range over the front): a neutral pick; the whole front is returned. ``checkpoint`` saves the
    algorithm after every generation; ``resume`` continues from such a file (to ``generations``
    in all), and a resumed run equals an uninterrupted one (tested). Simulations run in-process,
    on ``workers`` spawned processes, or on the Dask cluster at ``scheduler``
    (``optim.executors``); the front is the same wherever they run (tested).
    """
    pop, gen = default_budget(route)
    pop = pop if pop_size is None else pop_size
    gen = gen if generations is None else generations
    with evaluation_pool(workers, scheduler) as executor:
        return _tune(
            route, seed, pop, gen, plant_config, progress, checkpoint, resume, executor,
            worker_count(executor, workers), controller, bounds,
        )  # fmt: skip


def _tune(
    route: str,
    seed: int,
    pop_size: int,
    generations: int,
    plant_config: PlantConfig | None,
    progress: Callable[[int, int, FloatArray], None] | None,
    checkpoint: Path | None,
    resume: Path | None,
    executor: Executor | None,
    chunks: int,
    controller: ControllerConfig | None = None,
    bounds: str = "paper",
) -> TuneResult:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.termination import get_termination

    cfg = plant_config if plant_config is not None else PlantConfig()
    doe: DoeFit | None = None
    if route == "paper":
        objectives: Callable[[FloatArray], FloatArray] = paper_surrogates
    elif route == "simulation":
        objectives = lambda x: simulated_errors_on(x, cfg, executor, chunks, controller)  # noqa: E731
    elif route == "doe":
        doe = fit_doe_surrogates(cfg, executor=executor, chunks=chunks, controller=controller)
        fitted = doe.surfaces
        objectives = lambda x: np.column_stack([s.predict(x) for s in fitted])  # noqa: E731
    else:
        raise ParameterError("route", route, "must be 'paper', 'doe' or 'simulation'")
    if pop_size < 4 or generations < 1:
        raise ParameterError("pop_size/generations", (pop_size, generations), "need >= 4 and >= 1")
    # Half the first population from the paper's design box (diagonal 5-10, off-diagonal 0-2,
    # nearly always positive definite), half uniform in the bounds of eq. 22: a uniform start
    # alone is almost never positive definite, and NSGA-II would spend its first generations
    # only finding feasibility.
    problem = LqrWeightProblem(objectives, bounds)
    rng = np.random.default_rng(seed)
    half = pop_size // 2
    start = np.vstack(
        (
            rng.uniform(DESIGN_LOW, DESIGN_HIGH, (half, 10)),
            rng.uniform(problem.xl, problem.xu, (pop_size - half, 10)),
        )
    )
    # The bounds, and the constraints with them, are part of a checkpoint's settings: one made
    # before the objectives became constraints (four of them, no bounds key) is refused.
    settings = {"route": route, "seed": seed, "pop_size": pop_size, "bounds": bounds}
    if resume is not None:
        algorithm = load_checkpoint(resume, settings, _fail)
        algorithm.problem = problem
        algorithm.termination = get_termination("n_gen", generations)
    else:
        algorithm = NSGA2(pop_size=pop_size, sampling=start)
        algorithm.setup(problem, termination=("n_gen", generations), seed=seed, verbose=False)
    while algorithm.has_next():
        algorithm.next()
        if progress is not None:
            front = algorithm.opt.get("F")
            best = np.min(front, axis=0) if len(front) else np.full(3, np.nan)
            # pymoo counts the generation under way: n_gen - 1 are done (the first, the
            # initial population, is generation 1 of ``generations``).
            progress(int(algorithm.n_gen) - 1, int(algorithm.evaluator.n_eval), best)
        if checkpoint is not None:
            save_checkpoint(checkpoint, algorithm, settings)
    res = algorithm.result()
    if res.X is None:
        raise ParameterError(
            "generations", generations, "found no positive definite R; raise --gen or --pop"
        )
    f = np.atleast_2d(np.asarray(res.F, dtype=float))
    x = np.atleast_2d(np.asarray(res.X, dtype=float))
    span = np.ptp(f, axis=0)
    span[span == 0.0] = 1.0
    chosen = int(np.argmin(((f - f.min(axis=0)) / span).sum(axis=1)))
    resimulated = (
        simulated_errors_on(x, cfg, executor, chunks, controller) if doe is not None else None
    )
    evaluations = int(algorithm.evaluator.n_eval)
    table2 = objectives(TABLE2_X)
    return TuneResult(f, x, chosen, route, seed, evaluations, doe, resimulated, table2, bounds)


# Table II of the paper: the objectives R1..R3 (%) and the variables x1..x10 of its 11 Pareto
# points, one row each; drawn beside ours and evaluated under each route's objectives.
TABLE2_F = np.array(
    [
        [0.555, 0.802, 0.764, 0.355, 0.105, 0.54, 0.429, 0.019, 0.434, 0.241, 0.021],
        [4.335, 4.638, 4.653, 4.721, 5.016, 4.631, 4.793, 5.563, 4.821, 4.775, 5.545],
        [7.611, 0.178, 0.252, 4.074, 5.486, 1.841, 2.606, 8.206, 0.840, 5.036, 8.164],
    ]
).T
TABLE2_X = np.array(
    [
        [0.445, 0.362, 0.355, 0.106, 0.124, 0.506, 0.079, 5.344, 0.296, 0.109, 5.344],
        [0.001, 0.000, 0.000, 0.000, 0.000, 0.002, 0.001, 0.018, 0.000, 0.001, 0.003],
        [1.021, 1.548, 1.548, 0.604, 0.569, 1.441, 0.637, 3.456, 1.561, 0.450, 3.335],
        [1.943, 1.127, 1.119, 0.560, 0.040, 1.692, 0.208, 7.068, 0.672, 0.554, 7.143],
        [9.927, 0.134, 0.133, 1.811, 1.195, 0.220, 0.760, 0.056, 0.039, 1.793, 0.005],
        [1.741, 0.283, 0.141, 0.084, 0.002, 0.004, 0.019, 0.001, 0.086, 0.019, 0.001],
        [0.026, 0.036, 0.034, 1.883, 2.182, 0.099, 1.673, 0.003, 0.043, 2.406, 0.003],
        [9.992, 9.995, 9.967, 9.986, 9.997, 9.999, 9.998, 9.999, 9.874, 9.991, 9.890],
        [1.291, 1.725, 1.814, 2.705, 3.863, 2.769, 2.778, 3.027, 2.743, 3.246, 2.757],
        [9.968, 9.488, 9.492, 9.798, 6.047, 9.272, 9.714, 9.759, 6.423, 9.973, 9.969],
    ]
).T


@dataclass(frozen=True)
class AgainstTable2:
    """A front's objectives against Table II's 11 points (all minimized; Pareto dominance).

    Attributes:
        table2_dominated: per Table II point, whether some point of the front dominates it.
        front_dominated: per front point, whether some Table II point dominates it.
    """

    table2_dominated: tuple[bool, ...]
    front_dominated: tuple[bool, ...]

    def summary(self, label: str = "against Table II") -> str:
        """One line: how many of each side the other dominates."""
        return (
            f"{label}: the front dominates {sum(self.table2_dominated)} of its "
            f"{len(self.table2_dominated)} points; {sum(self.front_dominated)} of the front's "
            f"{len(self.front_dominated)} are dominated by one of them"
        )


def _dominates(a: FloatArray, b: FloatArray) -> bool:
    """``a`` is no worse than ``b`` in every objective and better in one (minimizing)."""
    return bool(np.all(a <= b) and np.any(a < b))


def against_table2(f: FloatArray, table2: FloatArray | None = None) -> AgainstTable2:
    """Compare a front (rows: points, columns R1..R3 in %) with the paper's Table II.

    ``table2``: Table II's points as another set of objectives gives them (``TuneResult.table2``:
    its R under the route's objectives); None, the printed ``TABLE2_F``.
    """
    front = np.atleast_2d(np.asarray(f, dtype=float))
    points = TABLE2_F if table2 is None else np.atleast_2d(np.asarray(table2, dtype=float))
    return AgainstTable2(
        tuple(any(_dominates(p, t) for p in front) for t in points),
        tuple(any(_dominates(t, p) for t in points) for p in front),
    )


def plot_front(result: TuneResult, path: str) -> None:
    """Pairwise views of the front (PNG), the paper's Table II points and the chosen one marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = ("R1: theta1 NRMSE [%]", "R2: theta2 NRMSE [%]", "R3: thetaA NRMSE [%]")
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, (i, j) in zip(axes, ((0, 1), (0, 2), (1, 2)), strict=True):
        ax.scatter(result.f[:, i], result.f[:, j], s=12, label=f"front ({result.route})")
        if result.resimulated is not None:
            ax.scatter(
                result.resimulated[:, i],
                result.resimulated[:, j],
                s=12,
                marker="x",
                label="front re-simulated",
            )
        ax.scatter(TABLE2_F[:, i], TABLE2_F[:, j], s=30, marker="^", label="paper, Table II")
        c = result.chosen
        ax.scatter(
            [result.f[c, i]],
            [result.f[c, j]],
            s=80,
            facecolors="none",
            edgecolors="k",
            label="chosen",
        )
        ax.set_xlabel(names[i])
        ax.set_ylabel(names[j])
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fail(name: str, value: object, rule: str) -> NoReturn:
    """Raise this module's parameter error (for ``load_checkpoint``)."""
    raise ParameterError(name, value, rule)
