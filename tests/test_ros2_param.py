"""``ros2 param`` against the nodes, through rclpy's parameter services.

Each node runs in-process on its own context and executor; the client is a node on a context
of its own, as ``ros2 param`` is a process of its own, and calls ListParameters, GetParameters,
DescribeParameters and SetParameters as ros2param does. ``dump`` is what ``ros2 param dump``
writes: the value of every listed parameter, as a ROS 2 params YAML keyed by the node's name.

The nodes called through services live in a namespace of their own: a node that another test
failed to build keeps its parameter services until it is garbage-collected, and a request that
only such a server has matched would never be answered.
"""

from __future__ import annotations

import math
import uuid
from collections.abc import Callable, Iterator, Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import pytest
import rclpy
import yaml
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterDescriptor, ParameterType, SetParametersResult
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python

from exo_bag.nodes.recorder_node import RecorderNode
from exo_bag.nodes.replay_node import ReplayNode
from exo_bag.writer import BagWriter
from exo_controllers.config import ControllerConfig, ControllerNodeOptions, shared_keys
from exo_controllers.nodes.controller_node import ControllerNode
from exo_controllers.settings import LqrSettings
from exo_core.config import RANGE
from exo_core.errors import ParameterError
from exo_core.ros.params import declare_config, docstring_entries, refuse_dropped_overrides
from exo_plant.config import PlantConfig, PlantNodeOptions
from exo_plant.nodes.perturbation_node import PerturbationNode
from exo_plant.nodes.plant_node import LIVE_OPTIONS, PlantNode
from exo_plant.perturbation import PerturbationConfig, PerturbationNodeOptions
from exo_plant.plant_core import PlantCore

PLANT_DOCS = docstring_entries(PlantConfig.__doc__, "Attributes")
OPTION_DOCS = docstring_entries(PlantNodeOptions.__doc__, "Attributes")
CONTROLLER_DOCS = docstring_entries(ControllerConfig.__doc__, "Attributes")
LQR_DOCS = docstring_entries(LqrSettings.__doc__, "Attributes")
READ_ONLY = "Trying to set a read-only parameter: {}."
RCLPY_OWN = {"use_sim_time", "start_type_description_service"}  # declared by rclpy itself


def _namespace() -> str:
    return f"/param_{uuid.uuid4().hex[:8]}"


