"""NSBBO (Table IV) over eq. 28, the control-rate check of its front, and the chosen point.

Evaluation runs in-process (``workers = 1``), on a pool of ``workers`` spawned processes, on
an existing Dask cluster (``scheduler``), or on any ``concurrent.futures.Executor`` the caller
passes; the front does not depend on the number of workers (tested). The same seed gives the
same front; a run resumed from a checkpoint equals an uninterrupted one (tested).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from exo_controllers.laws.impedance import ImpedanceParams
from exo_core.units import FloatArray
from exo_tuner.impedance.evaluation import SCORE_FIELDS, ImpedanceTuningProblem, evaluate_many
from exo_tuner.impedance.settings import ImpedanceTuningConfig, _bad
from exo_tuner.impedance.variables import decode
from exo_tuner.optim.checkpoint import load_checkpoint, save_checkpoint
from exo_tuner.optim.executors import evaluation_pool
from exo_tuner.optim.fronts import closest_weights, pseudo_weights

# The control-rate check: the front walked again at ``config.rate_check`` x the rate. A point
# holds when its energy change and knee error agree within these tolerances (measured on the
# seed-1 constant front at the paper's budget: points that track keep dE to 0.1 J; 31 of the 45
# points that gained energy at 20 kHz lost it at 40 kHz, by 400 J and more).
RATE_TOL_ENERGY_J = 10.0
RATE_TOL_REL = 0.1
RATE_TOL_F1_RAD = 1e-4


class TuneProgress(NamedTuple):
    """What the progress callback sees after each generation."""

    generation: int
    generations: int
    evaluations: int
    best_f1_rad: float  # least f1 over the current front
    best_energy_change_j: float  # greatest energy change over the current front
    wall_time_s: float  # since this process started (or resumed) the search
    simulations: int  # walks this process ran: its evaluations less repeats (the problem's)


@dataclass(frozen=True)
class TuneImpedanceResult:
    """The non-dominated set, sorted by ``phi + f1``, and the chosen point.

    Attributes:
        config: The run's settings.
        f: Objectives of eq. 28, (N, 3).
        x: Decision variables (log10), (N, ``n_variables``).
        params: Decoded parameters of each row (what was simulated).
        scores: ``SCORE_FIELDS`` of each row, (N, 8).
        pseudo_weights: Eq. 34 over the eligible points (``eligible``), (N, 3); NaN for the
            others (over the whole front when fewer than two are eligible).
        chosen: The eligible row whose pseudo-weights are closest to ``config.target_w``.
        generations: Generations completed.
        evaluations: Evaluations in all (resumed runs included), as pymoo counts them.
        simulations: Walks this process's search ran: its evaluations less those of a
            candidate it had already walked (``ImpedanceTuningProblem``); the rate check's
            walks are not counted.
        wall_time_s: Time of this process's part of the search, s.
        evaluations_per_s: This process's evaluations per second of ``wall_time_s``.
        rate_scores: ``SCORE_FIELDS`` of each row at ``config.rate_check`` times the control
            rate, (N, 8); empty without the check.
        rate_converged: Whether each row's scores hold at that rate (all True without it).
    """

    config: ImpedanceTuningConfig
    f: FloatArray
    x: FloatArray
    params: tuple[ImpedanceParams, ...]
    scores: FloatArray
    pseudo_weights: FloatArray
    chosen: int
    generations: int
    evaluations: int
    simulations: int
    wall_time_s: float
    evaluations_per_s: float
    rate_scores: FloatArray
    rate_converged: NDArray[np.bool_]

    @property
    def chosen_params(self) -> ImpedanceParams:
        """The parameters of the chosen point."""
        return self.params[self.chosen]


def tune_impedance(
    config: ImpedanceTuningConfig,
    progress: Callable[[TuneProgress], None] | None = None,
    checkpoint: Path | None = None,
    resume: Path | None = None,
    executor: Executor | None = None,
) -> TuneImpedanceResult:
    """NSBBO (Table IV) on eq. 28; seeded and deterministic whatever the number of workers.

    Args:
        config: The run's settings (validated).
        progress: Called after every generation.
        checkpoint: Save the search here after every generation (atomically).
        resume: Continue the search of this checkpoint to ``config.generations`` in all; it must
            have been made with the same ``search_settings``. A resumed run equals an
            uninterrupted one.
        executor: Evaluate on this executor (e.g. a ``ProcessPoolExecutor`` kept across runs, or
            another ``concurrent.futures`` implementation) instead of ``config.workers``
            processes of our own. Workers are spawned: a script that calls this with
            ``workers > 1`` needs the ``if __name__ == "__main__":`` guard.

    Returns:
        The front, the chosen point and the run's figures.

    Raises:
        ParameterError: ``resume`` is not a checkpoint of these settings.
    """
    from pymoo.termination import get_termination

    from exo_tuner.optim.nsbbo import NSBBO

    settings = config.search_settings()
    state = load_checkpoint(resume, settings, _bad) if resume is not None else None
    start = time.perf_counter()
    with evaluation_pool(config.workers if executor is None else 1, config.scheduler) as pool:
        problem = ImpedanceTuningProblem(config, executor if executor is not None else pool)
        if state is not None:
            algorithm = state
            algorithm.problem = problem
            algorithm.termination = get_termination("n_gen", config.generations)
        else:
            algorithm = NSBBO(
                pop_size=config.pop_size,
                mutation_rate=config.mutation_rate,
                n_elites=config.n_elites,
            )
            algorithm.setup(
                problem,
                termination=("n_gen", config.generations),
                seed=config.seed,
                verbose=False,
            )
        first_eval = int(algorithm.evaluator.n_eval)
        while algorithm.has_next():
            algorithm.next()
            if checkpoint is not None:
                save_checkpoint(checkpoint, algorithm, settings)
            if progress is not None:
                scores = np.atleast_2d(np.asarray(algorithm.opt.get("scores"), dtype=float))
                ok = scores[scores[:, -1] == 0.0]
                progress(
                    TuneProgress(
                        int(algorithm.n_gen) - 1,
                        config.generations,
                        int(algorithm.evaluator.n_eval),
                        float(ok[:, 0].min()) if len(ok) else math.nan,
                        float(ok[:, 3].max()) if len(ok) else math.nan,
                        time.perf_counter() - start,
                        problem.simulations,
                    )
                )
        res = algorithm.result()
        wall = time.perf_counter() - start
        opt = res.opt
        f = np.atleast_2d(np.asarray(opt.get("F"), dtype=float))
        x = np.atleast_2d(np.asarray(opt.get("X"), dtype=float))
        scores = np.atleast_2d(np.asarray(opt.get("scores"), dtype=float))
        order = np.lexsort((f[:, 2], f[:, 1], f[:, 0]))
        f, x, scores = f[order], x[order], scores[order]
        params = tuple(decode(row, config.kind, config.knots) for row in x)
        rate_scores = np.zeros((0, len(SCORE_FIELDS)))
        converged = np.ones(len(f), dtype=bool)
        if config.rate_check:
            period = config.walk.control_period_s / config.rate_check
            faster = replace(config, walk=replace(config.walk, control_period_s=period))
            rate_scores = evaluate_many(params, faster, executor if executor is not None else pool)
            converged = rate_converged(scores, rate_scores)
    evaluations = int(algorithm.evaluator.n_eval)
    session = evaluations - first_eval
    allowed = eligible(scores, converged, config)
    weights = np.full(f.shape, np.nan)
    if allowed.sum() >= 2:  # eq. 34 over the points one could use, so target_w means there
        weights[allowed] = pseudo_weights(f[allowed])
    else:  # too few to weigh among: the whole front's weights; ``choose`` keeps the choice
        weights = pseudo_weights(f)
    return TuneImpedanceResult(
        config=config,
        f=f,
        x=x,
        params=params,
        scores=scores,
        pseudo_weights=weights,
        chosen=choose(weights, config.target_w, allowed),
        generations=int(algorithm.n_gen) - 1,  # pymoo counts the generation under way
        evaluations=evaluations,
        simulations=problem.simulations,
        wall_time_s=wall,
        evaluations_per_s=session / wall if wall > 0.0 else math.nan,
        rate_scores=rate_scores,
        rate_converged=converged,
    )


def eligible(
    scores: FloatArray, converged: NDArray[np.bool_], config: ImpedanceTuningConfig
) -> NDArray[np.bool_]:
    """The front points the choice may take.

    They held at the faster control rate, their knee RMS error is at most
    ``config.choose_max_f1_rad`` and their hyperextension at most
    ``config.choose_max_hyperextension_deg``.

    The search keeps every non-dominated point, including walks whose knee spins (the spline
    front at the paper's budget reaches 17.7 rad RMS and 122 degrees of hyperextension, for the
    energy those pump from the ideal hip actuators); a researcher picking a point by
    pseudo-weights wants one among walks that are walks.
    """
    ok = (scores[:, -1] == 0.0) & converged
    ok &= scores[:, 0] <= config.choose_max_f1_rad
    ok &= scores[:, 5] >= -config.choose_max_hyperextension_deg
    return np.asarray(ok, dtype=bool)


def rate_converged(scores: ArrayLike, faster: ArrayLike) -> NDArray[np.bool_]:
    """Whether each walk's scores hold when the control rate is raised (rows of SCORE_FIELDS).

    The knee's velocity feedback ``K_IC`` is sampled: near its stability limit a walk can
    chatter with ``r3`` saturated, and the chatter can charge the capacitor (in the seed-1 front
    at the paper's budget, a point gaining 758 J at 20 kHz tracks to 0.0014 rad and loses 355 J
    at 40 kHz). Such an energy gain belongs to the sampling, not to the impedance. A row holds
    when both runs succeeded and its energy change and knee error agree within
    ``RATE_TOL_ENERGY_J`` / ``RATE_TOL_F1_RAD`` or ``RATE_TOL_REL`` of the faster run's value.
    """
    a = np.atleast_2d(np.asarray(scores, dtype=float))
    b = np.atleast_2d(np.asarray(faster, dtype=float))
    ok = (a[:, -1] == 0.0) & (b[:, -1] == 0.0)
    with np.errstate(invalid="ignore"):
        energy = np.abs(a[:, 3] - b[:, 3]) <= np.maximum(
            RATE_TOL_ENERGY_J, RATE_TOL_REL * np.abs(b[:, 3])
        )
        f1 = np.abs(a[:, 0] - b[:, 0]) <= np.maximum(RATE_TOL_F1_RAD, RATE_TOL_REL * b[:, 0])
    return np.asarray(ok & energy & f1, dtype=bool)


# The row of the pseudo-weights closest to ``target_w`` among ``allowed`` (all if none is):
# ``fronts.closest_weights``, L1 with ties within ``fronts.TIE_TOL`` to the Euclidean nearest.
choose = closest_weights
