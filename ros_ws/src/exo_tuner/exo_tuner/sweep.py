"""The Q/R study of Nataraj & van den Bogert (2017), section 2.5 and Fig. 7 (pure; no ROS).

Source: ``shared/papers/nataraj_vandenbogert_2017_lqr_walking.md``. For each ratio
``phi = Q/R`` of ``PAPER_RATIOS``, the periodic LQR (``periodic_lqr``) and its PD counterpart
(``pd`` with the same ``qr_ratio``: the largest absolute LQR position and velocity gain of each
joint) walk ``cycles`` gait cycles of walker9 under each perturbation type, one run per seed:

* type 1 (growing forward pushes) gives the time-to-fall, by the paper's 20-SD hip-height rule
  (``exo_scoring.walker9``);
* type 2 (+-5 N) gives the effort: RMS of the feedback and of the total torque, summed over the
  six joints, and whether the controller fell at all (Fig. 7's "successful" controllers are the
  ones with no type-2 fall).

Choices where the paper is silent (stated here and in the output):

* A type-1 run that does not fall within the ``cycles`` cycles is CENSORED: it enters the mean
  with the run's length (a lower bound), and the table counts such runs. The paper chose ten
  cycles so that every controller fell.
* The plant is the paper's simulation: no sensor noise, no initial offset, the optimal gait's
  start state; joint torques saturate at the plant's default 500 N m (the paper names no limit).
* Type 1's bound grows from t = 0 at 10 N/s, as ``exo_plant.perturbation`` implements it; the
  perturbation seed is the run's seed.

The study's plant, the controllers' settings besides the law and ``qr_ratio``, and the
perturbation's besides its kind and seed come from a base (``StudyBase``): the paper's
(``PAPER_BASE``, the choices above) or a walker9 scenario's (``exo sweep qr --scenario``).

Runs are independent headless simulations, spread over ``workers`` processes (each designs
each ratio's gains once), on the engine ``exo_sim.engine.engine_for`` picks: in chunks, the
batched walker (``walker9_batch``) where it takes them; one by one, the reference
(``exo_sim.headless.simulate``, the same cores as the graph).
"""

from __future__ import annotations

import math
import multiprocessing
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from exo_controllers.config import ControllerConfig, shared_keys
from exo_core.records import Trajectory
from exo_plant.config import PlantConfig
from exo_plant.perturbation import PerturbationConfig
from exo_plant.references.walker9 import CYCLE_S
from exo_tuner.errors import ExoTunerError

PAPER_RATIOS = (0.001, 0.01, 0.1, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 1000.0, 10000.0)
CONTROLLERS = ("periodic_lqr", "pd")
KINDS = ("type1", "type2")
PAPER_SEEDS = 20
PAPER_CYCLES = 10
# Runs per lockstep chunk: large enough to amortize numpy's per-call cost (the closed-form
# dynamics cost ~9 us per state at 50 rows against ~36 us for one state through Pinocchio,
# measured), small enough that a chunk's stored trajectories stay ~150 MB.
DEFAULT_BATCH = 24


@dataclass(frozen=True)
class StudyBase:
    """What every run of the study starts from: a plant, a controller's, a perturbation's settings.

    Each run sets its law, ``qr_ratio``, cycles, seed and perturbation kind over them.

    Raises:
        ExoTunerError: The model is not walker9 or the law not one of the study's.
    """

    plant: PlantConfig
    controller: ControllerConfig
    perturbation: PerturbationConfig = field(default_factory=PerturbationConfig)

    def __post_init__(self) -> None:
        if self.plant.model != "walker9" or self.controller.model != "walker9":
            raise ExoTunerError(f"the Q/R study runs walker9, not {self.plant.model}")
        if self.controller.controller not in CONTROLLERS:
            raise ExoTunerError(
                f"the Q/R study runs {' and '.join(CONTROLLERS)}, not {self.controller.controller}"
            )


