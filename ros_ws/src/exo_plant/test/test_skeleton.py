"""Each model's skeleton against Pinocchio's frame placements or a pose computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from exo_plant.models import make_model
from exo_plant.models.leg7 import Leg7Model
from exo_plant.models.prosthesis3 import Prosthesis3Model
from exo_plant.models.ssp4 import Ssp4Model
from exo_plant.models.walker9 import Walker9Model
from exo_plant.registry import BUILTIN_MODELS
from exo_plant.skeleton import (
    BELT,
    GROUND,
    Leg7Skeleton,
    Prosthesis3Skeleton,
    Ssp4Skeleton,
    Walker9Skeleton,
    make_skeleton,
    next_due_ns,
)

RNG = np.random.default_rng(7)
TOL = 1e-12


def _xz(v: np.ndarray) -> np.ndarray:
    """A point of a model's (x forward, up) plane in the world."""
    return np.array([v[0], 0.0, v[1]])


@pytest.mark.parametrize("name", BUILTIN_MODELS)
def test_every_model_has_a_skeleton_whose_layout_names_its_points(name: str) -> None:
    model = make_model(name)
    skeleton = make_skeleton(model)
    assert skeleton is not None
    layout = skeleton.layout
    assert layout.model == name
    pose = skeleton.pose(np.zeros(model.nq), np.zeros(model.nq))
    assert pose.points.shape == (len(layout.points), 3)
    assert np.isfinite(pose.points).all()
    assert pose.surface.shape == (2, 3)
    assert np.all(pose.surface[:, 2] == 0.0)
    assert (pose.hip_force is not None) == layout.hip_force
    assert len(pose.reactions) == len(layout.reactions)
    for a, b in layout.segment_indices:
        assert 0 <= a < len(layout.points) and 0 <= b < len(layout.points)


def test_ssp4_against_pinocchio() -> None:
    model = Ssp4Model()
    p = model.params
    skeleton = Ssp4Skeleton(model)
    data = model.pin_model.createData()
    for _ in range(5):
        q = RNG.normal(0.0, 0.6, 4) + np.array([0.0, 0.0, 0.0, math.pi / 2])
        pose = skeleton.pose(q, np.zeros(4), 30.0)
        q_rel, _ = model.to_pinocchio(q, np.zeros(4))
        pin.forwardKinematics(model.pin_model, data, q_rel)
        o = data.oMi
        expected = [
            o[1].translation,
            o[1].act(np.array([0.0, p.l_shank_m, 0.0])),
            o[2].translation,
            o[3].translation,
            o[4].translation,
            o[4].act(np.array([p.l_foot_m, 0.0, 0.0])),  # the foot frame's x: along the foot
        ]
        assert pose.points == pytest.approx(np.array([_xz(v) for v in expected]), abs=TOL)
        assert pose.points[2] == pytest.approx(_xz(np.array(model.hip_position(q))), abs=TOL)
        assert pose.hip_force is not None
        assert pose.hip_force.origin == pytest.approx(pose.points[2], abs=0.0)
        assert pose.hip_force.force_n.tolist() == [30.0, 0.0, 0.0]


def test_leg7_hangs_straight_at_zero_and_keeps_its_lengths() -> None:
    model = Leg7Model()
    seg = model.segments
    l1, l2, a1, foot = (
        seg.thigh.length_m,
        seg.shank.length_m,
        seg.ankle_height_m,
        seg.foot.length_m,
    )
    skeleton = Leg7Skeleton(model)
    pose = skeleton.pose(np.zeros(7), np.zeros(7))
    hip_z = l1 + l2 + a1
    expected = [
        (0.0, 0.0, hip_z),
        (0.0, 0.0, l2 + a1),
        (0.0, 0.0, a1),
        (0.0, 0.0, 0.0),  # the sole on the ground line
        (foot, 0.0, 0.0),  # the foot points forward
    ]
    assert pose.points == pytest.approx(np.array(expected), abs=TOL)
    # Hip flexion swings the knee forward and up, in the sagittal plane.
    flexed = skeleton.pose(np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0]), np.zeros(7)).points
    assert flexed[1] == pytest.approx((l1 * math.sin(0.5), 0.0, hip_z - l1 * math.cos(0.5)))
    for _ in range(5):
        q = RNG.normal(0.0, 0.5, 7)
        pts = skeleton.pose(q, np.zeros(7)).points
        assert np.linalg.norm(pts[1] - pts[0]) == pytest.approx(l1, abs=TOL)
        assert np.linalg.norm(pts[2] - pts[1]) == pytest.approx(l2, abs=TOL)
        assert np.linalg.norm(pts[3] - pts[2]) == pytest.approx(a1, abs=TOL)
        assert np.linalg.norm(pts[4] - pts[3]) == pytest.approx(foot, abs=TOL)
        # The model's own joint origins (Pinocchio), in the world: knee, ankle, sole.
        joints = model.joint_positions(q)
        base = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
        world = joints @ base.T + np.array([0.0, 0.0, hip_z])
        assert pts[1:4] == pytest.approx(world[[2, 4, 6]], abs=TOL)


