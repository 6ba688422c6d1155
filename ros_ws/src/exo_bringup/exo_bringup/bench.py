"""``exo bench``: real-time factors of the headless loop and of the graph, and the per-step split.

A benchmark prints numbers; nothing here asserts. Each figure is the best of ``repeats`` runs
(the least disturbed by the rest of the machine). Machines here vary 2-3x in speed from hour
to hour, so the graph's step is also given as a multiple of a floor timed in the same run:
rclpy's own round trip of a raw 4-joint JointState between two nodes on one EventsExecutor,
the least a lockstep step through rclpy can cost (``rclpy_floor_us``).

The report is a list of ``Figure``: a stable snake_case key with its unit in the name (what
``exo bench --json`` prints, for machines) and a label (the table, for people).
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np

from exo_bringup.graph import run_graph
from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.base import GroundReactionLaw
from exo_core.numerics import VARIABLE as NUMPY_VARIABLE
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
    "walker9_batch": (DEFAULT_BATCH, True),
    "prosthesis3_batch": (25, True),
}
_INTEGRATOR_NAMES = {
    "rk4": "RK4",
    "rosenbrock": "Rosenbrock-W, two stages (Verwer et al. 1999), compiled",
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


@dataclass(frozen=True)
class Figure:
    """One figure of the report.

    Attributes:
        key: snake_case, its unit at the end (``_us``, ``_ms``, ``_pct``, ``_rtf``, ``_hz``,
            ``_s``); stable across versions, for machines (``--json``).
        label: what the table shows, for people.
        value: a number, a string, or None where it does not apply (no compiled model).
    """

    key: str
    label: str
    value: float | int | str | None


FLOOR_TOPICS = ("/exo_bench_floor/state", "/exo_bench_floor/command")


@dataclass(frozen=True)
class StepMessage:
    """One more message the floor's plant publishes each round trip (``rclpy_floor_us``).

    ``topic``: the plant's topic it stands for (the floor publishes on one of its own);
    ``taken``: the floor's controller takes it too (a raw subscription that does nothing).
    """

    topic: str
    message_type: type
    data: bytes
    taken: bool = False


def contract_messages(
    plant_config: PlantConfig, controller_config: ControllerConfig
) -> tuple[StepMessage, ...]:
    """The plant's other messages of every step, beside the state (architecture.md, Data flow).

    ``/clock``, ``/reference`` and ``/ground_truth/joint_states`` for every model; a model
    with sensors of its own (prosthesis3) adds ``/ground_reaction``, which a
    ``GroundReactionLaw`` takes, and ``/capacitor``. Of the plant's types and sizes (the
    model's joints), with values that do not matter to the cost: what the topic contract
    costs a step with no model, no law and no conversion (``PlantNode._publish_state``
    publishes the same).
    """
    from geometry_msgs.msg import WrenchStamped
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import BatteryState, JointState

    core = PlantCore(plant_config)
    names = list(core.joint_names)
    values = [0.1] * len(names)
    joints = serialize_message(
        JointState(name=names, position=values, velocity=values, effort=values)
    )
    messages = [
        StepMessage("/clock", Clock, serialize_message(Clock())),
        StepMessage("/reference", JointState, joints),
        StepMessage("/ground_truth/joint_states", JointState, joints),
    ]
    if core.measure().ground_reaction is not None:
        wrench = WrenchStamped()
        wrench.header.frame_id = "treadmill"
        taken = isinstance(build_law(controller_config), GroundReactionLaw)
        messages.append(
            StepMessage("/ground_reaction", WrenchStamped, serialize_message(wrench), taken)
        )
        messages.append(StepMessage("/capacitor", BatteryState, serialize_message(BatteryState())))
    return tuple(messages)


def rclpy_floor_us(
    round_trips: int = 2000,
    warmup: int = 200,
    loop: bool = False,
    also: tuple[StepMessage, ...] = (),
) -> float:
    """Median round trip, us, of rclpy's own lockstep: the floor of a graph step.

    Two nodes in one process on one EventsExecutor; one publishes a 4-joint JointState
    (pre-serialized bytes), the other answers each with one (raw subscriptions both ways): a
    state/command ping-pong with no model, no law and no conversion, on the graph's QoS.
    Turned one event per ``spin_once`` (the floor as the issue that set the targets measured
    it), or with ``loop`` in the executor's own loop (``spin_until_future_complete``), which
    is how the graph steps (``graph._Run.run_until``): the least rclpy itself can do.

    ``also``: the plant publishes these too before each state, each on a topic of its own
    (``contract_messages``: the floor of the graph's topic contract).
    """
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.serialization import serialize_message
    from rclpy.task import Future
    from sensor_msgs.msg import JointState

    from exo_core.ros.messages import LOCKSTEP_QOS

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        plant = rclpy.create_node("exo_bench_floor_plant", context=context)
        controller = rclpy.create_node("exo_bench_floor_controller", context=context)
        names = [f"j{i}" for i in range(4)]
        state = serialize_message(
            JointState(name=names, position=[0.1] * 4, velocity=[0.2] * 4, effort=[0.0] * 4)
        )
        command = serialize_message(JointState(name=names, effort=[1.0] * 4))
        state_pub = plant.create_publisher(JointState, FLOOR_TOPICS[0], LOCKSTEP_QOS)
        command_pub = controller.create_publisher(JointState, FLOOR_TOPICS[1], LOCKSTEP_QOS)
        extra = []  # (publisher, bytes) of ``also``
        matched = [state_pub, command_pub]  # publishers that must see their subscriber first
        for i, m in enumerate(also):
            topic = f"{FLOOR_TOPICS[0]}_also{i}"
            extra.append((plant.create_publisher(m.message_type, topic, LOCKSTEP_QOS), m.data))
            if m.taken:
                controller.create_subscription(
                    m.message_type, topic, _ignore, LOCKSTEP_QOS, raw=True
                )
                matched.append(extra[-1][0])
        times: list[float] = []
        sent = [0.0]
        done = Future()

        def publish_step() -> None:
            sent[0] = time.perf_counter()
            for pub, message in extra:
                pub.publish(message)
            state_pub.publish(state)

        def on_state(data: bytes) -> None:
            command_pub.publish(command)

        def on_command(data: bytes) -> None:
            now = time.perf_counter()
            times.append(now - sent[0])
            if len(times) < warmup + round_trips:
                publish_step()
            else:
                done.set_result(True)

        controller.create_subscription(
            JointState, FLOOR_TOPICS[0], on_state, LOCKSTEP_QOS, raw=True
        )
        plant.create_subscription(JointState, FLOOR_TOPICS[1], on_command, LOCKSTEP_QOS, raw=True)
        executor = EventsExecutor(context=context)
        executor.add_node(plant)
        executor.add_node(controller)
        deadline = time.monotonic() + 30.0
        while not all(pub.get_subscription_count() for pub in matched):
            if time.monotonic() > deadline:
                raise RuntimeError("bench: the floor's two nodes did not match within 30 s")
            executor.spin_once(timeout_sec=0.01)
        publish_step()
        while len(times) < warmup + round_trips:
            if loop:
                executor.spin_until_future_complete(done, timeout_sec=1.0)
            else:
                executor.spin_once(timeout_sec=1.0)
        executor.shutdown()
        plant.destroy_node()
        controller.destroy_node()
    finally:
        context.try_shutdown()
    return statistics.median(times[warmup:]) * 1e6


def _ignore(data: bytes) -> None:
    """A floor subscription's callback: the message taken, nothing done with it."""


def run_bench(
    plant_config: PlantConfig,
    controller_config: ControllerConfig,
    repeats: int = 3,
    mujoco: bool = False,
) -> list[Figure]:
    """Measure and return the report (``Figure``: a stable key, a label, a value).

    ``mujoco``: walker9's segments in MuJoCo too, timed right after the compiled engine
    (``exo_bringup.bench_mujoco``; mujoco is not a dependency).
    """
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
    mujoco_figures: list[Figure] = []
    if mujoco:
        mujoco_figures = _mujoco_figures(
            max(sim_s, 5.0), repeats, sim_s / min(compiled_one) if compiled_one else None
        )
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
    floors, loop_floors, contract_floors = [], [], []
    contract = contract_messages(plant_config, controller_config)
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats):
            # The floors between the graph's runs, not after them: a multiple of the floor
            # compares figures of the same minutes (these machines' speed drifts 2x in one).
            floors.append(rclpy_floor_us())
            loop_floors.append(rclpy_floor_us(loop=True))
            contract_floors.append(rclpy_floor_us(loop=True, also=contract))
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
    design_text = None
    if periodic:
        from exo_controllers.builtin import periodic_design

        d = periodic_design(controller_config)
        design_text = (
            f"{len(d.node_times_s)} nodes, {d.sweeps} Riccati sweeps, change {d.change:.1e}, "
            f"residual {d.residual:.1e}, monodromy spectral radius {d.spectral_radius:.3f}, "
            f"worst cond(I - h A) {d.max_condition:.2e} at node {d.max_condition_node}"
        )
    floor, floor_loop, floor_contract = min(floors), min(loop_floors), min(contract_floors)
    graph_us = per_step_graph * 1e6
    recorded_us = gr / steps * 1e6
    figures = [
        Figure(
            "scenario",
            "scenario",
            f"{plant_config.model}/{controller_config.controller}, "
            f"{1.0 / plant_config.control_period_s:.0f} Hz control, {sim_s:.3f} s simulated, "
            f"{int(steps)} steps",
        ),
        Figure("model", "model", plant_config.model),
        Figure("controller", "controller", controller_config.controller),
        Figure("control_rate_hz", "control rate (Hz)", round(1.0 / plant_config.control_period_s)),
        Figure("simulated_s", "simulated (s)", round(sim_s, 6)),
        Figure("steps", "steps", int(steps)),
        Figure(
            "integrator",
            "integrator",
            f"{_INTEGRATOR_NAMES[core.integrator]}, {core.substeps} substep(s) per control period",
        ),
    ]
    if design_text is not None:
        figures.append(Figure("periodic_lqr_design", "periodic LQR design", design_text))
    figures += [
        Figure(
            "headless_rtf",
            "headless real-time factor (incl. setup)",
            _sig(sim_s / min(headless)),
        ),
        Figure(
            "headless_loop_rtf",
            "headless real-time factor (loop only)",
            round(plant_config.control_period_s / (dyn + law), 1),
        ),
        Figure(
            "headless_compiled_rtf",
            "headless compiled (the tuners' kernels), one scenario",
            _sig(sim_s / min(compiled_one)) if compiled_one else None,
        ),
        Figure("batch_size", "batched scenarios", batch_size),
        Figure(
            "headless_batched_rtf",
            f"headless batched, {batch_size} scenarios: aggregate real-time factor (loop)",
            _sig(batch_size * sim_s / min(batch_loop)) if batch_loop else None,
        ),
        Figure(
            "design_ms",
            "controller design (gains + tables) per scenario (ms)",
            round(design_s * 1e3, 1),
        ),
        # Three significant digits: a slow machine's 0.03x is not 0.
        Figure("graph_rtf", "graph real-time factor, no recorder", _sig(sim_s / g)),
        Figure("graph_recorded_rtf", "graph real-time factor, with recorder", _sig(sim_s / gr)),
        Figure(
            "recorder_overhead_pct",
            "recorder overhead (% of graph wall time)",
            round(100.0 * (gr - g) / g, 1),
        ),
        Figure(
            "graph_recorder_process_rtf",
            "graph real-time factor, recorder in its own process",
            _sig(sim_s / go),
        ),
        Figure(
            "recorder_process_overhead_pct",
            "recorder overhead, own process (% of graph wall time)",
            round(100.0 * (go - g) / g, 1),
        ),
        Figure("dynamics_step_us", "per step: dynamics (us)", round(dyn * 1e6, 1)),
        Figure("law_step_us", "per step: control law (us)", round(law * 1e6, 1)),
        Figure(
            "messaging_step_us",
            "per step: messaging and executor (us)",
            round((per_step_graph - dyn - law) * 1e6, 1),
        ),
        Figure("graph_step_us", "per step: graph total (us)", round(graph_us, 1)),
        Figure(
            "floor_round_trip_us",
            "rclpy floor: raw 4-joint JointState round trip, one executor (us, median)",
            round(floor, 1),
        ),
        Figure(
            "floor_loop_round_trip_us",
            "rclpy floor in the executor's own loop, as the graph steps (us, median)",
            round(floor_loop, 1),
        ),
        Figure(
            "graph_step_floor_multiple",
            "graph step as a multiple of the rclpy floor",
            round(graph_us / floor, 2),
        ),
        Figure(
            "graph_step_loop_floor_multiple",
            "graph step as a multiple of the loop floor",
            round(graph_us / floor_loop, 2),
        ),
        Figure(
            "contract_floor_round_trip_us",
            f"loop floor with the step's {len(contract)} other messages of the topic contract, "
            "no model, no law (us, median)",
            round(floor_contract, 1),
        ),
        Figure(
            "graph_step_contract_floor_multiple",
            "graph step as a multiple of the contract's floor",
            round(graph_us / floor_contract, 2),
        ),
        Figure(
            "graph_recorded_step_us", "per step: graph with recorder (us)", round(recorded_us, 1)
        ),
        Figure(
            "graph_recorded_step_floor_multiple",
            "graph step with recorder as a multiple of the rclpy floor",
            round(recorded_us / floor, 2),
        ),
        Figure(
            "graph_recorded_step_loop_floor_multiple",
            "graph step with recorder as a multiple of the loop floor",
            round(recorded_us / floor_loop, 2),
        ),
        *mujoco_figures,
        Figure("repeats", "repeats", repeats),
        Figure("numpy_version", "numpy", np.__version__),
        # What decides the last bits on this machine (exo_core.numerics): NumPy's kernels left
        # out, and the CPU numba compiles for.
        Figure(
            "numpy_disabled_cpu_features",
            "numpy: CPU features left out (NPY_DISABLE_CPU_FEATURES)",
            os.environ.get(NUMPY_VARIABLE, ""),
        ),
        Figure("cpu", "CPU (numba's target)", _host_cpu()),
    ]
    return figures


