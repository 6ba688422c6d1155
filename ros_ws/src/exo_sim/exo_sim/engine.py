"""One protocol for every way of running scenarios headless, and the engines that implement it.

The headless loop (``exo_sim.headless.simulate``) is the reference definition of a lockstep
step: measure, command, check, advance, as the graph does it. The other engines are faster
forms of the same step for the models they support: ``ssp4_batch`` (closed-form dynamics in a
compiled loop) and ``walker9_batch`` (closed-form dynamics, compiled loop). Each says
which runs it cannot take (``refusal``: a model it has no form of, a law it cannot tabulate,
sensor noise it does not draw) rather than guessing, and ``exo_sim/test/test_engines.py`` runs every
engine against the reference on every model it takes.

prosthesis3's batched walk (``prosthesis3_batch``, the impedance tuner's) keeps each walk's
scores, not its trajectory: a ``ScoringEngine``, whose reference is the headless loop's
trajectories scored by ``score_prosthesis`` (``ScoredEngine(REFERENCE)``); the same test runs it
against that reference.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import partial
from typing import Protocol, runtime_checkable

from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.base import ControlLaw
from exo_core.errors import EngineError
from exo_core.records import Trajectory
from exo_plant.config import PlantConfig
from exo_scoring.prosthesis import DEFAULT_V_THRESHOLD_V, ProsthesisScores
from exo_sim.batch import SHARED_FIELDS


@dataclass(frozen=True)
class Run:
    """One scenario to run headless: the plant, its controller, the hip forces applied.

    Attributes:
        plant, controller: the run's configurations.
        hip_forces: ``(stamp_ns, force_x_n)`` pairs, each held from its stamp (the
            perturbation's schedule, as the plant applies ``/hip_force``).
    """

    plant: PlantConfig
    controller: ControllerConfig
    hip_forces: tuple[tuple[int, float], ...] = ()


class Engine(Protocol):
    """What every engine does: run scenarios to their end, one ``Trajectory`` each."""

    @property
    def name(self) -> str:
        """A short name (``headless``, ``ssp4_batch``, ...)."""
        ...

    @property
    def exact(self) -> bool:
        """Its trajectories are the reference's bit for bit (else to round-off, amplified)."""
        ...

    def refusal(self, runs: Sequence[Run]) -> str | None:
        """Why this engine cannot run ``runs`` together, or None when it can."""
        ...

    def run(self, runs: Sequence[Run]) -> list[Trajectory]:
        """Every run to its end (``EngineError`` with the refusal when it cannot)."""
        ...


@runtime_checkable
class PreparingEngine(Engine, Protocol):
    """An engine whose set-up (control designs, tables) can be made apart from its loop.

    ``run(runs)`` is ``prepare(runs)()``; ``exo bench`` calls the two apart to time the loop
    alone, as a tuner that reuses one design over many runs sees it.
    """

    def prepare(self, runs: Sequence[Run]) -> Callable[[], list[Trajectory]]:
        """The loop over ``runs``, ready to start (``EngineError`` when it cannot run them)."""
        ...


class ScoringEngine(Protocol):
    """What an engine that keeps only each run's prosthesis3 scores does (no trajectories).

    prosthesis3's batched walk accumulates the scores step by step in its compiled loop: the
    tuner reads fourteen numbers of a 10 s walk at 20 kHz, not its 200 000 rows.
    """

    @property
    def name(self) -> str:
        """A short name (``headless``, ``prosthesis3_batch``)."""
        ...

    def refusal(self, runs: Sequence[Run]) -> str | None:
        """Why this engine cannot score ``runs`` together, or None when it can."""
        ...

    def scores(
        self, runs: Sequence[Run], v_threshold_v: float = DEFAULT_V_THRESHOLD_V
    ) -> list[ProsthesisScores]:
        """The scores of every run, as ``score_prosthesis`` gives them at ``v_threshold_v``."""
        ...


def _refuse(engine: Engine | ScoringEngine, runs: Sequence[Run]) -> None:
    why = engine.refusal(runs)
    if why is not None:
        raise EngineError(f"{engine.name}: {why}")


class HeadlessEngine:
    """The reference: ``simulate`` of each run, one after the other (any model, any law)."""

    name = "headless"
    exact = True

    def refusal(self, runs: Sequence[Run]) -> str | None:
        """None: the reference runs everything."""
        return None if runs else "no runs"

    def run(self, runs: Sequence[Run]) -> list[Trajectory]:
        """``simulate`` of each run."""
        from exo_sim.headless import simulate

        _refuse(self, runs)
        return [simulate(r.plant, r.controller, r.hip_forces) for r in runs]


def _shared_refusal(runs: Sequence[Run], model: str) -> str | None:
    if not runs:
        return "no runs"
    first = runs[0].plant
    for r in runs:
        if r.plant.model != model:
            return f"runs {model} only, not {r.plant.model}"
        for key in SHARED_FIELDS:
            if getattr(r.plant, key) != getattr(first, key):
                return f"batched runs must share {key!r}"
        if r.controller.control_period_s != r.plant.control_period_s:
            return "the controller's control_period_s must equal the plant's"
    return None


class Ssp4BatchEngine:
    """ssp4 under ``lqr`` or ``pd``, in the compiled loop of ``ssp4_kernel`` (no hip forces)."""

    name = "ssp4_batch"
    exact = False

    def refusal(self, runs: Sequence[Run]) -> str | None:
        """Runs of other models, other laws or with hip forces are refused."""
        why = _shared_refusal(runs, "ssp4")
        if why is not None:
            return why
        for r in runs:
            if r.controller.controller not in ("lqr", "pd"):
                return f"no batched form of {r.controller.controller} (lqr and pd only)"
            if r.hip_forces:
                return "takes no hip forces"
        return None

    def prepare(self, runs: Sequence[Run]) -> Callable[[], list[Trajectory]]:
        """``run_batch`` of the runs, each distinct controller designed once."""
        from exo_sim.batch import run_batch

        _refuse(self, runs)
        designs: dict[ControllerConfig, ControlLaw] = {}
        for r in runs:
            if r.controller not in designs:
                designs[r.controller] = build_law(r.controller)
        return partial(run_batch, [r.plant for r in runs], [designs[r.controller] for r in runs])

    def run(self, runs: Sequence[Run]) -> list[Trajectory]:
        """``run_batch`` of the runs (``simulate_batch``'s loop, one design per controller)."""
        return self.prepare(runs)()


class Walker9BatchEngine:
    """walker9 under ``periodic_lqr`` or ``pd`` with exact sensors, compiled, run after run."""

    name = "walker9_batch"
    exact = False

    def refusal(self, runs: Sequence[Run]) -> str | None:
        """Runs of other models, other laws or with sensor noise are refused."""
        why = _shared_refusal(runs, "walker9")
        if why is not None:
            return why
        for r in runs:
            if r.controller.controller not in ("periodic_lqr", "pd"):
                return f"no batched form of {r.controller.controller} (periodic_lqr and pd only)"
            if r.plant.sensor_noise_std_rad:
                return "needs exact sensors (sensor_noise_std_rad 0)"
        return None

    def prepare(self, runs: Sequence[Run]) -> Callable[[], list[Trajectory]]:
        """``prepare_walkers`` of the runs: the compiled loop, laws designed, tables made."""
        from exo_sim.walker9_batch import prepare_walkers

        _refuse(self, runs)
        return prepare_walkers(
            [r.plant for r in runs], [r.controller for r in runs], [r.hip_forces for r in runs]
        )

    def run(self, runs: Sequence[Run]) -> list[Trajectory]:
        """The runs' compiled loop (``simulate_walkers``)."""
        return self.prepare(runs)()


class ScoredEngine:
    """A trajectory engine's runs scored by ``score_prosthesis``: the scoring engines' reference."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.name = engine.name

    def refusal(self, runs: Sequence[Run]) -> str | None:
        """The engine's refusal, or the runs that are not prosthesis3's."""
        for r in runs:
            if r.plant.model != "prosthesis3":
                return f"scores prosthesis3 runs only, not {r.plant.model}"
        return self.engine.refusal(runs)

    def scores(
        self, runs: Sequence[Run], v_threshold_v: float = DEFAULT_V_THRESHOLD_V
    ) -> list[ProsthesisScores]:
        """``score_prosthesis`` of each trajectory."""
        from exo_scoring.prosthesis import score_prosthesis, series_from_trajectory

        _refuse(self, runs)
        return [
            score_prosthesis(series_from_trajectory(t), v_threshold_v)
            for t in self.engine.run(runs)
        ]


# What the batched walk's law shares with the plant: it runs on the plant's model and reference.
_LAW_ON_PLANT_FIELDS = (
    "phases",
    "reference_amplitudes_deg",
    "reference_period_s",
    "subject_height_m",
    "subject_mass_kg",
    "gait",
    "control_period_s",
)


class Prosthesis3BatchEngine:
    """prosthesis3 under ``impedance`` with exact sensors: ``prosthesis_batch.simulate_many``.

    Every run walks one plant (its seed aside: exact sensors and a start on the reference draw
    nothing), each with its own impedance; the law runs on the plant's model and reference, so
    a controller with a model copy of its own (``mass_scale``, another reference) is refused.
    """

    name = "prosthesis3_batch"

    def refusal(self, runs: Sequence[Run]) -> str | None:
        """Runs of other models or laws, with hip forces, or on different walks are refused."""
        from exo_sim.prosthesis_batch import refusal

        if not runs:
            return "no runs"
        first = runs[0].plant
        for r in runs:
            if r.plant.model != "prosthesis3":
                return f"runs prosthesis3 only, not {r.plant.model}"
            if r.controller.controller != "impedance":
                return f"no batched form of {r.controller.controller} (impedance only)"
            if r.hip_forces:
                return "takes no hip forces"
            if replace(r.plant, seed=first.seed) != first:
                return "batched runs must share the plant (all but the seed)"
            law, plant = r.controller, r.plant
            if law.mass_scale != 1.0 or any(
                getattr(law, key) != getattr(plant, key) for key in _LAW_ON_PLANT_FIELDS
            ):
                return "the law must run on the plant's model and reference (mass_scale 1)"
        return refusal(first, [r.controller.settings.params() for r in runs])

    def scores(
        self, runs: Sequence[Run], v_threshold_v: float = DEFAULT_V_THRESHOLD_V
    ) -> list[ProsthesisScores]:
        """``simulate_many`` of the runs' impedance settings on their shared walk."""
        from exo_sim.prosthesis_batch import simulate_many

        _refuse(self, runs)
        params = [r.controller.settings.params() for r in runs]
        return simulate_many(runs[0].plant, params, v_threshold_v)


REFERENCE: Engine = HeadlessEngine()
ENGINES: tuple[Engine, ...] = (REFERENCE, Ssp4BatchEngine(), Walker9BatchEngine())


REFERENCE_SCORING: ScoringEngine = ScoredEngine(REFERENCE)
SCORING_ENGINES: tuple[ScoringEngine, ...] = (REFERENCE_SCORING, Prosthesis3BatchEngine())


def _first_taking[E: (Engine, ScoringEngine)](engines: Sequence[E], runs: Sequence[Run]) -> E:
    """The first of ``engines`` after the reference (the first) that takes ``runs``, else it."""
    for engine in engines[1:]:
        if engine.refusal(runs) is None:
            return engine
    return engines[0]


def engine_for(runs: Sequence[Run], *, exact: bool = False) -> Engine:
    """The engine to run ``runs`` with: the first fast one that takes them, else the reference.

    ``exact``: only an engine whose trajectories are the reference's bit for bit (today the
    reference itself), for what promises the graph's numbers (``exo sim``) or a study's
    unbatched runs.
    """
    return _first_taking([e for e in ENGINES if e.exact or not exact], runs)


def scoring_engine_for(runs: Sequence[Run]) -> ScoringEngine:
    """The first scoring engine after the reference that takes ``runs``, else the reference."""
    return _first_taking(SCORING_ENGINES, runs)
