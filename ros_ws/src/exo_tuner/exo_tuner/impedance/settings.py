"""One impedance tuning run's settings, validated, and the walk every candidate is scored on.

The defaults are the paper's: Table IV's NSBBO, a 10 s walk of ``prosthesis3`` at 20 kHz (the
model's own policy), Table V's P3 as the pseudo-weights to choose by.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import NoReturn

import numpy as np

from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_plant.policy import model_policy
from exo_tuner.impedance.variables import KINDS, KNOTS
from exo_tuner.optim.nsbbo import MUTATION_RATE, N_ELITES, POP_SIZE

GENERATIONS = {"constant": 400, "spline": 700}  # Table IV; section VII-B
WALK_S = 10.0  # the paper's walk, s
# 20 kHz: Table V's knee gains need it (laws.impedance); the model's own policy.
CONTROL_PERIOD_S = model_policy("prosthesis3").control_period_s
TARGET_W = (0.36, 0.15, 0.49)  # Table V's P3, the paper's pick
V_THRESHOLD_V = 15.0  # eq. 23's V_th (exo_scoring.prosthesis.DEFAULT_V_THRESHOLD_V)
# The control-rate check: the front walked again at RATE_CHECK x the rate (search.rate_converged).
RATE_CHECK = 2
CHOOSE_MAX_F1_RAD = 0.1
CHOOSE_MAX_HYPEREXTENSION_DEG = 10.0


def walk_config(walk_s: float, control_period_s: float) -> PlantConfig:
    """A walk of ``prosthesis3`` under its policy (from the reference, exact sensors).

    The model's policy (``exo_plant.policy``) is what every run of prosthesis3 starts from; this
    sets only the walk's length and its control period (a scenario sets the rest: ``exo tune
    impedance --scenario``).
    """
    values = {
        **model_policy("prosthesis3").plant_defaults(walk_s),
        "model": "prosthesis3",
        "control_period_s": control_period_s,
        "duration_s": walk_s,
    }
    return PlantConfig.from_mapping(values)


WALK = walk_config(WALK_S, CONTROL_PERIOD_S)  # the paper's: 10 s at 20 kHz


@dataclass(frozen=True)
class ImpedanceTuningConfig:
    """One tuning run; defaults are the paper's (Table IV, a 10 s walk at 20 kHz).

    Attributes:
        kind: ``"constant"`` (5 variables) or ``"spline"`` (``3 knots + 2``).
        knots: Spline knots per impedance parameter, >= 3 (``spline`` only; the paper's 10).
        pop_size: Islands, > ``n_elites`` (Table IV: 50).
        generations: Generations in all, >= 1 (Table IV: 400; 700 for ``spline``).
        walk: The walk every candidate is scored on: a ``prosthesis3`` plant (its duration,
            control period, phases, seed, capacitor...; a scenario's, ``exo tune impedance
            --scenario``). Default ``WALK``, the paper's 10 s at 20 kHz (its gains need 5e-5 s).
            ``duration_s`` 0 walks the whole reference (10 s per phase).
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
    walk: PlantConfig = WALK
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
        if self.walk.model != "prosthesis3":
            _bad("model", self.walk.model, "the impedance tuner walks prosthesis3")
        duration = self.walk.duration_s
        if duration and not self.walk.control_period_s < duration:
            _bad("control_period_s", self.walk.control_period_s, "must be shorter than the walk")
        if not (math.isfinite(self.mutation_rate) and 0.0 <= self.mutation_rate <= 1.0):
            _bad("mutation_rate", self.mutation_rate, "must be a probability in [0, 1]")
        w = np.asarray(self.target_w, dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)) or np.any(w < 0.0):
            _bad("target_w", self.target_w, "needs 3 finite weights >= 0, one per objective")
        if not abs(float(w.sum()) - 1.0) < 1e-6:
            _bad("target_w", self.target_w, "must sum to 1 (eq. 34's weights do)")
        if not (math.isfinite(self.v_threshold_v) and self.v_threshold_v >= 0.0):
            _bad("v_threshold_v", self.v_threshold_v, "must be finite and >= 0")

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
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}
        out["walk"] = asdict(self.walk)  # plain data: compared with a checkpoint's
        return out


def _bad(name: str, value: object, rule: str) -> NoReturn:
    raise ParameterError(name, value, rule)


def _require_int(name: str, value: object, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        _bad(name, value, f"must be an integer >= {minimum}")
