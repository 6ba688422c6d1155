"""One walk per candidate and its scores: eq. 28's objectives and the pymoo problem.

A simulation that fails (non-finite scores, commands or a fall) scores ``FAILED_F``, worse than
any real walk, so that NSBBO ranks it last instead of stopping.

Evaluation runs in-process or on any ``concurrent.futures.Executor`` the caller passes (a pool
of spawned processes, a Dask cluster: ``search.tune_impedance``), one task per chunk of
candidates; results come back in order and every evaluation is a pure function of its
parameters, so the front does not depend on the number of workers.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import Executor
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pymoo.core.problem import Problem

from exo_controllers.config import ControllerConfig
from exo_controllers.laws.impedance import ImpedanceParams
from exo_core.errors import ExoError
from exo_core.units import FloatArray
from exo_plant.config import PlantConfig
from exo_scoring.prosthesis import ProsthesisScores
from exo_tuner.impedance.settings import ImpedanceTuningConfig
from exo_tuner.impedance.variables import decode, variable_bounds

OBJECTIVES = ("phi_plus_f1_rad", "minus_f2_j", "f3_hyperextension")
SCORE_FIELDS = (
    "f1_knee_rms_rad",
    "phi_voltage_penalty",
    "f2_final_energy_j",
    "energy_change_j",
    "f3_hyperextension",
    "knee_min_deg",
    "r3_saturated_share",
    "failed",
)
FAILED_F = (1.0e3, 0.0, 1.0e3)  # a failed walk: tracking 1000 rad, no energy left, f3 1000


def controller_config(params: ImpedanceParams, walk: PlantConfig) -> ControllerConfig:
    """The ``impedance`` controller of ``params`` on ``walk`` (the other fields at their defaults).

    The only construction of the tuner's controller. It takes the walk's control period and
    reference (phases, stride) so that its copy of the reference is the plant's.
    """
    return ControllerConfig.of(
        "impedance",
        model="prosthesis3",
        control_period_s=walk.control_period_s,
        phases=walk.phases,
        reference_period_s=walk.reference_period_s,
        inertia=params.inertia,
        damping=params.damping,
        stiffness=params.stiffness,
        lam_ic=params.lam_ic,
        k_ic=params.k_ic,
    )


def evaluate_candidate(
    params: ImpedanceParams, walk: PlantConfig, v_threshold_v: float
) -> FloatArray:
    """Simulate one walk and score it: one row of ``SCORE_FIELDS`` (``failed`` 0 or 1).

    A run is failed when its scores are not finite, a command was not finite (unanswered) or
    the robot fell; its other fields are then NaN.
    """
    from exo_scoring.prosthesis import score_prosthesis, series_from_trajectory
    from exo_sim.headless import simulate

    failed = np.full(len(SCORE_FIELDS), np.nan)
    failed[-1] = 1.0
    try:
        with np.errstate(all="ignore"):
            traj = simulate(walk, controller_config(params, walk))
            s = score_prosthesis(series_from_trajectory(traj), v_threshold_v)
    except (ArithmeticError, np.linalg.LinAlgError, ExoError):
        return failed
    row = score_row(s)
    if traj.unanswered or traj.fallen_ns is not None or not np.all(np.isfinite(row[:5])):
        return failed
    return row


# Candidates per task. Each candidate walks alone in the compiled loop (``sim.prosthesis_kernel``),
# so its scores do not depend on the chunking, and a front is the same for any ``workers``;
# small chunks keep the workers evenly loaded (a generation brings about 40 new candidates, and
# chunks of 25 left one of two workers idle for a third of it). A walk of 10 s takes about
# 65 ms, so a chunk's task overhead (a few ms) stays small.
BATCH_SIZE = 5


def evaluate_batch(
    params: Sequence[ImpedanceParams], walk: PlantConfig, v_threshold_v: float
) -> FloatArray:
    """``evaluate_candidate`` of several candidates in one vectorized simulation."""
    from exo_sim.prosthesis_batch import simulate_many

    with np.errstate(all="ignore"):
        scores = simulate_many(walk, params, v_threshold_v)
    rows = np.array([score_row(s) for s in scores], dtype=float).reshape(
        len(params), len(SCORE_FIELDS)
    )
    bad = ~np.all(np.isfinite(rows[:, :5]), axis=1)
    rows[bad] = np.nan
    rows[bad, -1] = 1.0
    return rows


def score_row(s: ProsthesisScores) -> FloatArray:
    """The ``SCORE_FIELDS`` row of a walk's scores (``failed`` = 0)."""
    return np.array(
        [
            s.f1_knee_rms_rad,
            s.phi_voltage_penalty,
            s.f2_final_energy_j,
            s.energy_change_j,
            s.f3_hyperextension,
            s.knee_min_deg,
            s.r3_saturated_share,
            0.0,
        ]
    )