class Remote:
    """``ros2 param`` for one node: service calls from a client on a context of its own."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self._server = SingleThreadedExecutor(context=node.context)
        self._server.add_node(node)
        self._context = rclpy.Context()
        rclpy.init(context=self._context)
        self._client_node = rclpy.create_node(f"ros2param_{node.get_name()}", context=self._context)
        self._client = SingleThreadedExecutor(context=self._context)
        self._client.add_node(self._client_node)
        self.name = node.get_fully_qualified_name()

    def close(self) -> None:
        self._client.shutdown()
        self._client_node.destroy_node()
        self._context.try_shutdown()
        self._server.shutdown()

    def _spin_until(self, condition: Callable[[], bool]) -> None:
        while not condition():
            self._server.spin_once(timeout_sec=0.01)
            self._client.spin_once(timeout_sec=0.01)

    def call(self, kind: Any, service: str, request: Any) -> Any:
        client = self._client_node.create_client(kind, f"{self.name}/{service}")
        try:
            self._spin_until(client.service_is_ready)
            future = client.call_async(request)
            self._spin_until(future.done)
            return future.result()
        finally:
            self._client_node.destroy_client(client)

    def list(self) -> list[str]:
        return list(
            self.call(ListParameters, "list_parameters", ListParameters.Request()).result.names
        )

    def get(self, *names: str) -> list[Any]:
        reply = self.call(GetParameters, "get_parameters", GetParameters.Request(names=list(names)))
        return list(reply.values)

    def describe(self, *names: str) -> list[ParameterDescriptor]:
        request = DescribeParameters.Request(names=list(names))
        return list(self.call(DescribeParameters, "describe_parameters", request).descriptors)

    def set(self, name: str, value: object) -> SetParametersResult:
        msg = ParameterMsg(name=name, value=Parameter(name, value=value).get_parameter_value())
        reply = self.call(SetParameters, "set_parameters", SetParameters.Request(parameters=[msg]))
        return reply.results[0]

    def dump(self) -> dict[str, dict[str, dict[str, object]]]:
        """What ``ros2 param dump`` writes: every parameter's value, under the node's name."""
        names = sorted(self.list())
        values = [parameter_value_to_python(v) for v in self.get(*names)]
        return {self.name: {"ros__parameters": dict(zip(names, values, strict=True))}}


@pytest.fixture
def context() -> Iterator[rclpy.Context]:
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        ctx.try_shutdown()


@pytest.fixture
def plant(context: rclpy.Context) -> Iterator[Remote]:
    overrides = [Parameter("duration_s", value=0.01), Parameter("autostart", value=False)]
    node = PlantNode(context=context, namespace=_namespace(), parameter_overrides=overrides)
    remote = Remote(node)
    try:
        yield remote
    finally:
        remote.close()
        node.destroy_node()


@pytest.fixture
def lqr(context: rclpy.Context) -> Iterator[Remote]:
    overrides = [Parameter("Q", value=[2.0] * 8)]
    node = ControllerNode(
        "lqr", context=context, namespace=_namespace(), parameter_overrides=overrides
    )
    remote = Remote(node)
    try:
        yield remote
    finally:
        remote.close()
        node.destroy_node()


def _in_context(args: list[str], make: Callable[[rclpy.Context], Node]) -> Node:
    """A node built on a fresh context initialised with ``args`` (what ``ros2 run`` passes)."""
    ctx = rclpy.Context()
    rclpy.init(args=args, context=ctx)
    try:
        return make(ctx)
    except BaseException:
        ctx.try_shutdown()
        raise


def _close(node: Node) -> None:
    context = node.context
    node.destroy_node()
    context.try_shutdown()


# -- describe, list, get ---------------------------------------------------------------------


def test_describe_gives_each_plant_parameter_its_own_descriptor(plant: Remote) -> None:
    names = ("model", "control_period_s", "substeps", "reference_amplitudes_deg", "gait")
    names += ("friction", "command_timeout_s", "real_time_factor", "controller")
    described = dict(zip(names, plant.describe(*names), strict=True))
    assert {n: d.name for n, d in described.items()} == {n: n for n in names}
    assert {n: d.type for n, d in described.items()} == {
        "model": ParameterType.PARAMETER_STRING,
        "control_period_s": ParameterType.PARAMETER_DOUBLE,
        "substeps": ParameterType.PARAMETER_INTEGER,
        "reference_amplitudes_deg": ParameterType.PARAMETER_DOUBLE_ARRAY,
        "gait": ParameterType.PARAMETER_STRING,
        "friction": ParameterType.PARAMETER_BOOL,
        "command_timeout_s": ParameterType.PARAMETER_DOUBLE,
        "real_time_factor": ParameterType.PARAMETER_DOUBLE,
        "controller": ParameterType.PARAMETER_STRING,
    }
    assert {n for n, d in described.items() if not d.read_only} == {
        "command_timeout_s",
        "real_time_factor",
        "controller",  # the switch (tests/test_switch.py)
    }
    assert described["control_period_s"].description == PLANT_DOCS["control_period_s"]
    assert described["control_period_s"].description.startswith("control period, s;")
    assert "the model's reference by name" in described["gait"].description
    assert described["command_timeout_s"].description == OPTION_DOCS["command_timeout_s"]
    period_range = described["control_period_s"].floating_point_range[0]
    assert (period_range.from_value, period_range.to_value) == (0.0, math.inf)
    assert described["substeps"].integer_range[0].from_value == 0
    assert not described["model"].dynamic_typing


def test_every_parameter_of_every_node_is_described(context: rclpy.Context, tmp_path: Path) -> None:
    bag = tmp_path / "one.mcap"
    with BagWriter(bag, {"test": "describe"}) as writer:
        writer.add_topic("/clock", "rosgraph_msgs/msg/Clock")
        writer.write("/clock", b"\x00\x01\x00\x00" + bytes(8), 0)
    nodes = [
        PlantNode(context=context),
        PerturbationNode(context=context),
        ControllerNode("pd", context=context),
        RecorderNode(
            context=context, parameter_overrides=[Parameter("bag_path", value=str(tmp_path / "r"))]
        ),
        ReplayNode(context=context, parameter_overrides=[Parameter("bag_path", value=str(bag))]),
    ]
    try:
        for node in nodes:
            names = [n for n in node.list_parameters([], 0).names if n not in RCLPY_OWN]
            for name, descriptor in zip(names, node.describe_parameters(names), strict=True):
                assert descriptor.name == name
                assert descriptor.description, f"{node.get_name()}: {name} has no description"
                assert not descriptor.dynamic_typing
                assert node.get_parameter(name).type_.value == descriptor.type
            live = {d.name for d in node.describe_parameters(names) if not d.read_only}
            assert live == (set(LIVE_OPTIONS) if node is nodes[0] else set())
    finally:
        for node in nodes:
            node.destroy_node()


def test_list_gives_every_field(plant: Remote, lqr: Remote) -> None:
    assert set(plant.list()) == {
        *(f.name for f in fields(PlantConfig)),
        *(f.name for f in fields(PlantNodeOptions)),
        *RCLPY_OWN,
    }
    # The shared fields and lqr's own settings: no other law's (issue 12: each law its type).
    assert set(lqr.list()) == {
        *shared_keys(),
        *(f.name for f in fields(LqrSettings)),
        *(f.name for f in fields(ControllerNodeOptions)),
        *RCLPY_OWN,
    }
    assert not {"kp", "ki", "impedance_preset", "qr_ratio"} & set(lqr.list())


def test_get_gives_array_values_empty_or_not(plant: Remote, lqr: Remote) -> None:
    (amplitudes,) = plant.get("reference_amplitudes_deg")
    assert amplitudes.type == ParameterType.PARAMETER_DOUBLE_ARRAY
    assert list(amplitudes.double_array_value) == []
    q, r, nodes = lqr.get("Q", "R", "nodes")
    assert q.type == r.type == ParameterType.PARAMETER_DOUBLE_ARRAY
    assert list(q.double_array_value) == [2.0] * 8
    assert list(r.double_array_value) == []
    assert (nodes.type, nodes.integer_value) == (ParameterType.PARAMETER_INTEGER, 50)


def test_describe_the_controller(lqr: Remote) -> None:
    q, nodes, mass = lqr.describe("Q", "nodes", "mass_scale")
    assert (q.name, q.type, q.read_only) == ("Q", ParameterType.PARAMETER_DOUBLE_ARRAY, True)
    assert q.description == LQR_DOCS["Q"]
    assert q.description.startswith("state weight on x - x0, 2n (diagonal) or (2n)^2 (full)")
    assert mass.description == CONTROLLER_DOCS["mass_scale"]
    assert (nodes.type, nodes.integer_range[0].from_value) == (
        ParameterType.PARAMETER_INTEGER,
        2,
    )
    assert mass.description.startswith("the copy's masses relative to the plant's")


# -- set ---------------------------------------------------------------------------------------


def test_set_of_a_read_only_parameter_is_refused_with_the_reason(
    plant: Remote, lqr: Remote
) -> None:
    result = plant.set("control_period_s", 0.002)
    assert not result.successful
    assert result.reason == READ_ONLY.format("control_period_s")
    assert plant.get("control_period_s")[0].double_value == 0.001
    assert plant.node.config.control_period_s == 0.001  # type: ignore[attr-defined]
    result = lqr.set("Q", [1.0] * 8)
    assert (result.successful, result.reason) == (False, READ_ONLY.format("Q"))
    assert list(lqr.get("Q")[0].double_array_value) == [2.0] * 8


def test_set_of_command_timeout_takes_effect_an_integer_too(plant: Remote) -> None:
    node: PlantNode = plant.node  # type: ignore[assignment]
    assert node.timeout_s == 2.0
    assert plant.set("command_timeout_s", 0.5).successful
    assert node.timeout_s == 0.5
    assert node._watchdog.timer_period_ns == 50_000_000  # checked at least 4 times per timeout
    result = plant.set("command_timeout_s", 3)  # ros2 param set /plant command_timeout_s 3
    assert (result.successful, result.reason) == (True, "")
    assert node.timeout_s == 3.0 and isinstance(node.timeout_s, float)
    (value,) = plant.get("command_timeout_s")
    assert (value.type, value.double_value) == (ParameterType.PARAMETER_DOUBLE, 3.0)
    assert plant.set("command_timeout_s", 0.01).successful
    assert node._watchdog.timer_period_ns == 2_500_000


def test_set_of_a_bad_command_timeout_is_refused_with_the_rule(plant: Remote) -> None:
    node: PlantNode = plant.node  # type: ignore[assignment]
    result = plant.set("command_timeout_s", 0.0)
    assert not result.successful
    assert result.reason == "invalid parameter 'command_timeout_s' = 0.0: must be > 0"
    result = plant.set("command_timeout_s", -1.0)
    assert not result.successful and "out of range" in result.reason
    result = plant.set("command_timeout_s", "soon")
    assert not result.successful
    assert result.reason == "Wrong parameter type, expected 'Type.DOUBLE' got 'Type.STRING'"
    assert node.timeout_s == 2.0
    assert plant.get("command_timeout_s")[0].double_value == 2.0


def test_set_of_the_real_time_factor_paces_the_run_from_now(plant: Remote) -> None:
    node: PlantNode = plant.node  # type: ignore[assignment]
    assert node.rtf == 0.0 and node._pacer.is_canceled()
    assert plant.set("real_time_factor", 2).successful
    assert node.rtf == 2.0 and not node._pacer.is_canceled()
    assert node._pacer.timer_period_ns == 500_000  # the 1 ms step at twice wall-clock speed
    result = plant.set("real_time_factor", math.nan)
    assert not result.successful and "real_time_factor" in result.reason
    assert plant.set("real_time_factor", 0.0).successful
    assert node.rtf == 0.0 and node._pacer.is_canceled()


def test_set_of_wait_for_subscribers_takes_effect(plant: Remote) -> None:
    node: PlantNode = plant.node  # type: ignore[assignment]
    assert plant.set("wait_for_subscribers", 3).successful
    assert node.wait_for == 3
    result = plant.set("wait_for_subscribers", -1)
    assert not result.successful and "out of range" in result.reason
    assert node.wait_for == 3


# -- overrides at start-up ---------------------------------------------------------------------


def test_an_integer_override_of_a_double_is_accepted(tmp_path: Path) -> None:
    params = tmp_path / "plant.yaml"
    params.write_text(
        "/plant:\n  ros__parameters:\n"
        "    command_timeout_s: 3\n    seed: 4.0\n    effort_limit_n_m: inf\n"
    )
    args = ["--ros-args", "--params-file", str(params), "-p", "duration_s:=1"]
    node = _in_context(args, lambda ctx: PlantNode(context=ctx))
    try:
        assert node.timeout_s == 3.0 and isinstance(node.timeout_s, float)  # type: ignore[attr-defined]
        assert node.config.duration_s == 1.0  # type: ignore[attr-defined]
        assert node.config.seed == 4  # type: ignore[attr-defined]  # an integral number
        assert node.config.effort_limit_n_m == math.inf  # type: ignore[attr-defined]  # YAML's inf
        for name in ("command_timeout_s", "duration_s"):
            assert node.get_parameter(name).type_ == Parameter.Type.DOUBLE
            assert node.describe_parameter(name).type == ParameterType.PARAMETER_DOUBLE
    finally:
        _close(node)


def test_integers_for_a_double_array_are_accepted(context: rclpy.Context) -> None:
    node = ControllerNode(
        "pd", context=context, parameter_overrides=[Parameter("kp", value=[1, 2, 3, 4])]
    )
    try:
        assert node.config.settings.kp == (1.0, 2.0, 3.0, 4.0)
        assert node.get_parameter("kp").type_ == Parameter.Type.DOUBLE_ARRAY
    finally:
        node.destroy_node()


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        (Parameter("command_timeout_s", value="soon"), "a number"),
        (Parameter("control_period_s", value="1ms"), "a number"),
        (Parameter("substeps", value=1.5), "an integer"),
        (Parameter("friction", value="yes"), "true or false"),
        (Parameter("reference_amplitudes_deg", value=["a"]), "a list of numbers"),
        (Parameter("model", value=7), "a string"),
    ],
)
def test_a_value_of_the_wrong_type_is_one_line_naming_key_and_type(
    context: rclpy.Context, override: Parameter, expected: str
) -> None:
    with pytest.raises(ParameterError) as info:
        PlantNode(context=context, parameter_overrides=[override])
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"invalid parameter '{override.name}' = {override.value!r}: ")
    assert message.endswith(f"must be {expected}")


def test_a_string_for_a_double_in_a_params_file(tmp_path: Path) -> None:
    params = tmp_path / "plant.yaml"
    params.write_text("plant:\n  ros__parameters:\n    command_timeout_s: soon\n")
    with pytest.raises(ParameterError, match=r"^invalid parameter 'command_timeout_s' = 'soon': "):
        _in_context(["--ros-args", "--params-file", str(params)], lambda c: PlantNode(context=c))


@pytest.mark.parametrize(
    ("section", "given", "override", "expected"),
    [
        ("/**", "duration_s: 2.0", "duration_s:=soon", "'duration_s' = 'soon': must be a number"),
        (
            "plant",
            "command_timeout_s: 3.0",
            "plant:command_timeout_s:=[1.0]",
            "'command_timeout_s' = [1.0]: must be a number",
        ),
        ("/**", "duration_s: 2", "duration_s:=2.5", "'duration_s' = 2.5: not applied: rcl kept"),
    ],
)
def test_a_minus_p_that_rcl_drops_after_a_params_file_is_refused(
    tmp_path: Path, section: str, given: str, override: str, expected: str
) -> None:
    """rcl keeps a params file's value when a later ``-p`` has another YAML type, without a
    word (a double after an integer too); the node refuses that ``-p``, naming it."""
    params = tmp_path / "scenario.yaml"
    params.write_text(f"{section}:\n  ros__parameters:\n    {given}\n")
    args = ["--ros-args", "--params-file", str(params), "-p", override]
    node = _in_context(args, lambda ctx: PlantNode(context=ctx))
    try:
        name, _, file_value = given.partition(": ")
        assert node.get_parameter(name).value == float(file_value)  # what rcl applied
        with pytest.raises(ParameterError) as info:
            refuse_dropped_overrides(node, args)
        assert str(info.value).startswith(f"invalid parameter {expected}")
        # A file after the -p sets it again: nothing dropped.
        refuse_dropped_overrides(node, [*args, "--params-file", str(params)])
    finally:
        _close(node)


def test_a_minus_p_applied_over_a_params_file_is_not_refused(tmp_path: Path) -> None:
    params = tmp_path / "scenario.yaml"
    params.write_text("/**:\n  ros__parameters:\n    duration_s: 2.0\n    seed: 3\n")
    args = ["--ros-args", "--params-file", str(params), "-p", "duration_s:=1", "-p", "seed:=4"]
    node = _in_context(args, lambda ctx: PlantNode(context=ctx))
    try:
        assert node.config.duration_s == 1.0 and node.config.seed == 4  # type: ignore[attr-defined]
        refuse_dropped_overrides(node, args)
    finally:
        _close(node)


def test_an_override_out_of_range_names_the_range(context: rclpy.Context) -> None:
    with pytest.raises(ParameterError, match=r"'wait_for_subscribers' = -2: must be >= 0$"):
        PlantNode(
            context=context, parameter_overrides=[Parameter("wait_for_subscribers", value=-2)]
        )


def test_the_ranges_agree_with_the_rules() -> None:
    """Just below each field's range, the rules refuse the value too (leg7 takes them all)."""
    checks: list[tuple[type, Callable[[dict[str, object]], object]]] = [
        (PlantConfig, lambda kw: PlantCore(PlantConfig(model="leg7", **kw))),  # type: ignore[arg-type]
        (PerturbationConfig, lambda kw: PerturbationConfig(**kw)),  # type: ignore[arg-type]
        (PlantNodeOptions, lambda kw: PlantNodeOptions(**kw)),  # type: ignore[arg-type]
        (PerturbationNodeOptions, lambda kw: PerturbationNodeOptions(**kw)),  # type: ignore[arg-type]
    ]
    for cls, build in checks:
        for f in fields(cls):
            low, _ = f.metadata.get(RANGE, (-math.inf, math.inf))
            if low == -math.inf:
                continue
            below = low - 1 if isinstance(f.default, int) else low - 1e-9
            with pytest.raises(ParameterError):
                build({f.name: below})


