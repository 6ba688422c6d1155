"""Knee impedance of ``prosthesis3`` by NSBBO (Khademi et al. 2018, sections V-VII).

Each candidate is simulated headless (``exo_sim.headless``) for one walk with the
``impedance`` law, and scored (``exo_scoring.prosthesis``); the objectives, all minimized,
are eq. 28's

    F = [phi + f1, -f2, f3]

with f1 the RMS knee tracking error (rad, eq. 21), f2 the final capacitor energy (J, eq. 22),
phi the capacitor-voltage penalty (eq. 23) and f3 the hyperextension static penalty (eqs 25-27).

Decision variables (Table III's bounds, searched in log10 space because they span three to four
decades: a uniform draw in log space gives each decade the same chance, and NSBBO's uniform
mutation redraws in the same space):

* ``kind = "constant"``: ``[log10 I, log10 b, log10 k, log10 Lambda_IC, log10 K_IC]``, 5 values;
* ``kind = "spline"`` (section VII-B): ``l`` knots each of I, b and k, then Lambda_IC and K_IC,
  ``3 l + 2`` values (the paper's l = 10: 32). The law draws a periodic cubic spline through the
  knots, equally spaced over the stride (``exo_controllers.laws.impedance.PeriodicProfile``).

Between its knots that spline overshoots: with knots drawn over four decades it dips below zero
for nearly every draw (measured: 0.05 % of uniform log draws of 10 stiffness knots keep k > 0),
and a negative inertia makes eq. 17's ``F_r = 1/I`` meaningless. The decoding therefore shrinks
each profile's knots towards their geometric mean, ``k_j' = exp(mu + s (ln k_j - mu))``, with
the largest ``s`` in [0, 1] (bisection) for which the spline stays inside Table III's domain at
every instant (its extrema found exactly from the roots of its derivative). ``s = 1`` (no change)
whenever the spline already stays inside. The decoded knots are what is simulated, reported and
written to the parameter file, so the file reproduces the scores exactly.

A simulation that fails (non-finite scores, commands or a fall) scores ``FAILED_F``, worse than
any real walk, so that NSBBO ranks it last instead of stopping.

Evaluation runs in-process (``workers = 1``), on a pool of ``workers`` spawned processes, on
an existing Dask cluster (``scheduler``), or on any ``concurrent.futures.Executor`` the caller
passes, one task per candidate; results come back
in order and every evaluation is a pure function of its parameters, so the front does not depend
on the number of workers (tested). The same seed gives the same front; a run resumed from a
checkpoint equals an uninterrupted one (tested).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, fields, replace
from functools import lru_cache, partial
from pathlib import Path
from typing import Any, NamedTuple, NoReturn

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray
from pymoo.core.problem import Problem
from scipy.interpolate import CubicSpline

from exo_controllers.config import ControllerConfig
from exo_controllers.laws.impedance import SEARCH_DOMAIN, ImpedanceParams
from exo_core.errors import ExoError, ParameterError
from exo_plant.policy import model_policy
from exo_plant.scenario import PlantConfig
from exo_scoring.prosthesis import ProsthesisScores
from exo_tuner.errors import ExoTunerError
from exo_tuner.optim.checkpoint import load_checkpoint, save_checkpoint
from exo_tuner.optim.executors import evaluation_pool
from exo_tuner.optim.fronts import (
    HV_REFERENCE,
    normalized_hypervolume,
    paper_normalized_hypervolume,
    pseudo_weights,
    weakly_dominated_count,
)
from exo_tuner.optim.nsbbo import MUTATION_RATE, N_ELITES, POP_SIZE

FloatArray = NDArray[np.float64]

KINDS = ("constant", "spline")
PROFILES = ("inertia", "damping", "stiffness")  # I (kg m^2), b (N m s), k (N m)
GAINS = ("lam_ic", "k_ic")  # Lambda_IC (1/s), K_IC (N m s)
KNOTS = 10  # section VII-B, l
GENERATIONS = {"constant": 400, "spline": 700}  # Table IV; section VII-B
WALK_S = 10.0  # the paper's walk, s
# 20 kHz: Table V's knee gains need it (laws.impedance); the model's own policy.
CONTROL_PERIOD_S = model_policy("prosthesis3").control_period_s
TARGET_W = (0.36, 0.15, 0.49)  # Table V's P3, the paper's pick
V_THRESHOLD_V = 15.0  # eq. 23's V_th (exo_scoring.prosthesis.DEFAULT_V_THRESHOLD_V)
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
# The control-rate check: the front walked again at RATE_CHECK x the rate. A point holds when its
# energy change and knee error agree within these tolerances (measured on the seed-1 constant
# front at the paper's budget: points that track keep dE to 0.1 J; 31 of the 45 points that
# gained energy at 20 kHz lost it at 40 kHz, by 400 J and more).
RATE_CHECK = 2
CHOOSE_MAX_F1_RAD = 0.1
CHOOSE_MAX_HYPEREXTENSION_DEG = 10.0
RATE_TOL_ENERGY_J = 10.0
RATE_TOL_REL = 0.1
RATE_TOL_F1_RAD = 1e-4
_BISECTIONS = 40  # of the shrink factor s: resolution 2^-40


@dataclass(frozen=True)
class ImpedanceTuningConfig:
    """One tuning run; defaults are the paper's (Table IV, a 10 s walk at 20 kHz).

    Attributes:
        kind: ``"constant"`` (5 variables) or ``"spline"`` (``3 knots + 2``).
        knots: Spline knots per impedance parameter, >= 3 (``spline`` only; the paper's 10).
        pop_size: Islands, > ``n_elites`` (Table IV: 50).
        generations: Generations in all, >= 1 (Table IV: 400; 700 for ``spline``).
        walk_s: Simulated walk per evaluation, s, > 0 (the paper's 10 s).
        control_period_s: Control period, s (the paper's gains need 5e-5).
        seed: Seed of NSBBO's every draw, >= 0.
        workers: Evaluation processes, >= 1 (1: in-process).
        scheduler: Address of a running Dask distributed scheduler (``tcp://HOST:PORT``) to
            evaluate on instead of local processes; empty: none (``optim.executors``).
        mutation_rate: Per-variable redraw probability (Table IV: 0.04).
        n_elites: Islands kept unchanged (Table IV: 2).
        target_w: Pseudo-weights (eq. 34) of the chosen point, 3 values >= 0 summing to 1.
        v_threshold_v: Eq. 23's V_th, V.
        rate_check: After the search, walk every front point again at ``rate_check`` times the
            control rate and mark the points whose scores do not hold (``rate_converged``); the
            chosen point is taken among those that hold. 0: no check.
        choose_max_f1_rad: The chosen point's knee RMS error is at most this (``eligible``;
            default 0.1 rad, three times the 0.033 rad the paper calls acceptable).
        choose_max_hyperextension_deg: And its hyperextension at most this (default 10
            degrees; the paper calls more than 6 impractical).
        batch: Simulate the candidates in chunks of ``BATCH_SIZE`` in the compiled walk
            (``exo_sim.prosthesis_batch``, the same scores to rounding, about 100 times
            cheaper per walk); False runs one walk per candidate through ``simulate``.
    """

    kind: str = "constant"
    knots: int = KNOTS
    pop_size: int = POP_SIZE
    generations: int = GENERATIONS["constant"]
    walk_s: float = WALK_S
    control_period_s: float = CONTROL_PERIOD_S
    seed: int = 0
    workers: int = 1
    mutation_rate: float = MUTATION_RATE
    n_elites: int = N_ELITES
    target_w: tuple[float, float, float] = TARGET_W
    v_threshold_v: float = V_THRESHOLD_V
    batch: bool = True
    scheduler: str = ""
    rate_check: int = RATE_CHECK
    choose_max_f1_rad: float = CHOOSE_MAX_F1_RAD
    choose_max_hyperextension_deg: float = CHOOSE_MAX_HYPEREXTENSION_DEG

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            _bad("kind", self.kind, f"must be one of {', '.join(KINDS)}")
        _require_int("knots", self.knots, 3)
        _require_int("n_elites", self.n_elites, 0)
        _require_int("pop_size", self.pop_size, self.n_elites + 1)
        _require_int("generations", self.generations, 1)
        _require_int("seed", self.seed, 0)
        _require_int("workers", self.workers, 1)
        _require_int("rate_check", self.rate_check, 0)
        if self.rate_check == 1:
            _bad("rate_check", self.rate_check, "must be 0 (no check) or a factor >= 2")
        for name in ("choose_max_f1_rad", "choose_max_hyperextension_deg"):
            if not getattr(self, name) > 0.0:
                _bad(name, getattr(self, name), "must be > 0")
        if not (math.isfinite(self.walk_s) and self.walk_s > 0.0):
            _bad("walk_s", self.walk_s, "must be a finite number of seconds > 0")
        if not (math.isfinite(self.control_period_s) and 0.0 < self.control_period_s < self.walk_s):
            _bad("control_period_s", self.control_period_s, "must be > 0 and shorter than walk_s")
        if not (math.isfinite(self.mutation_rate) and 0.0 <= self.mutation_rate <= 1.0):
            _bad("mutation_rate", self.mutation_rate, "must be a probability in [0, 1]")
        w = np.asarray(self.target_w, dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)) or np.any(w < 0.0):
            _bad("target_w", self.target_w, "needs 3 finite weights >= 0, one per objective")
        if not abs(float(w.sum()) - 1.0) < 1e-6:
            _bad("target_w", self.target_w, "must sum to 1 (eq. 34's weights do)")
        if not (math.isfinite(self.v_threshold_v) and self.v_threshold_v >= 0.0):
            _bad("v_threshold_v", self.v_threshold_v, "must be finite and >= 0")
        self.plant_config()  # the plant's own rules (a whole number of ns per period)

    def plant_config(self) -> PlantConfig:
        """The walk: ``prosthesis3`` from the reference, exact sensors (the paper's simulation)."""
        return walk_config(self.walk_s, self.control_period_s)

    def search_settings(self) -> dict[str, object]:
        """What a checkpoint must share to be resumed (not generations, where or target_w)."""
        skip = {
            "generations",
            "workers",
            "target_w",
            "scheduler",
            "rate_check",
            "choose_max_f1_rad",
            "choose_max_hyperextension_deg",
        }
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}


def _bad(name: str, value: object, rule: str) -> NoReturn:
    raise ParameterError(name, value, rule)


def _require_int(name: str, value: object, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        _bad(name, value, f"must be an integer >= {minimum}")


# --- decision variables ---------------------------------------------------------------------


def n_variables(kind: str, knots: int = KNOTS) -> int:
    """5 for ``constant``, ``3 knots + 2`` for ``spline``."""
    return len(PROFILES) * (1 if kind == "constant" else knots) + len(GAINS)


def variable_names(kind: str, knots: int = KNOTS) -> tuple[str, ...]:
    """``log10 inertia``, ... or ``log10 inertia[0]`` .. per knot, in the order of ``x``."""
    per = 1 if kind == "constant" else knots
    names = [f"log10 {p}" if per == 1 else f"log10 {p}[{j}]" for p in PROFILES for j in range(per)]
    return (*names, *(f"log10 {g}" for g in GAINS))


def variable_bounds(kind: str, knots: int = KNOTS) -> tuple[FloatArray, FloatArray]:
    """Table III's domain in log10, one entry per variable: ``(xl, xu)``."""
    per = 1 if kind == "constant" else knots
    names = [p for p in PROFILES for _ in range(per)] + list(GAINS)
    low = np.log10([SEARCH_DOMAIN[n][0] for n in names])
    high = np.log10([SEARCH_DOMAIN[n][1] for n in names])
    return low, high


def profile_range(knots: Sequence[float] | FloatArray) -> tuple[float, float]:
    """Least and greatest value over the stride of the law's periodic spline through ``knots``.

    The spline is ``PeriodicProfile``'s (equally spaced knots, periodic cubic); its shape does not
    depend on the stride's length, so it is built on unit spacing. The extrema are exact: the
    knots and the spline at the roots of its derivative. One knot: that constant.

    With unit spacing the knots' second derivatives ``m`` solve the cyclic system
    ``m[i-1] + 4 m[i] + m[i+1] = 6 (y[i-1] - 2 y[i] + y[i+1])``, whose inverse depends on the
    number of knots alone (cached), and on piece ``i`` the slope is the quadratic
    ``(m[i+1] - m[i]) / 2 t^2 + m[i] t + y[i+1] - y[i] - m[i] / 3 - m[i+1] / 6`` in ``t`` in
    [0, 1] (compiled: ``prosthesis_kernel.periodic_spline_range``). The same spline as scipy's
    periodic ``CubicSpline`` (tested) at a small fraction of its cost, which matters because the
    spline repair calls this 40 times per parameter of every candidate, in the tuner's main
    process.
    """
    y = np.asarray(knots, dtype=float)
    n = len(y)
    if n == 1:
        return float(y[0]), float(y[0])
    if n < 3:
        t = np.arange(n + 1, dtype=float)
        spline = CubicSpline(t, np.append(y, y[0]), bc_type="periodic")
        roots = np.asarray(spline.derivative().roots(extrapolate=False), dtype=float)
        values = np.concatenate((y, spline(roots[np.isfinite(roots)])))
        return float(values.min()), float(values.max())
    from exo_sim.prosthesis_kernel import periodic_spline_range

    least, most = periodic_spline_range(y, _cyclic_inverse(n))
    return float(least), float(most)


@lru_cache(maxsize=16)
def _cyclic_inverse(n: int) -> FloatArray:
    """Inverse of the cyclic matrix with 4 on the diagonal and 1 beside it (``profile_range``)."""
    c = 4.0 * np.eye(n) + np.roll(np.eye(n), 1, axis=1) + np.roll(np.eye(n), -1, axis=1)
    inverse: FloatArray = np.linalg.inv(c)
    return inverse


def fit_profile_to_domain(knots: ArrayLike, low: float, high: float) -> tuple[float, ...]:
    """Knots whose spline stays within ``[low, high]`` at every instant (module docstring).

    Each knot is first clipped into ``[low, high]``; then, if the spline still leaves the domain
    between knots, the knots shrink towards their geometric mean by the largest factor
    ``s`` in [0, 1] (bisection, ``_BISECTIONS`` steps) that keeps it inside. ``s = 0`` is the
    constant ``exp(mean ln k)``, always inside.

    Args:
        knots: Knot values (physical units), one or more.
        low: Lower bound of the domain, > 0.
        high: Upper bound, > ``low``.

    Returns:
        The knots to simulate, as many as given.
    """
    k = np.clip(np.asarray(knots, dtype=float), low, high)

    def inside(values: FloatArray) -> bool:
        least, most = profile_range(values)
        return low <= least and most <= high

    if inside(k):
        return tuple(float(v) for v in k)
    log_k = np.log(k)
    mu = float(log_k.mean())
    spread = log_k - mu
    good, bad = 0.0, 1.0  # inside at s = good, outside at s = bad
    for _ in range(_BISECTIONS):
        mid = 0.5 * (good + bad)
        if inside(np.exp(mu + mid * spread)):
            good = mid
        else:
            bad = mid
    return tuple(float(v) for v in np.clip(np.exp(mu + good * spread), low, high))


def decode(x: ArrayLike, kind: str, knots: int = KNOTS) -> ImpedanceParams:
    """The impedance parameters of one decision vector (log10 values, Table III's domain).

    Args:
        x: ``n_variables(kind, knots)`` values in log10 space (the order of ``variable_names``).
        kind: ``"constant"`` or ``"spline"``.
        knots: Knots per profile (``spline``).

    Returns:
        Parameters within Table III; spline profiles shrunk to stay inside it between knots.

    Raises:
        ParameterError: ``x`` has the wrong length or is not finite.
    """
    v = np.asarray(x, dtype=float)
    n = n_variables(kind, knots)
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        _bad("x", v.tolist(), f"need {n} finite log10 values for kind {kind!r}")
    per = 1 if kind == "constant" else knots
    values: dict[str, Any] = {}
    for i, name in enumerate(PROFILES):
        low, high = SEARCH_DOMAIN[name]
        values[name] = fit_profile_to_domain(10.0 ** v[i * per : (i + 1) * per], low, high)
    for j, name in enumerate(GAINS):
        low, high = SEARCH_DOMAIN[name]
        values[name] = float(np.clip(10.0 ** v[len(PROFILES) * per + j], low, high))
    return ImpedanceParams(**values)


# --- one evaluation -------------------------------------------------------------------------


def controller_config(params: ImpedanceParams, control_period_s: float) -> ControllerConfig:
    """The ``impedance`` controller of ``params`` (the other fields at their defaults)."""
    return ControllerConfig.of(
        "impedance",
        model="prosthesis3",
        control_period_s=control_period_s,
        inertia=params.inertia,
        damping=params.damping,
        stiffness=params.stiffness,
        lam_ic=params.lam_ic,
        k_ic=params.k_ic,
    )


def evaluate_candidate(
    params: ImpedanceParams, walk_s: float, control_period_s: float, v_threshold_v: float
) -> FloatArray:
    """Simulate one walk and score it: one row of ``SCORE_FIELDS`` (``failed`` 0 or 1).

    A run is failed when its scores are not finite, a command was not finite (unanswered) or
    the robot fell; its other fields are then NaN.
    """
    from exo_scoring.prosthesis import score_prosthesis, series_from_trajectory
    from exo_sim.headless import simulate

    plant = walk_config(walk_s, control_period_s)
    failed = np.full(len(SCORE_FIELDS), np.nan)
    failed[-1] = 1.0
    try:
        with np.errstate(all="ignore"):
            traj = simulate(plant, controller_config(params, control_period_s))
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
    params: Sequence[ImpedanceParams], walk_s: float, control_period_s: float, v_threshold_v: float
) -> FloatArray:
    """``evaluate_candidate`` of several candidates in one vectorized simulation."""
    from exo_sim.prosthesis_batch import simulate_many

    with np.errstate(all="ignore"):
        scores = simulate_many(walk_config(walk_s, control_period_s), params, v_threshold_v)
    rows = np.array([score_row(s) for s in scores], dtype=float).reshape(
        len(params), len(SCORE_FIELDS)
    )
    bad = ~np.all(np.isfinite(rows[:, :5]), axis=1)
    rows[bad] = np.nan
    rows[bad, -1] = 1.0
    return rows


def walk_config(walk_s: float, control_period_s: float) -> PlantConfig:
    """The evaluation walk: ``prosthesis3`` under its policy (from the reference, exact sensors).

    The model's policy (``exo_plant.policy``) is what every run of prosthesis3 starts from; the
    search sets only the walk's length and its control period.
    """
    values = {
        **model_policy("prosthesis3").plant_defaults(walk_s),
        "model": "prosthesis3",
        "control_period_s": control_period_s,
        "duration_s": walk_s,
    }
    return PlantConfig.from_mapping(values)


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
    walk, period, v_th = config.walk_s, config.control_period_s, config.v_threshold_v
    if config.batch:
        chunks = [list(params[i : i + BATCH_SIZE]) for i in range(0, len(params), BATCH_SIZE)]
        batch_fn = partial(evaluate_batch, walk_s=walk, control_period_s=period, v_threshold_v=v_th)
        parts = (
            list(map(batch_fn, chunks))
            if executor is None
            else list(executor.map(batch_fn, chunks))
        )
        if not parts:
            return np.zeros((0, len(SCORE_FIELDS)))
        return np.vstack(parts)
    fn = partial(evaluate_candidate, walk_s=walk, control_period_s=period, v_threshold_v=v_th)
    rows = list(map(fn, params)) if executor is None else list(executor.map(fn, params))
    return np.array(rows, dtype=float).reshape(len(params), len(SCORE_FIELDS))


class ImpedanceTuningProblem(Problem):  # type: ignore[misc]
    """Eq. 28 over Table III's domain in log10 space, one walk per candidate.

    Besides ``F`` each evaluation stores its ``SCORE_FIELDS`` row as the individuals'
    ``"scores"``, so the front's tracking error and energy change travel with the population
    (and with a checkpoint).
    """

    def __init__(self, config: ImpedanceTuningConfig, executor: Executor | None = None) -> None:
        xl, xu = variable_bounds(config.kind, config.knots)
        super().__init__(n_var=len(xl), n_obj=3, xl=xl, xu=xu)
        self.config = config
        self.executor = executor

    def _evaluate(self, x: FloatArray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        cfg = self.config
        params = [decode(row, cfg.kind, cfg.knots) for row in np.atleast_2d(x)]
        scores = evaluate_many(params, cfg, self.executor)
        out["F"] = objectives(scores)
        out["scores"] = scores


# --- the search -----------------------------------------------------------------------------


class TuneProgress(NamedTuple):
    """What the progress callback sees after each generation."""

    generation: int
    generations: int
    evaluations: int
    best_f1_rad: float  # least f1 over the current front
    best_energy_change_j: float  # greatest energy change over the current front
    wall_time_s: float  # since this process started (or resumed) the search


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
        evaluations: Simulations in all (resumed runs included).
        wall_time_s: Time of this process's part of the search, s.
        evaluations_per_s: This process's simulations per second of ``wall_time_s``.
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
            faster = replace(config, control_period_s=config.control_period_s / config.rate_check)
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


def choose(weights: FloatArray, target_w: Sequence[float], allowed: NDArray[np.bool_]) -> int:
    """Row of the pseudo-weights closest to ``target_w`` among ``allowed`` (all if none is).

    The distance of ``fronts.select_by_pseudo_weight`` (L1, ties to the first row), with the
    weights of the whole front.
    """
    cost = np.abs(weights - np.asarray(target_w, dtype=float)).sum(axis=1)
    if allowed.any():
        cost = np.where(allowed, cost, np.inf)
    return int(np.argmin(cost))


# --- outputs --------------------------------------------------------------------------------


def parameter_document(params: ImpedanceParams) -> dict[str, Any]:
    """The ``impedance`` node's parameter file: ``impedance: ros__parameters: {...}``.

    Full float precision (YAML keeps ``repr``), so a run of the file reproduces the scores.
    """
    values: dict[str, Any] = {name: [float(v) for v in getattr(params, name)] for name in PROFILES}
    values.update({name: float(getattr(params, name)) for name in GAINS})
    return {"impedance": {"ros__parameters": values}}


def write_parameter_file(params: ImpedanceParams, path: Path) -> None:
    """Write ``parameter_document(params)`` as YAML (``exo sim --impedance FILE`` loads it)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(parameter_document(params), sort_keys=False))


def report(result: TuneImpedanceResult, params_file: Path | None = None) -> dict[str, Any]:
    """The run as plain data (JSON): settings, front, choice, figures and versions."""
    from exo_core.provenance import versions

    cfg = result.config
    front = []
    for i in range(len(result.f)):
        params = result.params[i]
        score = {k: float(v) for k, v in zip(SCORE_FIELDS, result.scores[i], strict=True)}
        score["failed"] = bool(score["failed"])
        front.append(
            {
                "f": [float(v) for v in result.f[i]],
                "x": [float(v) for v in result.x[i]],
                "params": parameter_document(params)["impedance"]["ros__parameters"],
                "scores": score,
                "pseudo_weight": [float(v) for v in result.pseudo_weights[i]],
                "rate_converged": bool(result.rate_converged[i]),
            }
        )
        if len(result.rate_scores):
            rate = {k: float(v) for k, v in zip(SCORE_FIELDS, result.rate_scores[i], strict=True)}
            rate["failed"] = bool(rate["failed"])
            front[-1]["rate_check_scores"] = rate
    return {
        "kind": cfg.kind,
        "seed": cfg.seed,
        "settings": {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()},
        "objectives": list(OBJECTIVES),
        "variables": list(variable_names(cfg.kind, cfg.knots)),
        "front": front,
        "chosen": result.chosen,
        "rate_check": {
            "factor": cfg.rate_check,
            "control_period_s": cfg.control_period_s / cfg.rate_check if cfg.rate_check else None,
            "converged_points": int(result.rate_converged.sum()),
        },
        "eligible_points": int(np.isfinite(result.pseudo_weights[:, 0]).sum()),
        "target_w": list(cfg.target_w),
        "generations": result.generations,
        "evaluations": result.evaluations,
        "wall_time_s": result.wall_time_s,
        "evaluations_per_s": result.evaluations_per_s,
        "params_file": None if params_file is None else str(params_file),
        "versions": versions(),
    }


def plot_front(result: TuneImpedanceResult, path: Path) -> None:
    """Fig. 3's three projections of the front (PNG), the chosen point circled.

    Points whose scores did not hold at the faster control rate are drawn hollow.

    (a) ``E0 - f2`` (energy lost, J) against f1; (b) ``E0 - f2`` against f3; (c) f3 against f1.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = (result.scores[:, -1] == 0.0) & result.rate_converged
    shaky = (result.scores[:, -1] == 0.0) & ~result.rate_converged
    f1, lost, f3 = result.scores[:, 0], -result.scores[:, 3], result.scores[:, 4]
    panels = (
        (f1, lost, "f1: knee RMS error [rad]", "E0 - f2: energy lost [J]"),
        (f3, lost, "f3: hyperextension penalty", "E0 - f2: energy lost [J]"),
        (f1, f3, "f1: knee RMS error [rad]", "f3: hyperextension penalty"),
    )
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    c = result.chosen
    for ax, (a, b, xlabel, ylabel), tag in zip(axes, panels, "abc", strict=True):
        ax.scatter(a[ok], b[ok], s=14, label=f"front ({result.config.kind}, {int(ok.sum())})")
        if shaky.any():
            ax.scatter(
                a[shaky],
                b[shaky],
                s=14,
                facecolors="none",
                edgecolors="0.5",
                label=f"not at {result.config.rate_check}x the rate ({int(shaky.sum())})",
            )
        ax.scatter([a[c]], [b[c]], s=90, facecolors="none", edgecolors="k", label="chosen (eq. 34)")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(f"({tag})")
    axes[0].axhline(0.0, color="0.6", lw=0.8)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- comparing fronts (Table VII) -----------------------------------------------------------


@dataclass(frozen=True)
class FrontComparison:
    """Table VII for two fronts: per front ``(constant, spline)``.

    Attributes:
        names: The fronts' labels.
        n_points: NP, the points of each front.
        dominated_points: Points of each front weakly dominated by a point of the other.
        relative_coverage: Those as a share of the front, in [0, 1] (Table VII: percent).
        paper_hypervolume: Eq. 35 on the raw objectives (smaller is "better" in the paper).
        normalized_hypervolume: pymoo's hypervolume on objectives scaled to [0, 1] by the
            union's ideal and worst points, reference ``hv_reference`` on every axis; larger is
            better.
        hv_reference: That reference coordinate.
    """

    names: tuple[str, str]
    n_points: tuple[int, int]
    dominated_points: tuple[int, int]
    relative_coverage: tuple[float, float]
    paper_hypervolume: tuple[float, float]
    normalized_hypervolume: tuple[float, float]
    hv_reference: float

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON), one entry per front."""
        out: dict[str, Any] = {"hv_reference": self.hv_reference}
        for i, name in enumerate(self.names):
            out[name] = {
                "n_points": self.n_points[i],
                "dominated_points": self.dominated_points[i],
                "relative_coverage": self.relative_coverage[i],
                "paper_hypervolume_eq35": self.paper_hypervolume[i],
                "normalized_hypervolume": self.normalized_hypervolume[i],
            }
        return out

    def format_table(self) -> str:
        """Table VII's layout."""
        head = (
            f"{'front':<10} {'NP':>5} {'dominated':>10} {'coverage':>9} {'eq. 35':>12} "
            f"{'HV (ref ' + format(self.hv_reference, 'g') + ')':>14}"
        )
        rows = [head]
        for i, name in enumerate(self.names):
            rows.append(
                f"{name:<10} {self.n_points[i]:>5} {self.dominated_points[i]:>10} "
                f"{100 * self.relative_coverage[i]:>8.1f}% {self.paper_hypervolume[i]:>12.5g} "
                f"{self.normalized_hypervolume[i]:>14.5f}"
            )
        return "\n".join(rows)


def compare_fronts(
    constant: ArrayLike,
    spline: ArrayLike,
    reference: float = HV_REFERENCE,
    names: tuple[str, str] = ("constant", "spline"),
) -> FrontComparison:
    """Table VII's figures for two fronts of eq. 28's objectives (rows of ``[phi+f1, -f2, f3]``).

    "Dominated points" of a front are those weakly dominated by at least one point of the other
    (Table VII: 128 of PF_C's 134 by PF_V, none of PF_V's by PF_C); relative coverage is that
    share. The normalized hypervolume is ``exo_tuner.optim.fronts.normalized_hypervolume``.

    Args:
        constant: First front (the paper's PF_C), shape (N_c, 3).
        spline: Second front (PF_V), shape (N_v, 3).
        reference: Hypervolume reference coordinate on the normalized axes, > 1.
        names: Labels of the two fronts.

    Returns:
        The comparison.

    Raises:
        ParameterError: A front is not a finite 2-D array, the objectives differ in number, or
            ``reference`` is not > 1.
    """
    a, b = np.asarray(constant, dtype=float), np.asarray(spline, dtype=float)
    hv = normalized_hypervolume(a, b, reference)
    dominated = (weakly_dominated_count(b, a), weakly_dominated_count(a, b))
    n = (len(a), len(b))
    return FrontComparison(
        names=names,
        n_points=n,
        dominated_points=dominated,
        relative_coverage=(dominated[0] / n[0], dominated[1] / n[1]),
        paper_hypervolume=(paper_normalized_hypervolume(a), paper_normalized_hypervolume(b)),
        normalized_hypervolume=hv,
        hv_reference=float(reference),
    )


class SavedFront(NamedTuple):
    """A ``tune impedance`` run's front as its JSON summary holds it."""

    kind: str
    f: FloatArray  # eq. 28's objectives, (N, 3)
    f1: FloatArray  # knee RMS error, rad
    energy_change_j: FloatArray
    f3: FloatArray
    rate_converged: NDArray[np.bool_]  # all True for a run without the control-rate check


def load_front(path: Path) -> SavedFront:
    """The front of a ``tune impedance`` summary (the JSON written next to ``--out``).

    Raises:
        ExoTunerError: The file is missing, not JSON, or holds no front of eq. 28's objectives.
    """
    try:
        doc = json.loads(path.read_text())
        front = doc["front"]
        f = np.array([point["f"] for point in front], dtype=float)
        kind = str(doc["kind"])
        scores = [point.get("scores", {}) for point in front]
        column = [[float(s.get(k, math.nan)) for s in scores] for k in SCORE_FIELDS[:5]]
        held = np.array([bool(point.get("rate_converged", True)) for point in front])
    except FileNotFoundError:
        raise ExoTunerError(f"{path}: no such file") from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ExoTunerError(f"{path}: not a 'tune impedance' summary ({exc})") from None
    if f.ndim != 2 or f.shape[1] != len(OBJECTIVES) or not len(f):
        raise ExoTunerError(f"{path}: its front is not rows of {len(OBJECTIVES)} objectives")
    f1, _, _, change, f3 = (np.array(c, dtype=float) for c in column)
    return SavedFront(kind, f, f1, change, f3, held)


def plot_fronts(fronts: Sequence[SavedFront], names: Sequence[str], path: Path) -> None:
    """Fig. 9: the fronts' energy lost ``E0 - f2`` against the knee error f1, f3 as colour.

    Points that did not hold at the faster control rate are drawn hollow.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    finite = np.concatenate([fr.f3[np.isfinite(fr.f3)] for fr in fronts] + [np.zeros(1)])
    vmax = max(float(finite.max()), 1e-9)
    for fr, name, marker in zip(fronts, names, "os^v", strict=False):
        held = fr.rate_converged
        art = ax.scatter(
            fr.f1[held],
            -fr.energy_change_j[held],
            c=fr.f3[held],
            vmin=0.0,
            vmax=vmax,
            marker=marker,
            s=22,
            label=f"{name} ({int(held.sum())} hold)",
        )
        ax.scatter(
            fr.f1[~held],
            -fr.energy_change_j[~held],
            marker=marker,
            s=22,
            facecolors="none",
            edgecolors="0.5",
            label=f"{name}: not at 2x the rate ({int((~held).sum())})",
        )
    fig.colorbar(art, ax=ax, label="f3: hyperextension penalty")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("f1: knee RMS error [rad]")
    ax.set_ylabel("E0 - f2: energy lost [J]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
