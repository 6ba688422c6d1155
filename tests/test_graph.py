"""The in-process graph: equal to headless, deterministic bags, readable by rosbags, replay."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rclpy
from graph_helpers import spin_until
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from exo_bag.nodes.replay_node import ReplayNode
from exo_bag.reader import read_messages
from exo_bringup.graph import run_graph
from exo_controllers.config import ControllerConfig
from exo_controllers.nodes.controller_node import ControllerNode
from exo_core.ros.messages import LOCKSTEP_QOS, ns_from_stamp
from exo_plant.config import PlantConfig
from exo_sim.headless import simulate

PLANT = PlantConfig(duration_s=0.2, seed=5, sensor_noise_std_rad=0.001)
CONTROLLER = ControllerConfig.of()


def _topic(bag: Path, topic: str) -> list[object]:
    return [m.msg for m in read_messages(bag) if m.topic == topic]


def _canon(value: object) -> object:
    """A comparable dump of a decoded message (rclpy leaves CDR padding bytes unset, so the
    serialized bytes of equal messages may differ in padding; the content may not)."""
    slots = getattr(value, "__slots__", None)
    if slots is not None:
        return {k: _canon(getattr(value, k)) for k in slots}
    if isinstance(value, (list, tuple)):
        return [_canon(v) for v in value]
    return value


def _raw(bag: Path) -> dict[str, list[tuple[int, object]]]:
    out: dict[str, list[tuple[int, object]]] = {}
    for m in read_messages(bag):
        out.setdefault(m.topic, []).append((m.log_time_ns, _canon(m.msg)))
    return out


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("graph") / "run.mcap"
    result = run_graph(PLANT, CONTROLLER, path)
    assert result.steps == 200 and not result.faults
    return path


def test_graph_equals_headless(bag: Path) -> None:
    traj = simulate(PLANT, CONTROLLER)
    truth = _topic(bag, "/ground_truth/joint_states")
    assert len(truth) == len(traj.t_ns)
    q = np.array([m.position for m in truth])  # type: ignore[attr-defined]
    stamps = np.array([ns_from_stamp(m.header.stamp) for m in truth])  # type: ignore[attr-defined]
    assert np.array_equal(stamps, traj.t_ns)
    assert np.abs(q - traj.q).max() <= 1e-9
    cmds = _topic(bag, "/joint_commands")
    u = np.array([m.effort for m in cmds])  # type: ignore[attr-defined]
    assert np.abs(u[:-1] - traj.command[:-1]).max() <= 1e-9


def test_same_seed_same_bag_other_seed_other_bag(bag: Path, tmp_path: Path) -> None:
    again = tmp_path / "again.mcap"
    run_graph(PLANT, CONTROLLER, again)
    assert _raw(again) == _raw(bag)
    other = tmp_path / "other.mcap"
    run_graph(PlantConfig(duration_s=0.2, seed=6, sensor_noise_std_rad=0.001), CONTROLLER, other)
    assert _raw(other)["/joint_states"] != _raw(bag)["/joint_states"]


def test_a_recorder_in_its_own_process_records_the_same_bag(bag: Path, tmp_path: Path) -> None:
    own = tmp_path / "own.mcap"
    result = run_graph(PLANT, CONTROLLER, own, recorder_process=True)
    assert result.steps == 200
    ours, theirs = _raw(own), _raw(bag)
    assert set(ours) == set(theirs)
    for topic in ours:  # equal stamps may interleave differently across topics: per topic
        assert sorted(ours[topic], key=repr) == sorted(theirs[topic], key=repr), topic


def test_recorded_bag_reads_with_rosbags(bag: Path) -> None:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    counts: dict[str, int] = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _t, raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic == "/joint_states" and counts[conn.topic] == 1:
                msg = reader.deserialize(raw, conn.msgtype)
                assert msg.name[0] == "phi_stance_leg"
    assert counts["/joint_states"] == 201
    assert counts["/clock"] == 201
    assert counts["/joint_commands"] == 201
    assert counts["/reference"] == 201
    assert counts["/diagnostics"] == 1  # the run summary only


def test_replay_into_a_fresh_controller_reproduces_its_commands(bag: Path) -> None:
    """The open-loop regression check of a controller."""
    recorded = {
        ns_from_stamp(m.header.stamp): list(m.effort) for m in _topic(bag, "/joint_commands")
    }  # type: ignore[attr-defined]
    context = rclpy.Context()
    rclpy.init(context=context)
    got: dict[int, list[float]] = {}
    try:
        sim_time = Parameter("use_sim_time", value=True)
        controller = ControllerNode("lqr", context=context, parameter_overrides=[sim_time])
        listener = rclpy.create_node("listener", context=context)
        listener.create_subscription(
            JointState,
            "/joint_commands",
            lambda m: got.__setitem__(ns_from_stamp(m.header.stamp), list(m.effort)),
            LOCKSTEP_QOS,
        )
        replay = ReplayNode(
            context=context,
            parameter_overrides=[
                Parameter("bag_path", value=str(bag)),
                Parameter("topics", value=["/clock", "/joint_states", "/reference"]),
                Parameter("autostart", value=False),
            ],
        )
        executor = EventsExecutor(context=context)
        for node in (controller, listener, replay):
            executor.add_node(node)
        pub = replay.publishers_by_topic["/joint_states"]
        spin_until(executor, lambda: pub.get_subscription_count() >= 1)
        replay.start()
        spin_until(executor, lambda: len(got) >= len(recorded))
        assert got == recorded
        executor.shutdown()
        for node in (controller, listener, replay):
            node.destroy_node()
    finally:
        context.try_shutdown()


def test_hip_force_published_ahead_acts_from_its_stamp(tmp_path: Path) -> None:
    """A force published before its time is applied exactly from its stamp, as headless."""
    from geometry_msgs.msg import WrenchStamped

    from exo_bringup.graph import make_controller_node, make_plant_node

    plant_cfg = PlantConfig(duration_s=0.05, seed=1)
    schedule = [(10_000_000, 40.0), (30_000_000, -15.0)]
    expected = simulate(plant_cfg, CONTROLLER, hip_forces=schedule)
    assert not np.array_equal(expected.q, simulate(plant_cfg, CONTROLLER).q)
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        plant = make_plant_node(context, plant_cfg)
        controller = make_controller_node(context, CONTROLLER)
        truth: list[list[float]] = []
        pusher = rclpy.create_node("pusher", context=context)
        pusher.create_subscription(
            JointState,
            "/ground_truth/joint_states",
            lambda m: truth.append(list(m.position)),
            LOCKSTEP_QOS,
        )
        pub = pusher.create_publisher(WrenchStamped, "/hip_force", LOCKSTEP_QOS)
        executor = EventsExecutor(context=context)
        for node in (plant, controller, pusher):
            executor.add_node(node)
        spin_until(
            executor,
            lambda: (
                pub.get_subscription_count() >= 1
                and plant._truth_pub.get_subscription_count() >= 1
                and controller._cmd_pub.get_subscription_count() >= 1
            ),
        )
        for stamp_ns, fx in schedule:
            msg = WrenchStamped()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
            msg.wrench.force.x = fx
            pub.publish(msg)
        spin_until(executor, lambda: len(plant.core._hip_stamps) == len(schedule))
        plant.start()
        spin_until(executor, lambda: plant.finished and len(truth) == len(expected.t_ns))
        assert np.abs(np.array(truth) - expected.q).max() <= 1e-9
        executor.shutdown()
        for node in (plant, controller, pusher):
            node.destroy_node()
    finally:
        context.try_shutdown()


def test_paced_run_gives_the_same_trajectory(tmp_path: Path) -> None:
    """Real-time pacing changes when steps happen, never what they compute."""
    cfg = PlantConfig(duration_s=0.05, seed=5, sensor_noise_std_rad=0.001)
    fast, paced = tmp_path / "fast.mcap", tmp_path / "paced.mcap"
    run_graph(cfg, CONTROLLER, fast)
    result = run_graph(cfg, CONTROLLER, paced, real_time_factor=1.0)
    # Pacing holds each step until its wall time: 50 steps of 1 ms cannot end sooner than 49 ms
    # (a lower bound only, which no slow machine can break).
    assert result.wall_s >= 0.049
    assert _raw(paced)["/ground_truth/joint_states"] == _raw(fast)["/ground_truth/joint_states"]