def test_defaults_replace_the_dataclass_defaults_field_by_field(context: rclpy.Context) -> None:
    """A ``defaults`` mapping may read parameters declared before (``model`` is first)."""
    node = rclpy.create_node(
        "policy", context=context, parameter_overrides=[Parameter("model", value="leg7")]
    )

    class ModelPolicy(Mapping[str, object]):
        def __init__(self) -> None:
            self.asked: list[str] = []

        def __getitem__(self, key: str) -> object:
            if key != "control_period_s":
                raise KeyError(key)
            self.asked.append(node.get_parameter("model").value)
            return 0.0005

        def __iter__(self) -> Iterator[str]:
            return iter(("control_period_s",))

        def __len__(self) -> int:
            return 1

    try:
        policy = ModelPolicy()
        config = declare_config(node, PlantConfig, defaults=policy)
        assert policy.asked == ["leg7"]  # asked once, once the model was declared
        assert (config.model, config.control_period_s) == ("leg7", 0.0005)
        assert node.get_parameter("control_period_s").value == 0.0005
        assert node.describe_parameter("control_period_s").read_only
    finally:
        node.destroy_node()


# -- dump, and back ----------------------------------------------------------------------------


def _reload(dumped: object, tmp_path: Path, make: Callable[[rclpy.Context], Node]) -> Node:
    """The node started with the dump as its ``--params-file``; it dumps the same again."""
    path = tmp_path / "dump.yaml"
    path.write_text(yaml.dump(dumped, default_flow_style=False))
    node = _in_context(["--ros-args", "--params-file", str(path)], make)
    remote = Remote(node)
    try:
        assert remote.dump() == dumped
    finally:
        remote.close()
    return node


