"""``/skeleton`` (issue 13, item 5): every model's skeleton, recorded, as a standard reader sees it.

A bag of each model opens in ``rosbags`` with the skeleton decoded: the markers of the model's
layout in frame ``world``, stamped with the sim time they were logged at, every
``skeleton_period_s``, and placed where the model's skeleton puts the recorded true state. A bad
``skeleton_period_s`` stops the plant and ``exo run`` in one line.
"""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from graph_helpers import EXO, executable
from rosbags.highlevel import AnyReader

from exo_bag.reader import read_messages, topic_counts
from exo_bringup.graph import run_scenario
from exo_bringup.scenario import load_scenario
from exo_core.joint_state_cdr import decode_joint_state
from exo_plant.models import make_model
from exo_plant.nodes.skeleton_markers import HIP_FORCE_M_PER_N, REACTION_M_PER_N
from exo_plant.skeleton import make_skeleton

# model: (seconds run, skeleton messages at 50 Hz, markers per message)
CASES = {
    "ssp4": (0.1, 6, 5),
    "leg7": (0.1, 6, 3),
    "walker9": (0.1, 6, 7),
    "prosthesis3": (0.03, 2, 5),
}
NS = 1_000_000_000


def _truth(bag: Path) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    out = {}
    for m in read_messages(bag, ("/ground_truth/joint_states",)):
        js = decode_joint_state(m.data)
        out[js.t_ns] = (js.position, js.velocity)
    return out


@pytest.mark.parametrize("model", sorted(CASES))
def test_each_models_bag_holds_its_skeleton_as_rosbags_decodes_it(
    model: str, tmp_path: Path
) -> None:
    duration, messages, markers = CASES[model]
    bag = tmp_path / f"{model}.mcap"
    run_scenario(load_scenario(None, {"model": model, "duration_s": duration}), bag)
    skeleton = make_skeleton(make_model(model))
    assert skeleton is not None
    layout = skeleton.layout
    truth = _truth(bag)
    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == "/skeleton"]
        assert [c.msgtype for c in connections] == ["visualization_msgs/msg/MarkerArray"]
        stamps = []
        for connection, log_ns, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, connection.msgtype)
            assert len(msg.markers) == markers
            by_ns = {(mk.ns, mk.id): mk for mk in msg.markers}
            assert len(by_ns) == markers
            for mk in msg.markers:
                assert mk.header.frame_id == "world"
                assert mk.header.stamp.sec * NS + mk.header.stamp.nanosec == log_ns
                assert mk.points, mk.ns
                assert all(math.isfinite(v) for p in mk.points for v in (p.x, p.y, p.z))
            stamps.append(log_ns)
            # Where the model's skeleton puts the recorded true state (no hip force here).
            q, qd = truth[log_ns]
            pose = skeleton.pose(q, qd)
            segments = by_ns[("segments", 0)]
            rows = [i for pair in layout.segment_indices for i in pair]
            got = np.array([(p.x, p.y, p.z) for p in segments.points])
            assert got == pytest.approx(pose.points[rows], abs=1e-12)
            surface = by_ns[(layout.surface, 0)]
            assert [p.z for p in surface.points] == [0.0, 0.0]
            for i, arrow in enumerate(pose.reactions):
                tail, head = by_ns[("ground_reaction", i)].points
                assert head.z - tail.z == pytest.approx(REACTION_M_PER_N * arrow.force_n[2])
            if layout.hip_force:
                hip = by_ns[("hip_force", 0)]
                assert hip.color.a == 0.0  # no force: drawn transparent
    assert stamps == [round(k * 0.02 * NS) for k in range(messages)]
    if model == "walker9":  # standing on the gait's first instant: a foot carries weight
        assert max(a.force_n[2] for a in skeleton.pose(*truth[0]).reactions) > 100.0
    assert HIP_FORCE_M_PER_N > 0.0