def test_walker9_against_its_planar_chain_by_hand() -> None:
    model = Walker9Model()
    p = model.params
    skeleton = Walker9Skeleton(model)

    def rot(a: float, v: tuple[float, float]) -> np.ndarray:
        c, s = math.cos(a), math.sin(a)
        return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])

    for _ in range(5):
        q = RNG.normal(0.0, 0.3, 9) + np.array([0.4, 0.95, 0, 0, 0, 0, 0, 0, 0])
        qd = RNG.normal(0.0, 0.5, 9)
        pose = skeleton.pose(q, qd, -20.0)
        hip = q[:2]
        expected = {"hip": hip, "trunk_com": hip + rot(q[2], p.trunk.com_m)}
        for side, (h, k, a) in (("r", (3, 4, 5)), ("l", (6, 7, 8))):
            thigh, shank, foot = q[2] + q[h], q[2] + q[h] + q[k], q[2] + q[h] + q[k] + q[a]
            knee = hip + rot(thigh, (0.0, -p.thigh.length_m))
            ankle = knee + rot(shank, (0.0, -p.shank.length_m))
            expected[f"knee_{side}"] = knee
            expected[f"ankle_{side}"] = ankle
            expected[f"heel_{side}"] = ankle + rot(foot, p.heel_m)
            expected[f"toe_{side}"] = ankle + rot(foot, p.toe_m)
        for name, v in expected.items():
            assert pose.points[skeleton.layout.index(name)] == pytest.approx(_xz(v), abs=TOL)
        assert pose.hip_force is not None
        assert pose.hip_force.origin == pytest.approx(_xz(expected["trunk_com"]), abs=TOL)
        assert pose.surface[:, 0].mean() == pytest.approx(q[0])


def test_walker9_ground_reaction_at_the_centre_of_pressure() -> None:
    """Standing, both feet loaded: each arrow is the foot's force at x = Mz / Fy on the ground."""
    model = Walker9Model()
    skeleton = Walker9Skeleton(model)
    q = np.zeros(9)
    feet = model.contact_point_positions(q)
    q[1] = -float(feet[:, 1].min()) - 0.005  # the lowest point 5 mm into the ground
    pose = skeleton.pose(q, np.zeros(9))
    grf = model.ground_reaction(q, np.zeros(9))
    for side, arrow in enumerate(pose.reactions):
        fx, fy, mz = grf[3 * side : 3 * side + 3]
        assert fy > 10.0
        assert arrow.force_n == pytest.approx((fx, 0.0, fy), abs=0.0)
        assert arrow.origin == pytest.approx((mz / fy, 0.0, 0.0), abs=0.0)
    flight = q.copy()
    flight[1] += 0.5
    heels_toes = model.contact_point_positions(flight)[[4, 5, 8, 9], 0]
    for side, arrow in enumerate(skeleton.pose(flight, np.zeros(9)).reactions):
        # In flight only the contact law's weak pull remains (under 1 N), under the foot.
        assert np.abs(arrow.force_n).max() < 1.0
        assert arrow.origin[0] == pytest.approx(heels_toes[2 * side : 2 * side + 2].mean())


def test_prosthesis3_against_pinocchio_and_its_belt() -> None:
    model = Prosthesis3Model()
    p = model.params
    skeleton = Prosthesis3Skeleton(model)
    assert skeleton.layout.surface == BELT
    data = model.pin_model.createData()
    top = np.array([0.0, 0.0, p.treadmill.standoff_m])
    for _ in range(5):
        q = np.array([0.02, math.pi / 2, 0.3]) + RNG.normal(0.0, [0.01, 0.3, 0.3])
        qd = RNG.normal(0.0, 0.5, 3)
        pose = skeleton.pose(q, qd)
        pin.forwardKinematics(model.pin_model, data, q)
        o = data.oMi
        expected = [o[1].translation, o[3].translation, o[3].act(np.array([p.l3_m, 0.0, 0.0]))]
        assert pose.points == pytest.approx(np.array(expected) + top, abs=TOL)
        fx, fz = model.treadmill.ground_reaction(q, qd)
        (reaction,) = pose.reactions
        assert reaction.force_n.tolist() == [fx, 0.0, fz]
        assert reaction.origin == pytest.approx(pose.points[2], abs=0.0)
        assert pose.hip_force is None
    # The foot at the belt surface exactly when it sinks no deeper than the standoff.
    lx, lz, _, _ = model.treadmill.foot(q, qd)
    assert pose.points[2] == pytest.approx((lx, 0.0, p.treadmill.standoff_m - lz), abs=TOL)


def test_ssp4_and_leg7_draw_the_ground() -> None:
    for model in (Ssp4Model(), Leg7Model()):
        skeleton = make_skeleton(model)
        assert skeleton is not None and skeleton.layout.surface == GROUND


@pytest.mark.parametrize(
    "t_ns, period_ns, due",
    [(0, 20, 20), (19, 20, 20), (20, 20, 40), (25, 20, 40), (0, 1, 1), (7, 3, 9)],
)
def test_next_due(t_ns: int, period_ns: int, due: int) -> None:
    assert next_due_ns(t_ns, period_ns) == due
