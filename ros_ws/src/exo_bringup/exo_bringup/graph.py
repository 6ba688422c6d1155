"""The in-process graph: plant, controller and recorder nodes on one EventsExecutor.

Each run gets its own rclpy ``Context`` (so runs never share state) in the process's
``ROS_DOMAIN_ID`` with discovery kept on this machine by the caller's environment. The plant is
started only once every topic is matched (the recorder must not miss step 0), and the run ends
once the recorder has received every message the nodes published.

A controller of the user's own, any rclpy node made in the run's context, can take the place of
the scenario's (``run_scenario``'s ``controller``; ``exo_bringup.testing`` wraps it for tests).

A run ends early, with its bag finished, when the recording stops (``RecordingError``: the
writer died) or, under a ``SignalStop``, on SIGINT or SIGTERM (``RunInterrupted``).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from types import FrameType, TracebackType
from typing import Self

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import Executor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.task import Future

from exo_bag.nodes.recorder_node import DEFAULT_TOPICS, STATUS_TOPIC, RecorderNode
from exo_bringup.composition import NodeSpec, compose
from exo_bringup.scenario import PERTURBATION, PLANT, RECORDER, Scenario, flat_parameters
from exo_controllers.config import ControllerConfig, ControllerNodeOptions
from exo_controllers.nodes.controller_node import ControllerNode
from exo_core.config import TAPS_SUFFIX
from exo_core.errors import BagError, GraphError
from exo_core.provenance import run_metadata
from exo_core.ros.entry import keep_dds_local
from exo_core.ros.signal_wake import main_thread_wake
from exo_plant.config import PlantConfig, PlantNodeOptions
from exo_plant.connection import matched_counts
from exo_plant.nodes.perturbation_node import PerturbationNode
from exo_plant.nodes.plant_node import PlantNode
from exo_plant.perturbation import PerturbationConfig, PerturbationNodeOptions

MATCH_TIMEOUT_S = 30.0
DRAIN_TIMEOUT_S = 30.0
CRASH_DRAIN_S = 0.2
STEP_SLICE_S = 0.05
"""Wall s the stepping runs in the executor's own loop between two looks at signals and the
recorder (``_Run.run_until``): how late at most a SIGINT stops a run."""


@dataclass(frozen=True)
class GraphResult:
    """What a graph run did; ``verdict``: why it failed (``PlantCore.verdict``), else None."""

    bag_path: Path | None
    steps: int
    faults: Mapping[str, int]
    wall_s: float
    verdict: str | None = None


class RunInterrupted(Exception):  # noqa: N818 - what happened, as KeyboardInterrupt says it
    """SIGINT or SIGTERM ended a graph run (under a ``SignalStop``); its bag was finished first.

    Attributes:
        signum: The signal.
        step: The control steps the plant had completed (every one of them is in the bag).
        n_steps: The steps of the whole run (0: stopped before the plant was built).
        bag_path: The bag, finished (None: not recording, or stopped before it was made).
        complete: Whether the bag holds every message the nodes had published (False: the
            recorder did not take them all in time, or a second signal cut the wait short).
        states: The states the plant had published: ``step + 1`` once it stepped (states 0 to
            ``step``: the one it stopped at is published too).
        answers: The controller's answers published (``step``, or ``step + 1`` when the state
            it stopped at was answered).
    """

    def __init__(
        self,
        signum: int,
        step: int,
        n_steps: int,
        bag_path: Path | None,
        complete: bool,
        states: int = 0,
        answers: int = 0,
    ) -> None:
        super().__init__(signum, step, n_steps, bag_path, complete, states, answers)
        self.signum, self.step, self.n_steps = signum, step, n_steps
        self.bag_path, self.complete = bag_path, complete
        self.states, self.answers = states, answers

    @property
    def status(self) -> int:
        """The exit status of a process ended by this signal: 128 + its number (130, 143)."""
        return 128 + self.signum

    def __str__(self) -> str:
        name = signal.Signals(self.signum).name
        where = f"at step {self.step} of {self.n_steps}" if self.n_steps else "while starting"
        text = f"interrupted ({name}) {where}"
        if self.bag_path is not None:
            text += (
                f"; bag {self.bag_path} kept, {self.step} steps ({self.states} states, "
                f"{self.answers} answers)"
            )
            if not self.complete:
                text += " (the last messages published may be missing)"
        return text


class RecordingError(BagError):
    """The recording stopped mid-run (the bag's writer died or could not write): the run ends."""


_Handler = Callable[[int, FrameType | None], object] | int | signal.Handlers | None
"""What ``signal.signal`` takes and gives back."""


class _Stopped(BaseException):
    """A signal noted by a ``SignalStop``, on its way out of the run (never seen outside)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


class SignalStop:
    """SIGINT and SIGTERM end a graph run between two executor turns, never inside a callback.

    Python runs a signal handler in the main thread between two bytecodes: by default SIGINT
    raises ``KeyboardInterrupt`` inside whatever callback a node is running (a traceback from
    the middle of a controller), and SIGTERM kills the process. Entered as a context manager
    (in the main thread) and given to ``run_scenario``, this object's handlers only note the
    signal; the run looks at it between executor turns (while stepping, at the end of each
    ``STEP_SLICE_S``) and stops there: it freezes the graph,
    lets the recorder take every message published so far, finishes the bag and raises
    ``RunInterrupted``. While the nodes are being built (a law's design may take seconds) no
    callback runs, and the first signal stops the construction at once, one taken by rmw's
    threads too (``exo_core.ros.signal_wake.main_thread_wake`` is entered meanwhile). A second
    signal cuts the wait for the recorder short. Leaving the ``with`` block restores the
    previous handlers. A signal the process was started ignoring (SIGINT in a shell's
    background job) stays ignored, as Python itself leaves it.
    """

    def __init__(self) -> None:
        self.signals: list[int] = []
        self._armed = False
        self._previous: dict[int, _Handler] = {}

    def __enter__(self) -> Self:
        for sig in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(sig) is not signal.SIG_IGN:
                self._previous[sig] = signal.signal(sig, self._on_signal)
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        del frame
        self.signals.append(signum)
        if self._armed and len(self.signals) == 1:
            self._armed = False
            raise _Stopped(signum)

    @contextmanager
    def armed(self) -> Iterator[None]:
        """A stretch of the run's own code, outside any callback: a signal stops it at once."""
        self.check()
        self._armed = True
        try:
            yield
        finally:
            self._armed = False

    def check(self) -> None:
        """Stop here if a signal came (raises the private ``_Stopped``)."""
        if self.signals:
            raise _Stopped(self.signals[0])


def as_parameters(values: Mapping[str, object]) -> list[Parameter]:
    """ROS parameters of a mapping of flat values (``flat_parameters``, ``compose``)."""
    return [Parameter(key, value=value) for key, value in values.items()]


# What the in-process graph changes of a plant started alone: it starts the plant itself, once
# every topic is matched, and it does not shut the context down at the end.
IN_PROCESS_PLANT = {"autostart": False, "exit_when_done": False}


def make_plant_node(context: rclpy.Context, config: PlantConfig, **extra: object) -> PlantNode:
    """A plant node of ``config`` that waits for ``start()`` (the graph's way).

    Not on sim time: the plant is the clock (``composition.compose``).
    """
    values = {**flat_parameters(config), **IN_PROCESS_PLANT, **extra}
    return PlantNode(context=context, parameter_overrides=as_parameters(values))


def make_controller_node(
    context: rclpy.Context, config: ControllerConfig, **extra: object
) -> ControllerNode:
    """The controller node of ``config`` (``extra``: its node options).

    Not on sim time: it reads no clock (``composition.compose``).
    """
    values = {**flat_parameters(config), **extra}
    del values["controller"]
    return ControllerNode(
        config.controller, context=context, parameter_overrides=as_parameters(values)
    )


WATCHER = "recorder_watcher"
"""The node that follows a recorder process's status (``_RecorderProcess``)."""
OWN_NODES = frozenset({PLANT, PERTURBATION, RECORDER, RECORDER + TAPS_SUFFIX, WATCHER})
"""The graph's own node names (the recorder's helper nodes too), which a controller of the
user's cannot take."""

ControllerFactory = Callable[[rclpy.Context], Node]
"""Makes a controller node in the context given (``rclpy.node.Node(name, context=context)``)."""


def _node_of(spec: NodeSpec, context: rclpy.Context) -> Node:
    """The in-process node of ``spec`` (the recorder is made apart: it may be a process)."""
    if spec.executable == "plant":
        values = {**spec.parameters, **IN_PROCESS_PLANT}
        return PlantNode(context=context, parameter_overrides=as_parameters(values))
    if spec.executable == "perturbation":
        return PerturbationNode(context=context, parameter_overrides=as_parameters(spec.parameters))
    return ControllerNode(
        spec.name, context=context, parameter_overrides=as_parameters(spec.parameters)
    )


def _drain(executor: Executor, duration_s: float) -> None:
    """Spin for ``duration_s``, ignoring further errors (best effort after a crash)."""
    end = time.monotonic() + duration_s
    while time.monotonic() < end:
        try:
            executor.spin_once(timeout_sec=0.01)
        except Exception:
            continue


class _RecorderProcess:
    """The recorder as a process of its own (as ``ros2 run exo_bag recorder`` would be).

    It is followed through its ``/recorder/status`` reports, taken by a node of its own
    (``watcher``): the counts of every topic it has written, and the publishers it matched.
    ``close`` asks it to finish the bag (SIGINT) and waits for it.
    """

    def __init__(self, context: rclpy.Context, parameters: Mapping[str, object], tmp: Path) -> None:
        params = tmp / "recorder.yaml"
        values = {**parameters, "status_period_s": 0.02}
        params.write_text(yaml.safe_dump({"recorder": {"ros__parameters": values}}))
        self.counts: dict[str, int] = {}
        self.matched: dict[str, int] = {}
        self.watcher = Node(WATCHER, context=context, start_parameter_services=False)
        self.watcher.create_subscription(DiagnosticArray, STATUS_TOPIC, self._on_status, 10)
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "exo_bag.nodes.recorder_node",
                "--ros-args",
                "--params-file",
                str(params),
                "--disable-rosout-logs",
            ],
            env=os.environ.copy(),
        )

    def _on_status(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == "recorder/status":
                values = {kv.key: int(kv.value) for kv in status.values}
                # Topics are the keys that are names (the others: "publishers /t", "matched /t").
                self.counts = {k: v for k, v in values.items() if k.startswith("/")}
                self.matched = matched_counts([(kv.key, kv.value) for kv in status.values])

    def connected(self, topics: list[str]) -> bool:
        """Whether the recorder has matched a publisher on each of ``topics``."""
        return all(self.matched.get(t, 0) >= 1 for t in topics)

    def received(self, topic: str) -> int:
        """Messages on ``topic`` the recorder last reported as written."""
        return self.counts.get(topic, 0)

    @property
    def failure(self) -> BagError | None:
        """Why the recorder stopped before it was asked to (None while it runs)."""
        code = self.proc.poll()
        if code is None:
            return None
        return BagError(f"the recorder process exited with status {code}")

    def close(self) -> None:
        """Finish the bag; raise if the recorder failed."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            code = self.proc.wait(timeout=DRAIN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            code = self.proc.wait()
        if code != 0:
            raise GraphError(f"graph: the recorder process exited with status {code}")


def run_graph(
    plant_config: PlantConfig,
    controller_config: ControllerConfig,
    bag_path: Path | None = None,
    real_time_factor: float = 0.0,
    command_timeout_s: float = 2.0,
    perturbation: PerturbationConfig | None = None,
    recorder_process: bool = False,
) -> GraphResult:
    """``run_scenario`` of the scenario these configurations make."""
    scenario = Scenario(
        plant_config,
        controller_config,
        perturbation or PerturbationConfig(),
        PlantNodeOptions(command_timeout_s=command_timeout_s, real_time_factor=real_time_factor),
        ControllerNodeOptions(duration_s=plant_config.duration_s),
        PerturbationNodeOptions(duration_s=plant_config.duration_s),
    )
    return run_scenario(scenario, bag_path, recorder_process)


class _Run:
    """One run's executor and nodes, turned an event at a time, with the checks between turns.

    After each turn: a signal noted by the ``SignalStop`` stops the run (``_Stopped``), and so
    does a recorder that stopped recording (``RecordingError``).
    """

    def __init__(self, stop: SignalStop) -> None:
        self.stop = stop
        self.executor: Executor | None = None
        self.plant: PlantNode | None = None
        self.controller: Node | None = None
        self.perturber: PerturbationNode | None = None
        self.recorder: RecorderNode | _RecorderProcess | None = None

    def where(self) -> str:
        """``step k of n`` of the plant."""
        core = None if self.plant is None else self.plant.core
        return (
            "before the first step" if core is None else f"step {core.step_index} of {core.n_steps}"
        )

    def turn(self, timeout_s: float) -> None:
        """One turn of the executor, then the checks."""
        assert self.executor is not None
        self.executor.spin_once(timeout_sec=timeout_s)
        self._checks()

    def run_until(self, future: Future, slice_s: float) -> None:
        """Turn until ``future`` is done or ``slice_s`` has passed, then the checks.

        The executor's own loop (``spin_until_future_complete``) takes the events one after
        the other without coming back to Python between them: the lockstep's round trip costs
        a third less than a ``spin_once`` each (rclpy's floor, 20 us against 30, measured
        2026-12-23), so the stepping runs in slices and a failed recording is seen at the end
        of the slice it came in. A signal is seen sooner: the plant asks before each step
        (``PlantNode.hold_requested``) and, held, completes ``future``.
        """
        assert self.executor is not None
        self.executor.spin_until_future_complete(future, timeout_sec=slice_s)
        self._checks()

    def _checks(self) -> None:
        self.stop.check()
        failure = None if self.recorder is None else self.recorder.failure
        if failure is not None:
            raise RecordingError(f"recording stopped at {self.where()}: {failure}")

    def wait(
        self, condition: Callable[[], bool], timeout_s: float, what: str | Callable[[], str]
    ) -> None:
        """Turn until ``condition()``; ``GraphError`` naming ``what`` after ``timeout_s``.

        ``what`` may be a function, asked at the timeout (to say what is missing then).
        """
        deadline = time.monotonic() + timeout_s
        while not condition():
            if time.monotonic() > deadline:
                said = what() if callable(what) else what
                raise GraphError(f"graph: {said} within {timeout_s} s")
            self.turn(0.01)

    def published(self) -> dict[str, int]:
        """The messages the nodes have published so far, per recorded topic."""
        plant, controller = self.plant, self.controller
        assert plant is not None and controller is not None
        want = {
            "/clock": plant.published,
            "/joint_states": plant.published,
            "/ground_truth/joint_states": plant.published,
            "/joint_commands": self.commands_published(),
            "/reference": plant.published,
            "/diagnostics": plant.diagnostics_published,
        }
        if self.perturber is not None:
            want["/hip_force"] = self.perturber.published
        if plant._grf_pub is not None:
            want["/ground_reaction"] = want["/capacitor"] = plant.published
        want["/skeleton"] = plant.skeletons_published
        return want

    def commands_published(self) -> int:
        """The controller's answers so far: its own count, or the plant's of what arrived.

        A controller of the user's own keeps no count; the plant counts every message on
        ``/joint_commands``. Once the answer to the final state has arrived that is all of
        them (a reliable writer's messages arrive in order), which ``answered_all`` waits for.
        """
        plant, controller = self.plant, self.controller
        assert plant is not None
        if isinstance(controller, ControllerNode):
            return controller.answered
        return plant.commands_received

    def answered_all(self) -> bool:
        """Whether the controller has answered (or, this project's, refused) the final state."""
        plant, controller = self.plant, self.controller
        assert plant is not None
        if isinstance(controller, ControllerNode):
            return controller.answered + controller.refused.total() >= plant.published
        return plant.final_answered

    def recorded_all(self) -> bool:
        """Whether the recorder has taken every message published so far."""
        recorder = self.recorder
        assert recorder is not None
        return all(recorder.received(t) >= n for t, n in self.published().items())

    def settle(self) -> bool:
        """After a stop: freeze the graph and let the recorder take what was published.

        The plant, controller and perturbation leave the executor, so nothing more is
        published; the recorder keeps turning until it has every message (then the bag holds
        the run up to the step it stopped at), ``DRAIN_TIMEOUT_S`` passes, or a second signal
        comes. Returns whether it got everything.
        """
        executor, recorder = self.executor, self.recorder
        if executor is None or recorder is None or self.plant is None or self.controller is None:
            return True  # stopped while starting: nothing was published
        for node in (self.plant, self.controller, self.perturber):
            if node is not None:
                executor.remove_node(node)
        deadline = time.monotonic() + DRAIN_TIMEOUT_S
        while not self.recorded_all():
            if time.monotonic() > deadline or len(self.stop.signals) > 1:
                return False
            if recorder.failure is not None:
                return False
            executor.spin_once(timeout_sec=0.01)
        return True


def _own_controller(factory: ControllerFactory, context: rclpy.Context) -> Node:
    """The user's controller node, made by ``factory`` in ``context``, on sim time."""
    node = factory(context)
    if not isinstance(node, Node) or node.context is not context:
        raise GraphError(
            "graph: the controller factory must return an rclpy Node made with the context it "
            "is given (Node(name, context=context))"
        )
    if node.get_name() in OWN_NODES:
        raise GraphError(
            f"graph: the controller node is named {node.get_name()!r}, a node of the graph's own"
        )
    node.set_parameters([Parameter("use_sim_time", value=True)])
    return node


def _readdressed(spec: NodeSpec, scenario_controller: str, own: str) -> NodeSpec:
    """The plant's ``spec`` addressing the user's controller ``own`` instead of the scenario's."""
    if spec.executable != "plant":
        return spec
    waits = spec.parameters.get("wait_for_nodes", [])
    assert isinstance(waits, list)
    return replace(
        spec,
        parameters={
            **spec.parameters,
            "controller": own,
            "wait_for_nodes": [own if n == scenario_controller else n for n in waits],
        },
    )


def _shortfalls(expected: list[tuple[Publisher, int]]) -> list[str]:
    """The publishers of ``expected`` that have not matched their subscriptions yet."""
    return [
        f"{p.topic_name}: {p.get_subscription_count()} of {n} subscriptions matched"
        for p, n in expected
        if p.get_subscription_count() < n
    ]


def _expected_matches(publishing: list[Node], recorded: list[str]) -> list[tuple[Publisher, int]]:
    """Each publisher of ``publishing`` with the subscriptions it must have matched first.

    Counted from the nodes themselves: every subscription of theirs on its topic (their sim-time
    clocks' on ``/clock`` too) and the recorder's, one on each of ``recorded``. Publishers no
    one here takes (``/parameter_events``) need none.
    """
    takers: Counter[str] = Counter(recorded)
    for node in publishing:
        takers.update(sub.topic_name for sub in node.subscriptions)
    return [
        (pub, takers[pub.topic_name])
        for node in publishing
        for pub in node.publishers
        if takers[pub.topic_name] > 0
    ]


def run_scenario(
    scenario: Scenario,
    bag_path: Path | None = None,
    recorder_process: bool = False,
    stop: SignalStop | None = None,
    controller: ControllerFactory | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> GraphResult:
    """Run one scenario as a ROS graph in this process; record it if ``bag_path`` is given.

    The nodes are those of ``compose(scenario)``, with its parameters. ``controller`` makes a
    node of the user's own in place of the scenario's controller: it is put on sim time, the
    plant addresses its states to the node's name, and the run waits for the answer to the
    final state at most ``command_timeout_s`` (an answer it never sends is not an error here;
    the plant counts each step it missed). ``progress(step, steps)`` is told the plant's
    position now and then (every ``STEP_SLICE_S``). With a perturbation,
    the forces of its first lead interval reach the plant before step 0, the rest go out ahead
    of time as ``/clock`` advances. With ``recorder_process`` the recorder runs as a process
    of its own (on another core) and the run ends once its status reports every message; the
    bag is the same.

    Raises:
        RunInterrupted: SIGINT or SIGTERM under ``stop`` (an entered ``SignalStop``); the bag
            holds every step the plant completed and is finished.
        RecordingError: The recording stopped (its writer died or failed); the run ends
            there, and the bag is what the writer left (finished when it was stopped by
            SIGTERM, without footer when it was killed).
    """
    keep_dds_local("exostack graph")
    run = _Run(stop if stop is not None else SignalStop())
    context = rclpy.Context()
    rclpy.init(context=context)
    nodes: list[Node] = []
    tmp = tempfile.TemporaryDirectory()
    plant_config, controller_config = scenario.plant, scenario.controller
    try:
        # Building: no callback runs yet, a signal stops it at once, one that rmw's threads
        # take too (main_thread_wake: else a long design ran on until stepping began).
        with main_thread_wake(), run.stop.armed():
            specs = compose(scenario, bag_path)
            own = None if controller is None else _own_controller(controller, context)
            addressed = None if own is None else own.get_name()
            if addressed is not None:
                specs = [_readdressed(s, controller_config.controller, addressed) for s in specs]
            skip = {"exo_bag", "exo_controllers"} if own is not None else {"exo_bag"}
            made = {s.name: _node_of(s, context) for s in specs if s.package not in skip}
            if own is not None:
                made[own.get_name()] = own
            nodes.extend(made.values())
            plant = made["plant"]
            ctrl = made[addressed or controller_config.controller]
            perturber = made.get("perturbation")
            assert isinstance(plant, PlantNode)
            assert perturber is None or isinstance(perturber, PerturbationNode)
            run.plant, run.controller, run.perturber = plant, ctrl, perturber
        # The recorder is made whole even when a signal comes (it is taken just after), so
        # that a bag, once created, is always finished and named by the run's last line.
        if bag_path is not None:
            bag_path.parent.mkdir(parents=True, exist_ok=True)
            meta = run_metadata(plant_config, controller_config)
            if addressed is not None:  # the scenario's controller did not run: say whose did
                meta["controller"] = addressed
                described = json.loads(meta["scenario"])
                described["controller"] = {"controller": addressed, "outside": True}
                meta["scenario"] = json.dumps(described, sort_keys=True)
            values = {**specs[-1].parameters, "metadata_json": json.dumps(meta)}
            if recorder_process:
                run.recorder = _RecorderProcess(context, values, Path(tmp.name))
                nodes.append(run.recorder.watcher)
            else:
                run.recorder = RecorderNode(
                    context=context, parameter_overrides=as_parameters(values)
                )
                nodes.append(run.recorder)
        executor = run.executor = EventsExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        run.stop.check()
        recorder = run.recorder
        recorded: list[str] = []
        if recorder is not None:
            topics = specs[-1].parameters.get("topics")
            recorded = [str(t) for t in topics] if isinstance(topics, list | tuple) else []
            recorded = recorded or list(DEFAULT_TOPICS)
        expected = _expected_matches([plant, ctrl, *([perturber] if perturber else [])], recorded)
        # Both checks: the plant's own, as it makes it started alone (exo_plant.connection),
        # and this one, which sees the matches of every node's publishers here.
        run.wait(
            lambda: not _shortfalls(expected) and not plant.unconnected(),
            MATCH_TIMEOUT_S,
            lambda: (
                "nodes not connected: " + "; ".join(plant.unconnected() + _shortfalls(expected))
            ),
        )
        if isinstance(recorder, _RecorderProcess):
            # Discovery is asymmetric: the recorder must also have matched every publisher.
            topics = sorted({p.topic_name for p, _ in expected})
            rp = recorder
            run.wait(
                lambda: rp.connected(topics),
                MATCH_TIMEOUT_S,
                "the recorder process did not discover every publisher",
            )
        if perturber is not None:
            perturber.start()
            p = perturber
            run.wait(
                lambda: plant.core.hip_forces_scheduled >= p.published,
                MATCH_TIMEOUT_S,
                "the first hip forces did not reach the plant",
            )
        run.stop.check()
        wall0 = time.monotonic()
        finished = Future()
        plant.on_finished = lambda: finished.set_result(True)
        # A signal noted inside a callback stops the stepping before the next step, so that
        # the executor's loop does not run on to the end of its slice (_Run.run_until).
        plant.hold_requested = lambda: bool(run.stop.signals)
        plant.on_held = lambda: finished.set_result(False)
        plant.start()
        while not finished.done():
            run.run_until(finished, STEP_SLICE_S)
            if progress is not None:
                progress(plant.core.step_index, plant.core.n_steps)
        if progress is not None:
            progress(plant.core.step_index, plant.core.n_steps)
        wall = time.monotonic() - wall0
        # The controller answers the final state too (the plant ignores it); wait for it so that
        # every bag of the scenario holds the same messages. A state it refused has no answer.
        if isinstance(ctrl, ControllerNode):
            run.wait(run.answered_all, DRAIN_TIMEOUT_S, "controller did not answer the final state")
        else:  # a controller of the user's own may not answer it: wait as a step would
            with contextlib.suppress(GraphError):
                run.wait(run.answered_all, scenario.plant_options.command_timeout_s, "")
        if recorder is not None:
            run.wait(
                run.recorded_all,
                DRAIN_TIMEOUT_S,
                f"recorder did not receive every message ({run.published()})",
            )
        return GraphResult(bag_path, plant.core.step_index, dict(plant.faults), wall, plant.verdict)
    except _Stopped as stopped:
        complete = run.settle()
        core = None if run.plant is None else run.plant.core
        stepped = run.plant if run.controller is not None else None  # None: nothing published
        raise RunInterrupted(
            stopped.signum,
            0 if core is None else core.step_index,
            0 if core is None else core.n_steps,
            None if run.recorder is None else bag_path,
            complete,
            0 if stepped is None else stepped.published,
            0 if stepped is None else run.commands_published(),
        ) from None
    except RecordingError:
        raise  # nothing more reaches the bag
    except BaseException:
        # A node raised: give the recorder what is already in flight, then finish the bag.
        if run.executor is not None and run.recorder is not None:
            _drain(run.executor, CRASH_DRAIN_S)
        raise
    finally:
        tmp.cleanup()
        if run.recorder is not None:
            run.recorder.close()
        if run.executor is not None:
            run.executor.shutdown()
        for node in nodes:
            node.destroy_node()
        context.try_shutdown()