def _host_cpu() -> str:
    """The CPU name LLVM gives this machine, which numba compiles for (``znver5``, ...)."""
    import llvmlite.binding

    return str(llvmlite.binding.get_host_cpu_name())


def _mujoco_figures(seconds: float, repeats: int, compiled_rtf: float | None) -> list[Figure]:
    """MuJoCo's two real-time factors and the compiled engine's as a multiple of each."""
    from exo_bringup.bench_mujoco import time_mujoco

    m = time_mujoco(seconds, repeats)
    loop, rollout = m["mujoco_loop_rtf"], m["mujoco_rollout_rtf"]
    return [
        Figure(
            "mujoco_loop_rtf",
            "MuJoCo, walker9's segments, 1 ms implicitfast, Python loop with a PD law",
            _sig(loop),
        ),
        Figure(
            "mujoco_rollout_rtf",
            "MuJoCo, the same, mujoco.rollout of the loop's controls (C loop, no feedback)",
            _sig(rollout),
        ),
        Figure("mujoco_contacts", "MuJoCo contacts at the end (standing)", m["mujoco_contacts"]),
        Figure(
            "compiled_over_mujoco_loop",
            "headless compiled / MuJoCo loop",
            _sig(compiled_rtf / loop) if compiled_rtf else None,
        ),
        Figure(
            "compiled_over_mujoco_rollout",
            "headless compiled / MuJoCo rollout",
            _sig(compiled_rtf / rollout) if compiled_rtf else None,
        ),
    ]


def _sig(value: float, digits: int = 3) -> float:
    """``value`` to ``digits`` significant digits."""
    return float(f"{value:.{digits}g}")