# The paper's simulation (see the module docstring): exact sensors, on the gait.
_PAPER_PLANT = PlantConfig(model="walker9", initial_offset_std_rad=0.0, sensor_noise_std_rad=0.0)
PAPER_BASE = StudyBase(
    _PAPER_PLANT,
    ControllerConfig(
        controller=CONTROLLERS[0], model="walker9", control_period_s=_PAPER_PLANT.control_period_s
    ),
)


@dataclass(frozen=True)
class SweepRun:
    """One simulation of the study."""

    controller: str
    ratio: float
    kind: str
    seed: int
    cycles: int = PAPER_CYCLES
    gait: str = ""  # walker9's reference gait ("": the base's)
    base: StudyBase = PAPER_BASE


@dataclass(frozen=True)
class RunResult:
    """What one run gave (times in s, torques in N m)."""

    controller: str
    ratio: float
    kind: str
    seed: int
    duration_s: float
    time_to_fall_s: float | None  # 20-SD rule
    time_below_075_s: float | None
    rms_total_n_m: float
    rms_feedback_n_m: float


def _configs(run: SweepRun) -> tuple[PlantConfig, ControllerConfig, PerturbationConfig]:
    """The run's configurations: its base with the run's law, ratio, cycles, seed and kind.

    The run lasts its cycles (``duration_s`` 0: the whole reference of ``cycles`` phases). The
    run's law keeps the base's settings when it is the base's law; else (the PD counterpart of a
    periodic LQR base, or the reverse) it takes the base's ``cycle_nodes``. Either way the run's
    ``qr_ratio`` is set.
    """
    base = run.base
    gait = run.gait or base.plant.gait
    plant = replace(base.plant, phases=run.cycles, duration_s=0.0, seed=run.seed, gait=gait)
    shared = {k: getattr(base.controller, k) for k in shared_keys()}
    settings = base.controller.settings
    own = (
        asdict(settings)
        if run.controller == base.controller.controller
        else {"cycle_nodes": settings.cycle_nodes}
    )
    controller = ControllerConfig.of(
        run.controller,
        **{**shared, **own, "phases": run.cycles, "gait": gait, "qr_ratio": run.ratio},
    )
    return plant, controller, replace(base.perturbation, kind=run.kind, seed=run.seed)


def _result(run: SweepRun, plant: PlantConfig, traj: Trajectory) -> RunResult:
    from exo_plant.references.walker9 import Walker9Reference
    from exo_scoring.walker9.scores import score_walker9

    # The fall rule's SD is the run's own gait's.
    reference = Walker9Reference(run.cycles, gait=plant.gait) if plant.gait else None
    scores = score_walker9(traj, reference=reference)
    return RunResult(
        controller=run.controller,
        ratio=run.ratio,
        kind=run.kind,
        seed=run.seed,
        duration_s=float(traj.t_ns[-1]) * 1e-9,
        time_to_fall_s=scores.time_to_fall_sd_s,
        time_below_075_s=scores.time_to_fall_height_s,
        rms_total_n_m=scores.rms_total_torque_nm,
        rms_feedback_n_m=scores.rms_feedback_torque_nm,
    )


def _simulate(runs: Sequence[SweepRun], exact: bool) -> list[RunResult]:
    """Simulate ``runs`` on the engine ``engine_for`` picks and score each.

    ``exact``: on an engine that reproduces the reference bit for bit (the reference).
    """
    from exo_plant.perturbation import schedule
    from exo_sim.engine import Run, engine_for

    configs = [_configs(r) for r in runs]
    jobs = [
        Run(plant, controller, tuple(schedule(pert, r.cycles * CYCLE_S)))
        for (plant, controller, pert), r in zip(configs, runs, strict=True)
    ]
    trajs = engine_for(jobs, exact=exact).run(jobs)
    return [_result(r, c[0], t) for r, c, t in zip(runs, configs, trajs, strict=True)]


def run_one(run: SweepRun) -> RunResult:
    """Simulate one run on the reference (``simulate``, the graph's cores) and score it."""
    return _simulate([run], exact=True)[0]


