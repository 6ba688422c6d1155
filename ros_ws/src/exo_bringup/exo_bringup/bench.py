"""``exo bench``: real-time factors of the headless loop and of the graph, and the per-step split.

A benchmark prints numbers; nothing here asserts. Each figure is the best of ``repeats`` runs
(the least disturbed by the rest of the machine).
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from dataclasses import replace
from functools import partial
from pathlib import Path

import numpy as np

from exo_bringup.graph import run_graph
from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.base import GroundReactionLaw
from exo_plant.config import PlantConfig
from exo_plant.plant_core import PlantCore
from exo_sim.engine import (
    REFERENCE,
    REFERENCE_SCORING,
    Engine,
    PreparingEngine,
    Run,
    ScoringEngine,
    engine_for,
    scoring_engine_for,
)
from exo_tuner.sweep import DEFAULT_BATCH


def _split(
    plant_config: PlantConfig, controller_config: ControllerConfig
) -> tuple[float, float, float]:
    """Seconds per step in dynamics and in the control law, and steps, of one headless loop."""
    plant = PlantCore(plant_config)
    law = build_law(controller_config)
    names = list(plant.command_names)
    t_dyn = t_law = 0.0
    clock = time.perf_counter
    ground = law if isinstance(law, GroundReactionLaw) else None
    while not plant.done:
        m = plant.measure()
        if ground is not None and m.ground_reaction is not None:
            ground.set_ground_reaction(m.ground_reaction.fx_n, m.ground_reaction.fz_n)
        t0 = clock()
        u = law.command(m.t_ns, m.q_measured, m.qd)
        t1 = clock()
        plant.advance(plant.check_command(names, u.tolist()))
        t2 = clock()
        t_law += t1 - t0
        t_dyn += t2 - t1
    return t_dyn / plant.n_steps, t_law / plant.n_steps, float(plant.n_steps)


# Per fast engine: the scenarios of its batched figure, and whether it is compiled (numba) so
# that one scenario alone is worth timing too.
_BATCHES = {
    "ssp4_batch": (256, True),
    "walker9_batch": (DEFAULT_BATCH, False),
    "prosthesis3_batch": (25, True),
}
_NO_FAST_ENGINE = 256  # the batch size the report names when no fast engine takes the scenario


def _fast_loops(
    plant_config: PlantConfig, controller_config: ControllerConfig
) -> tuple[int, Callable[[], object] | None, Callable[[], object] | None]:
    """The fast engine's loops (``engine_for``): one scenario (compiled only) and a batch.

    The scenario as given, else without sensor noise, else also starting on the reference
    (what the batched walker9 and prosthesis3 engines take); the batch varies the seed. Each
    loop is set up (designed, compiled or loaded from numba's cache) and run once before it
    is timed. None where no fast engine takes the scenario.
    """
    exact = replace(plant_config, sensor_noise_std_rad=0.0)
    for plant in (plant_config, exact, replace(exact, initial_offset_std_rad=0.0)):
        one = [Run(plant, controller_config)]
        engine, scoring = engine_for(one), scoring_engine_for(one)
        if engine is REFERENCE and scoring is REFERENCE_SCORING:
            continue
        name = engine.name if engine is not REFERENCE else scoring.name
        size, compiled = _BATCHES.get(name, (_NO_FAST_ENGINE, False))
        many = [Run(replace(plant, seed=plant.seed + i), controller_config) for i in range(size)]
        first = _loop(engine, scoring, one)
        first()
        return size, first if compiled else None, _loop(engine, scoring, many)
    return _NO_FAST_ENGINE, None, None


def _loop(engine: Engine, scoring: ScoringEngine, runs: list[Run]) -> Callable[[], object]:
    """``runs`` on the fast one of the two, set up: only the loop is left to time."""
    if engine is REFERENCE:
        return partial(scoring.scores, runs)
    if isinstance(engine, PreparingEngine):
        return engine.prepare(runs)
    return partial(engine.run, runs)


def run_bench(
    plant_config: PlantConfig, controller_config: ControllerConfig, repeats: int = 3
) -> dict[str, object]:
    """Measure and return the report (keys are human-readable, values numbers or strings)."""
    sim_s = PlantCore(plant_config).n_steps * plant_config.control_period_s
    headless = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        REFERENCE.run([Run(plant_config, controller_config)])
        headless.append(time.perf_counter() - t0)
    splits = [_split(plant_config, controller_config) for _ in range(repeats)]
    dyn = min(s[0] for s in splits)
    law = min(s[1] for s in splits)
    batch_size, compiled_loop, batch_loop_of = _fast_loops(plant_config, controller_config)
    compiled_one: list[float] = []
    batch_loop: list[float] = []
    for _ in range(repeats):
        if compiled_loop is not None:
            t0 = time.perf_counter()
            compiled_loop()
            compiled_one.append(time.perf_counter() - t0)
        if batch_loop_of is not None:
            t0 = time.perf_counter()
            batch_loop_of()
            batch_loop.append(time.perf_counter() - t0)
    periodic = (  # the periodic LQR's design, or pd's counterpart gains of one
        controller_config.controller in ("periodic_lqr", "pd")
        and controller_config.settings.qr_ratio > 0.0
    )
    if periodic:
        from exo_controllers import builtin

        builtin._design.cache_clear()  # time the design itself, not the process's cache
    t0 = time.perf_counter()
    build_law(controller_config)
    design_s = time.perf_counter() - t0
    graph, graph_rec, graph_own = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats):
            graph.append(run_graph(plant_config, controller_config, None).wall_s)
            graph_rec.append(
                run_graph(plant_config, controller_config, Path(tmp) / f"b{i}.mcap").wall_s
            )
            graph_own.append(
                run_graph(
                    plant_config,
                    controller_config,
                    Path(tmp) / f"p{i}.mcap",
                    recorder_process=True,
                ).wall_s
            )
    g, gr, go = min(graph), min(graph_rec), min(graph_own)
    steps = splits[0][2]
    per_step_graph = g / steps
    core = PlantCore(plant_config)
    extra: dict[str, object] = {}
    if periodic:
        from exo_controllers.builtin import periodic_design

        d = periodic_design(controller_config)
        extra["periodic LQR design"] = (
            f"{len(d.node_times_s)} nodes, {d.sweeps} Riccati sweeps, change {d.change:.1e}, "
            f"residual {d.residual:.1e}, monodromy spectral radius {d.spectral_radius:.3f}, "
            f"worst cond(I - h A) {d.max_condition:.2e} at node {d.max_condition_node}"
        )
    return {
        "scenario": f"{plant_config.model}/{controller_config.controller}, "
        f"{1.0 / plant_config.control_period_s:.0f} Hz control, {sim_s:.3f} s simulated, "
        f"{int(steps)} steps",
        "integrator": f"RK4, {core.substeps} substep(s) per control period",
        **extra,
        "headless real-time factor (incl. setup)": _sig(sim_s / min(headless)),
        "headless real-time factor (loop only)": round(
            plant_config.control_period_s / (dyn + law), 1
        ),
        "headless compiled (the tuners' kernels), one scenario": (
            _sig(sim_s / min(compiled_one)) if compiled_one else "no compiled model"
        ),
        f"headless batched, {batch_size} scenarios: aggregate real-time factor (loop)": (
            _sig(batch_size * sim_s / min(batch_loop)) if batch_loop else "no batched model"
        ),
        "controller design (gains + tables) per scenario (ms)": round(design_s * 1e3, 1),
        # Three significant digits: a slow machine's 0.03x is not 0.
        "graph real-time factor, no recorder": _sig(sim_s / g),
        "graph real-time factor, with recorder": _sig(sim_s / gr),
        "recorder overhead (% of graph wall time)": round(100.0 * (gr - g) / g, 1),
        "graph real-time factor, recorder in its own process": _sig(sim_s / go),
        "recorder overhead, own process (% of graph wall time)": round(100.0 * (go - g) / g, 1),
        "per step: dynamics (us)": round(dyn * 1e6, 1),
        "per step: control law (us)": round(law * 1e6, 1),
        "per step: messaging and executor (us)": round((per_step_graph - dyn - law) * 1e6, 1),
        "per step: graph total (us)": round(per_step_graph * 1e6, 1),
        "repeats": repeats,
        "numpy": np.__version__,
    }


def _sig(value: float, digits: int = 3) -> float:
    """``value`` to ``digits`` significant digits."""
    return float(f"{value:.{digits}g}")