def test_dump_of_the_plant_reproduces_its_configuration(tmp_path: Path) -> None:
    ns = _namespace()
    params = tmp_path / "run.yaml"
    params.write_text(
        f"{ns}/plant:\n  ros__parameters:\n"
        "    control_period_s: 0.002\n    seed: 3\n    duration_s: 1\n"
        "    sensor_noise_std_rad: 5.0e-05\n    effort_limit_n_m: .inf\n"
        "    command_timeout_s: 5\n    real_time_factor: 0.5\n    autostart: false\n"
    )
    first = _in_context(
        ["--ros-args", "--params-file", str(params)], lambda c: PlantNode(context=c, namespace=ns)
    )
    remote = Remote(first)
    try:
        assert remote.set("command_timeout_s", 4).successful  # a dump gives what is live now
        dumped = remote.dump()
    finally:
        remote.close()
    config, options = first.config, first.options  # type: ignore[attr-defined]
    _close(first)
    assert config.effort_limit_n_m == math.inf and options.command_timeout_s == 4.0
    second = _reload(dumped, tmp_path, lambda c: PlantNode(context=c, namespace=ns))
    try:
        assert second.config == config  # type: ignore[attr-defined]
        assert second.options == options  # type: ignore[attr-defined]
    finally:
        _close(second)