def run_chunk(runs: Sequence[SweepRun]) -> list[RunResult]:
    """Simulate ``runs`` together and score each.

    In lockstep, vectorized, where ``walker9_batch`` takes them; else one by one on the
    reference. The runs must share ``cycles``. Batched and single runs agree to round-off
    amplified by the walk (``exo_sim/test/test_walker9_batch.py``), not bit for bit.
    """
    return _simulate(runs, exact=False)


def plan(
    ratios: Sequence[float] = PAPER_RATIOS,
    seeds: int = PAPER_SEEDS,
    cycles: int = PAPER_CYCLES,
    controllers: Sequence[str] = CONTROLLERS,
    gait: str = "",
    base: StudyBase = PAPER_BASE,
) -> list[SweepRun]:
    """Every run of the study from ``base``, grouped by ratio (a worker reuses its design)."""
    if not ratios:
        raise ExoTunerError("the sweep needs at least one Q/R ratio")
    for r in ratios:
        if not (math.isfinite(r) and r > 0.0):
            raise ExoTunerError(f"Q/R ratio {r!r} must be finite and > 0")
    if seeds < 1 or cycles < 1:
        raise ExoTunerError(f"seeds ({seeds}) and cycles ({cycles}) must be >= 1")
    bad = [c for c in controllers if c not in CONTROLLERS]
    if bad:
        raise ExoTunerError(f"unknown sweep controller {bad[0]!r}; known: {', '.join(CONTROLLERS)}")
    return [
        SweepRun(c, float(r), kind, seed, cycles, gait, base)
        for r in ratios
        for c in controllers
        for kind in KINDS
        for seed in range(seeds)
    ]


def run_sweep(
    runs: Sequence[SweepRun],
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
    batch: int = DEFAULT_BATCH,
) -> list[RunResult]:
    """All ``runs`` (in their order in the result) on ``workers`` spawned processes (1: here).

    ``batch`` > 1: chunks of that many runs in lockstep (``run_chunk``); 1: one ``simulate``
    per run (``run_one``).
    """
    if workers < 1 or batch < 1:
        raise ExoTunerError(f"workers ({workers}) and batch ({batch}) must be >= 1")
    chunks = [list(runs[i : i + batch]) for i in range(0, len(runs), batch)]
    task = run_chunk if batch > 1 else _run_singly
    results: list[RunResult] = []

    def note(done: list[RunResult]) -> None:
        results.extend(done)
        if progress is not None:
            progress(len(results), len(runs))

    if workers == 1:
        for chunk in chunks:
            note(task(chunk))
        return results
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        for done in pool.map(task, chunks, chunksize=1):
            note(done)
    return results


def _run_singly(runs: Sequence[SweepRun]) -> list[RunResult]:
    return [run_one(r) for r in runs]


@dataclass(frozen=True)
class SummaryRow:
    """One controller at one ratio: Fig. 7's point with its standard deviations."""

    controller: str
    ratio: float
    fall_mean_s: float  # type 1, censored runs at their length
    fall_sd_s: float
    censored: int  # type-1 runs that did not fall
    type1_runs: int
    feedback_mean_n_m: float  # type 2
    feedback_sd_n_m: float
    total_mean_n_m: float
    type2_falls: int
    type2_runs: int

    @property
    def successful(self) -> bool:
        """No fall under type 2 (Fig. 7, bottom)."""
        return self.type2_falls == 0


