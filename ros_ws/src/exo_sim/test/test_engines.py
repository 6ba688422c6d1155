"""Every engine against the reference (the headless loop) on every model it takes.

Short runs with two seeds each (initial offsets differ), the model's own controller and one
more, with a perturbation where the engine takes hip forces. An engine either refuses a model's
runs, saying why, or reproduces the reference: the same steps and falls, positions to 1e-9 rad
over the first 50 steps (round-off; a contact model then amplifies it, see
``test_walker9_batch``), 1e-3 over the run. A scoring engine (prosthesis3's batched walk, which
keeps scores, not trajectories) either refuses or gives the scores of the reference's
trajectories to 1e-9 (relative).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig
from exo_core.errors import EngineError
from exo_plant.config import PlantConfig
from exo_plant.perturbation import PerturbationConfig, schedule
from exo_plant.policy import model_policy
from exo_plant.registry import BUILTIN_MODELS as MODEL_NAMES
from exo_sim.engine import (
    ENGINES,
    REFERENCE,
    REFERENCE_SCORING,
    SCORING_ENGINES,
    Engine,
    PreparingEngine,
    Run,
    ScoringEngine,
    engine_for,
    scoring_engine_for,
)

DURATION_S = {"ssp4": 0.1, "leg7": 0.05, "walker9": 0.1, "prosthesis3": 0.005}
SECOND_LAW = {"ssp4": "pd", "leg7": "pd", "walker9": "pd", "prosthesis3": "impedance"}


def _runs(model: str, perturbed: bool) -> list[Run]:
    policy = model_policy(model)
    duration = DURATION_S[model]
    defaults = policy.plant_defaults(duration)
    runs = []
    for seed, law in enumerate((policy.controller, SECOND_LAW[model])):
        plant = PlantConfig.from_mapping(
            {
                **defaults,
                "model": model,
                "duration_s": duration,
                "seed": seed,
                "initial_offset_std_rad": 0.01 if model != "prosthesis3" else 0.0,
                "sensor_noise_std_rad": 0.0,
            }
        )
        ctrl = ControllerConfig.from_mapping(
            {
                **policy.controller_defaults(duration),
                "controller": law,
                "model": model,
            }
        )
        forces = ()
        if perturbed:
            pert = PerturbationConfig(kind="type2", seed=seed, interval_s=0.02, type2_max_n=20.0)
            forces = tuple(schedule(pert, duration))
        runs.append(Run(plant, ctrl, forces))
    return runs


def _every_case(
    engines: tuple[Engine, ...] | tuple[ScoringEngine, ...], what: str
) -> pytest.MarkDecorator:
    """Parametrize over every engine of ``engines``, every model, plain and pushed."""
    cases = [(e, m, p) for e in engines for m in MODEL_NAMES for p in (False, True)]
    return pytest.mark.parametrize(
        "engine, model, perturbed",
        cases,
        ids=[f"{e.name}{what}-{m}-{'pushed' if p else 'plain'}" for e, m, p in cases],
    )


def _refused(engine: Engine | ScoringEngine, runs: list[Run], go: Callable[[], object]) -> bool:
    """Whether ``engine`` refuses ``runs``; if so, ``go`` (running them) raises its refusal."""
    if engine.refusal(runs) is None:
        return False
    with pytest.raises(EngineError, match=engine.name):
        go()
    return True


@_every_case(ENGINES, "")
def test_an_engine_refuses_or_reproduces_the_reference(
    engine: Engine, model: str, perturbed: bool
) -> None:
    runs = _runs(model, perturbed)
    if _refused(engine, runs, lambda: engine.run(runs)):
        assert engine is not REFERENCE
        return
    got, want = engine.run(runs), REFERENCE.run(runs)
    assert len(got) == len(want) == len(runs)
    for a, b in zip(got, want, strict=True):
        assert a.joint_names == b.joint_names
        assert a.t_ns.tolist() == b.t_ns.tolist()
        assert a.fallen_ns == b.fallen_ns
        assert a.diverged_ns == b.diverged_ns is None
        assert np.abs(a.q[:50] - b.q[:50]).max() <= 1e-9
        assert np.abs(a.q - b.q).max() <= 1e-3
        assert np.array_equal(np.isnan(a.command), np.isnan(b.command))
        if engine.exact:
            for name in ("q", "q_measured", "qd", "effort_applied", "q_ref", "u_ff"):
                assert np.array_equal(getattr(a, name), getattr(b, name)), name


# walker9's cases use RK4 (its Rosenbrock-W default holds these periods: at 11 ms the PD walker
# falls at 0.264 s, the LQR walker walks on).
DIVERGING = {  # (period, duration): a control period the model cannot follow under the law
    ("ssp4", "lqr"): (0.05, 0.3),  # diverges after 4 rows
    ("ssp4", "pd"): (0.02, 0.3),  # 7 rows
    ("walker9", "pd"): (0.011, 0.5),  # at once: 1 row (0.01 holds, at the stored gait states)
    ("walker9", "periodic_lqr"): (0.02, 0.5),  # at once: 1 row
}


@pytest.mark.parametrize(("model", "law"), sorted(DIVERGING))
def test_every_engine_ends_a_diverging_run_where_the_reference_does(model: str, law: str) -> None:
    policy = model_policy(model)
    period, duration = DIVERGING[model, law]
    plant = PlantConfig.from_mapping(
        {**policy.plant_defaults(duration), "model": model, "control_period_s": period}
        | {"duration_s": duration, "sensor_noise_std_rad": 0.0}
        | ({"integrator": "rk4"} if model == "walker9" else {})
    )
    ctrl = ControllerConfig.from_mapping(
        {**policy.controller_defaults(duration), "controller": law, "model": model}
        | {"control_period_s": period}
    )
    runs = [Run(plant, ctrl)]
    (want,) = REFERENCE.run(runs)
    assert want.diverged_ns is not None and want.fallen_ns is None
    assert want.diverged_ns == want.t_ns[-1] + round(period * 1e9)  # after the last row
    assert np.isfinite(want.q).all() and np.abs(want.qd).max() <= 1e4
    taken = [e for e in ENGINES if e is not REFERENCE and e.refusal(runs) is None]
    assert taken, "a fast engine takes these runs"
    for engine in taken:
        (got,) = engine.run(runs)
        assert got.diverged_ns == want.diverged_ns, engine.name
        assert got.t_ns.tolist() == want.t_ns.tolist(), engine.name
        assert np.allclose(got.q, want.q, rtol=1e-9, atol=1e-9), engine.name


@_every_case(SCORING_ENGINES, "-scores")
def test_a_scoring_engine_refuses_or_reproduces_the_reference_scores(
    engine: ScoringEngine, model: str, perturbed: bool
) -> None:
    runs = _runs(model, perturbed)
    if _refused(engine, runs, lambda: engine.scores(runs)):
        assert engine is not REFERENCE_SCORING or model != "prosthesis3"
        return
    got, want = engine.scores(runs), REFERENCE_SCORING.scores(runs)
    assert len(got) == len(want) == len(runs)
    for a, b in zip(got, want, strict=True):
        for key, value in asdict(b).items():
            assert asdict(a)[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_the_prosthesis_batch_scores_the_models_own_runs() -> None:
    runs = _runs("prosthesis3", False)
    assert scoring_engine_for(runs).name == "prosthesis3_batch"
    assert scoring_engine_for(_runs("prosthesis3", True)) is REFERENCE_SCORING  # hip forces
    assert "prosthesis3" in (REFERENCE_SCORING.refusal(_runs("ssp4", False)) or "")


def test_every_engine_takes_some_model_and_the_reference_takes_all() -> None:
    for model in MODEL_NAMES:
        assert REFERENCE.refusal(_runs(model, True)) is None
    for engine in ENGINES:
        assert any(engine.refusal(_runs(m, False)) is None for m in MODEL_NAMES), engine.name


def test_engine_for_picks_a_fast_engine_when_one_takes_the_runs() -> None:
    assert engine_for(_runs("ssp4", False)).name == "ssp4_batch"
    assert engine_for(_runs("ssp4", True)).name == "headless"  # ssp4's batch takes no forces
    assert engine_for(_runs("walker9", True)).name == "walker9_batch"
    assert engine_for(_runs("leg7", False)) is REFERENCE
    assert engine_for(_runs("ssp4", False), exact=True) is REFERENCE
    assert engine_for(_runs("walker9", True), exact=True) is REFERENCE


def test_a_prepared_loop_is_the_run() -> None:
    runs = _runs("ssp4", False)
    engine = engine_for(runs)
    assert isinstance(engine, PreparingEngine)
    for a, b in zip(engine.prepare(runs)(), engine.run(runs), strict=True):
        assert np.array_equal(a.q, b.q) and np.array_equal(a.command, b.command, equal_nan=True)