@pytest.mark.parametrize("model", sorted(CASES))
def test_the_skeletons_cdr_written_in_place_decodes_to_the_same_message(model: str) -> None:
    from rclpy.serialization import deserialize_message, serialize_message
    from visualization_msgs.msg import MarkerArray

    from exo_plant.nodes.skeleton_markers import SkeletonMarkers, cdr

    robot = make_model(model)
    skeleton = make_skeleton(robot)
    assert skeleton is not None
    markers = SkeletonMarkers(skeleton.layout)
    rng = np.random.default_rng(3)
    start = {"walker9": [0.0, 0.9], "prosthesis3": [0.01, 1.5]}.get(model, [])
    for k, hip_force in enumerate((0.0, 40.0, -15.0)):
        q = rng.normal(0.0, 0.2, robot.nq)
        q[: len(start)] += start
        pose = skeleton.pose(q, rng.normal(0.0, 0.5, robot.nq), hip_force)
        t_ns = 1_500_000_000 * k + 20_000_000
        data = markers.encode(pose, t_ns)
        slow = markers.message(pose, t_ns)
        # rclpy's bytes of the same message decode the same (float32 colours rounded alike).
        expected = deserialize_message(serialize_message(slow), MarkerArray)
        assert deserialize_message(data, MarkerArray) == expected
        assert data == cdr(slow)  # padding and all: the same bytes every time
    assert markers.count == CASES[model][2]


def test_the_scenario_sets_the_skeletons_rate_and_0_turns_it_off(tmp_path: Path) -> None:
    fast = tmp_path / "fast.mcap"
    run_scenario(load_scenario(None, {"duration_s": 0.02, "skeleton_period_s": 0.005}), fast)
    assert topic_counts(fast)["/skeleton"] == 5  # 0, 5, 10, 15, 20 ms
    off = tmp_path / "off.mcap"
    run_scenario(load_scenario(None, {"duration_s": 0.02, "skeleton_period_s": 0.0}), off)
    counts = topic_counts(off)
    assert counts["/skeleton"] == 0 and counts["/joint_states"] == 21


@pytest.mark.parametrize(
    "value, rule",
    [
        ("-1.0", r"must be within \[0, 1e\+06\] s \(0: no skeleton\)"),
        ("nan", r"must be within \[0, 1e\+06\] s \(0: no skeleton\)"),
        ("1e300", r"must be within \[0, 1e\+06\] s \(0: no skeleton\)"),
        ("fast", "must be a number"),
    ],
)
def test_a_bad_skeleton_period_stops_the_plant_and_exo_run_in_one_line(
    value: str, rule: str, tmp_path: Path
) -> None:
    plant = subprocess.run(
        [
            executable("exo_plant", "plant"),
            "--ros-args",
            "-p",
            f"skeleton_period_s:={value}",
            "-p",
            "wait_for_subscribers:=0",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    scenario = tmp_path / "bad.yaml"
    shown = {"-1.0": "-1.0", "nan": ".nan", "1e300": "1e300", "fast": "fast"}[value]
    scenario.write_text(f"plant:\n  ros__parameters: {{skeleton_period_s: {shown}}}\n")
    run = subprocess.run(
        [str(EXO), "run", "--scenario", str(scenario), "--duration", "0.01"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    for proc in (plant, run):
        assert proc.returncode == 2, proc.stderr
        assert "Traceback" not in proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1, proc.stderr
        assert "skeleton_period_s" in lines[0]
        assert re.search(rule, lines[0]), lines[0]


def test_the_foxglove_layout_shows_the_skeleton_and_plots_recorded_fields() -> None:
    """The installed layout: a 3D panel following ``world`` on ``/skeleton``, and plots of
    fields the bag's messages have; every panel is placed and every placed panel configured."""
    import json

    from ament_index_python.packages import get_package_share_directory

    from exo_bag.nodes.recorder_node import DEFAULT_TOPICS, DEFAULT_TYPES

    share = Path(get_package_share_directory("exo_bringup"))
    layout = json.loads((share / "config" / "foxglove" / "exostack.json").read_text())
    panels = layout["configById"]
    three_d = panels["3D!skeleton"]
    assert three_d["followTf"] == "world" and three_d["topics"]["/skeleton"]["visible"]
    types = dict(zip(DEFAULT_TOPICS, DEFAULT_TYPES, strict=True))
    fields = {
        "sensor_msgs/msg/JointState": {"position", "velocity", "effort"},
        "sensor_msgs/msg/BatteryState": {"voltage"},
    }
    plotted = set()
    for name, config in panels.items():
        if not name.startswith("Plot!"):
            continue
        for path in config["paths"]:
            match = re.fullmatch(r"(/[a-z_/]+)\.([a-z_]+)(\[\d\])?", path["value"])
            assert match is not None, path
            topic, field = match[1], match[2]
            assert field in fields[types[topic]], path
            plotted.add(topic)
    assert plotted == {"/joint_states", "/reference", "/capacitor"}

    def placed(node: object) -> set[str]:
        if isinstance(node, str):
            return {node}
        assert isinstance(node, dict)
        return placed(node["first"]) | placed(node["second"])

    assert placed(layout["layout"]) == set(panels)