def summarize(results: Iterable[RunResult]) -> list[SummaryRow]:
    """Mean and SD (population) per controller and ratio, in ratio then controller order."""
    groups: dict[tuple[str, float], list[RunResult]] = {}
    for r in results:
        groups.setdefault((r.controller, r.ratio), []).append(r)
    rows = []
    order = {c: i for i, c in enumerate(CONTROLLERS)}
    for (controller, ratio), rs in sorted(groups.items(), key=lambda g: (g[0][1], order[g[0][0]])):
        t1 = [r for r in rs if r.kind == "type1"]
        t2 = [r for r in rs if r.kind == "type2"]
        falls = np.array(
            [r.duration_s if r.time_to_fall_s is None else r.time_to_fall_s for r in t1]
        )
        fb = np.array([r.rms_feedback_n_m for r in t2])
        tot = np.array([r.rms_total_n_m for r in t2])
        nan = float("nan")
        rows.append(
            SummaryRow(
                controller=controller,
                ratio=ratio,
                fall_mean_s=float(falls.mean()) if t1 else nan,
                fall_sd_s=float(falls.std()) if t1 else nan,
                censored=sum(r.time_to_fall_s is None for r in t1),
                type1_runs=len(t1),
                feedback_mean_n_m=float(fb.mean()) if t2 else nan,
                feedback_sd_n_m=float(fb.std()) if t2 else nan,
                total_mean_n_m=float(tot.mean()) if t2 else nan,
                type2_falls=sum(r.time_to_fall_s is not None for r in t2),
                type2_runs=len(t2),
            )
        )
    return rows


def format_table(rows: Sequence[SummaryRow]) -> str:
    """The study's table, one line per controller and ratio."""
    head = (
        "Q/R", "controller", "time-to-fall [s]", "not fallen", "feedback RMS [N m]",
        "total RMS [N m]", "type-2 falls",
    )  # fmt: skip
    cells = [list(head)]
    for r in rows:
        cells.append(
            [
                f"{r.ratio:g}",
                "LQR" if r.controller == "periodic_lqr" else "PD",
                f"{r.fall_mean_s:.2f} +- {r.fall_sd_s:.2f}",
                f"{r.censored}/{r.type1_runs}",
                f"{r.feedback_mean_n_m:.1f} +- {r.feedback_sd_n_m:.1f}",
                f"{r.total_mean_n_m:.1f}",
                f"{r.type2_falls}/{r.type2_runs}",
            ]
        )
    widths = [max(len(row[i]) for row in cells) for i in range(len(head))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def to_dict(results: Sequence[RunResult], rows: Sequence[SummaryRow]) -> dict[str, object]:
    """Every run and the summary, for ``--json``."""
    return {
        "runs": [asdict(r) for r in results],
        "summary": [{**asdict(r), "successful": r.successful} for r in rows],
    }


def plot_fig7(rows: Sequence[SummaryRow], path: Path) -> None:
    """Fig. 7: time-to-fall (type 1) against feedback torque RMS (type 2), +-1 SD bars.

    Top: every controller; bottom: the successful ones (no type-2 fall). Thicker bars for
    higher ratios, as in the paper; LQR as circles, PD as squares.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    fig, axes = plt.subplots(2, 1, figsize=(7.0, 8.5))
    ratios = sorted({r.ratio for r in rows})
    width = {ratio: 0.6 + 2.4 * i / max(1, len(ratios) - 1) for i, ratio in enumerate(ratios)}
    for ax, only_ok, title in (
        (axes[0], False, "all controllers"),
        (axes[1], True, "successful (no fall under type 2)"),
    ):
        for r in rows:
            if only_ok and not r.successful:
                continue
            lqr = r.controller == "periodic_lqr"
            ax.errorbar(
                r.feedback_mean_n_m,
                r.fall_mean_s,
                xerr=r.feedback_sd_n_m,
                yerr=r.fall_sd_s,
                fmt="o" if lqr else "s",
                color="tab:blue" if lqr else "tab:red",
                elinewidth=width[r.ratio],
                capsize=2,
                markersize=5,
            )
            ax.annotate(f"{r.ratio:g}", (r.feedback_mean_n_m, r.fall_mean_s), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")  # fmt: skip
        ax.set_xlabel("feedback torque RMS, type 2 [N m]")
        ax.set_ylabel("time-to-fall, type 1 [s]")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
    handles = [
        Line2D([], [], marker="o", color="tab:blue", linestyle="", label="LQR"),
        Line2D([], [], marker="s", color="tab:red", linestyle="", label="PD"),
    ]
    axes[0].legend(handles=handles)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