def test_dump_of_a_controller_reproduces_its_configuration(tmp_path: Path) -> None:
    overrides = [Parameter("Q", value=[10.0] * 4 + [1.0] * 4), Parameter("mass_scale", value=1.1)]
    ns = _namespace()
    first = _in_context(
        [], lambda c: ControllerNode("lqr", context=c, namespace=ns, parameter_overrides=overrides)
    )
    remote = Remote(first)
    try:
        dumped = remote.dump()
    finally:
        remote.close()
    config = first.config  # type: ignore[attr-defined]
    _close(first)
    text = yaml.dump(dumped, default_flow_style=False)
    assert "    R: []\n" in text  # an empty double array, as ros2 param dump writes it
    assert "    nodes: 50\n" in text and "integral_limit" not in text  # lqr's own, no other's
    second = _reload(dumped, tmp_path, lambda c: ControllerNode("lqr", context=c, namespace=ns))
    try:
        assert second.config == config  # type: ignore[attr-defined]
        assert second.config.settings.R == () and second.config.mass_scale == 1.1  # type: ignore[attr-defined]
        assert second.get_parameter("R").type_ == Parameter.Type.DOUBLE_ARRAY
    finally:
        _close(second)


def test_an_empty_array_in_a_params_file_is_the_empty_default(tmp_path: Path) -> None:
    """rcl reads ``R: []`` as a parameter without a value; it declares an empty double array."""
    params = tmp_path / "lqr.yaml"
    params.write_text("lqr:\n  ros__parameters:\n    R: []\n    Q: [1, 1, 1, 1, 1, 1, 1, 1]\n")
    node = _in_context(
        ["--ros-args", "--params-file", str(params)], lambda c: ControllerNode("lqr", context=c)
    )
    try:
        settings = node.config.settings  # type: ignore[attr-defined]
        assert settings.R == () and settings.Q == (1.0,) * 8
        assert node.get_parameter("R").type_ == Parameter.Type.DOUBLE_ARRAY
        assert list(node.get_parameter("Q").value) == [1.0] * 8
    finally:
        _close(node)


def test_docstring_entries() -> None:
    doc = """Summary.

    Attributes:
        a: first line
            continued ``here``.
        b, c (float): shared: with a colon.

    Returns:
        d: not an attribute.
    """
    assert docstring_entries(doc, "Attributes") == {
        "a": "first line continued here.",
        "b": "shared: with a colon.",
        "c": "shared: with a colon.",
    }
    assert docstring_entries(doc, "Parameters") == {}
