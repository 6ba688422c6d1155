"""One protocol for every way of running scenarios headless, and the engines that implement it.

The headless loop (``exo_sim.headless.simulate``) is the reference definition of a lockstep
step: measure, command, check, advance, as the graph does it. The other engines are faster
forms of the same step for the models they support: ``ssp4_batch`` (closed-form dynamics in a
compiled loop) and ``walker9_batch`` (closed-form dynamics, vectorized over runs). Each says
which runs it cannot take (``refusal``: a model it has no form of, a law it cannot tabulate,
sensor noise it does not draw) rather than guessing, and ``exo_sim/test/test_engines.py`` runs every
engine against the reference on every model it takes. prosthesis3's batched walk returns
scores, not trajectories (``exo_sim.prosthesis_batch.simulate_many``), and is checked against
the reference's scores in its own tests.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

from exo_controllers.config import ControllerConfig
from exo_core.errors import EngineError
from exo_core.records import Trajectory
from exo_plant.scenario import PlantConfig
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

    def refusal(self, runs: Sequence[Run]) -> str | None:
        """Why this engine cannot run ``runs`` together, or None when it can."""
        ...

    def run(self, runs: Sequence[Run]) -> list[Trajectory]:
        """Every run to its end (``EngineError`` with the refusal when it cannot)."""
        ...


def _refuse(engine: Engine, runs: Sequence[Run]) -> None:
    why = engine.refusal(runs)
    if why is not None:
        raise EngineError(f"{engine.name}: {why}")


class HeadlessEngine:
    """The reference: ``simulate`` of each run, one after the other (any model, any law)."""

    name = "headless"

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

    def run(self, runs: Sequence[Run]) -> list[Trajectory]:
        """``simulate_batch`` of the runs."""
        from exo_sim.batch import simulate_batch

        _refuse(self, runs)
        return simulate_batch([r.plant for r in runs], [r.controller for r in runs])


class Walker9BatchEngine:
    """walker9 under ``periodic_lqr`` or ``pd`` with exact sensors, vectorized over the runs."""

    name = "walker9_batch"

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

    def run(self, runs: Sequence[Run]) -> list[Trajectory]:
        """``simulate_walkers`` of the runs."""
        from exo_sim.walker9_batch import simulate_walkers

        _refuse(self, runs)
        return simulate_walkers(
            [r.plant for r in runs], [r.controller for r in runs], [r.hip_forces for r in runs]
        )


REFERENCE: Engine = HeadlessEngine()
ENGINES: tuple[Engine, ...] = (REFERENCE, Ssp4BatchEngine(), Walker9BatchEngine())


def engine_for(runs: Sequence[Run]) -> Engine:
    """The first engine after the reference that takes ``runs``, else the reference."""
    for engine in ENGINES[1:]:
        if engine.refusal(runs) is None:
            return engine
    return REFERENCE