def objectives(scores: ArrayLike) -> FloatArray:
    """Eq. 28's ``[phi + f1, -f2, f3]`` of rows of ``SCORE_FIELDS``; ``FAILED_F`` if failed."""
    s = np.atleast_2d(np.asarray(scores, dtype=float))
    f = np.column_stack((s[:, 0] + s[:, 1], -s[:, 2], s[:, 4]))
    f[s[:, -1] != 0.0] = FAILED_F
    return f


def evaluate_many(
    params: Sequence[ImpedanceParams],
    config: ImpedanceTuningConfig,
    executor: Executor | None = None,
) -> FloatArray:
    """``evaluate_candidate`` of every entry, in order, in-process or on ``executor``.

    With ``config.batch`` the entries go in fixed chunks of ``BATCH_SIZE`` to ``evaluate_batch``.
    """
    walk, v_th = config.walk, config.v_threshold_v
    if config.batch:
        chunks = [list(params[i : i + BATCH_SIZE]) for i in range(0, len(params), BATCH_SIZE)]
        batch_fn = partial(evaluate_batch, walk=walk, v_threshold_v=v_th)
        parts = (
            list(map(batch_fn, chunks))
            if executor is None
            else list(executor.map(batch_fn, chunks))
        )
        if not parts:
            return np.zeros((0, len(SCORE_FIELDS)))
        return np.vstack(parts)
    fn = partial(evaluate_candidate, walk=walk, v_threshold_v=v_th)
    rows = list(map(fn, params)) if executor is None else list(executor.map(fn, params))
    return np.array(rows, dtype=float).reshape(len(params), len(SCORE_FIELDS))


class ImpedanceTuningProblem(Problem):  # type: ignore[misc]
    """Eq. 28 over Table III's domain in log10 space, one walk per candidate.

    Besides ``F`` each evaluation stores its ``SCORE_FIELDS`` row as the individuals'
    ``"scores"``, so the front's tracking error and energy change travel with the population
    (and with a checkpoint).

    A candidate's scores are a pure function of its variables (``evaluate_many``), so each
    distinct row of variables is walked once and its scores kept, keyed by the row's bytes:
    NSBBO's migration brings back candidates it evaluated generations ago and has dropped since
    (pymoo removes only duplicates of the current population); at the paper's constant budget
    2368 of 16 326 evaluations (14.5 %) repeat an earlier one to the bit. ``simulations`` counts
    the walks this problem ran. The scores kept are those a new walk would give, bit for bit,
    so the front is the same with or without them; a run resumed from a checkpoint starts with
    none (the checkpoint carries the algorithm, not the problem).
    """

    def __init__(self, config: ImpedanceTuningConfig, executor: Executor | None = None) -> None:
        xl, xu = variable_bounds(config.kind, config.knots)
        super().__init__(n_var=len(xl), n_obj=3, xl=xl, xu=xu)
        self.config = config
        self.executor = executor
        self.simulations = 0
        self._scores: dict[bytes, FloatArray] = {}

    def _evaluate(self, x: FloatArray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        cfg = self.config
        rows = np.atleast_2d(np.asarray(x, dtype=float))
        keys = [row.tobytes() for row in rows]
        new = [key for key in dict.fromkeys(keys) if key not in self._scores]  # distinct, in order
        if new:  # a key is its row's bytes: the row again, exactly
            params = [decode(np.frombuffer(key), cfg.kind, cfg.knots) for key in new]
            walked = evaluate_many(params, cfg, self.executor)
            self._scores.update(zip(new, walked, strict=True))
            self.simulations += len(new)
        scores = np.array([self._scores[key] for key in keys], dtype=float)
        scores = scores.reshape(len(keys), len(SCORE_FIELDS))
        out["F"] = objectives(scores)
        out["scores"] = scores
