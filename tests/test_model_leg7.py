"""The 7-DOF leg: DH kinematics, axis signs, dynamics checks, friction in the plant only."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_plant.integrators import rk4_step
from exo_plant.models import make_model
from exo_plant.models.anthropometry import table4
from exo_plant.models.leg7 import Leg7Model
from exo_plant.plant_core import PlantCore
from exo_plant.references.leg7 import JOINT_LIMITS_DEG, Leg7Reference

SEG = table4()
G = 9.81


def test_straight_leg_hangs_down_the_base_x_axis() -> None:
    leg = Leg7Model()
    p = leg.joint_positions(np.zeros(7))
    l1, l2, a1 = SEG.thigh.length_m, SEG.shank.length_m, SEG.ankle_height_m
    assert np.allclose(p[3], [-l1, 0, 0], atol=1e-12)  # knee
    assert np.allclose(p[5], [-(l1 + l2), 0, 0], atol=1e-12)  # ankle
    assert np.allclose(p[6], [-(l1 + l2 + a1), 0, 0], atol=1e-12)  # pronation axis


@pytest.mark.parametrize(
    "joint, angle, axis, sign",
    [
        (1, 0.4, 2, +1),  # hip flexion swings the ankle forward (+z)
        (0, 0.3, 1, -1),  # hip adduction (q1 > 0) brings it medially (-y, a right leg)
        (3, -0.6, 2, -1),  # knee flexion (q4 < 0) takes the ankle backward
    ],
)
def test_joint_signs(joint: int, angle: float, axis: int, sign: int) -> None:
    leg = Leg7Model()
    q = np.zeros(7)
    q[joint] = angle
    moved = leg.joint_positions(q)[5] - leg.joint_positions(np.zeros(7))[5]
    assert sign * moved[axis] > 0.01


def test_dorsiflexion_raises_the_foot() -> None:
    leg = Leg7Model()
    q = np.zeros(7)
    _, v0 = leg.energy(q, np.zeros(7))
    q[5] = 0.3
    _, v1 = leg.energy(q, np.zeros(7))
    assert v1 > v0  # the foot's centre of mass, ahead of the ankle, went up


def test_holding_torques_at_the_straight_posture() -> None:
    """Only the foot's weight, F_cm ahead of the joints, loads the sagittal joints."""
    leg = Leg7Model()
    tau = leg.inverse_dynamics(np.zeros(7), np.zeros(7), np.zeros(7))
    moment = SEG.foot.mass_kg * G * SEG.foot.com_m
    for j in (1, 3, 5):
        assert abs(tau[j]) == pytest.approx(moment, rel=1e-9)
    for j in (0, 2, 4, 6):
        assert tau[j] == pytest.approx(0.0, abs=1e-9)


def test_mass_matrix_symmetric_positive_definite() -> None:
    leg = Leg7Model()
    rng = np.random.default_rng(0)
    for _ in range(5):
        m = leg.mass_matrix(rng.normal(0, 0.7, 7))
        assert np.allclose(m, m.T) and np.linalg.eigvalsh(m).min() > 0


def test_energy_conserved_without_friction() -> None:
    leg = Leg7Model()
    q0 = np.radians([10.0, 40.0, 10.0, -30.0, 5.0, 10.0, 5.0])
    x = leg.internal_state(q0, np.zeros(7))
    f = leg.rhs(np.zeros(7), 0.0)
    e0 = sum(leg.energy(q0, np.zeros(7)))
    peak = 0.0
    for _ in range(2000):
        x = rk4_step(f, x, 1e-3)
        peak = max(peak, leg.energy(*leg.generalized_state(x))[0])
    assert peak > 1.0
    assert abs(sum(leg.energy(*leg.generalized_state(x))) - e0) < 1e-6 * peak


def test_friction_only_dissipates() -> None:
    """Friction is passive (w T(w) >= 0): energy never rises. The Coulomb band (w_Coul = 1e-3
    rad/s) is stiff, so this needs the plant's substeps (here 10 per ms)."""
    plant = PlantCore(PlantConfig(model="leg7", initial_offset_std_rad=0.0, substeps=10))
    leg = plant.model
    assert isinstance(leg, Leg7Model) and leg.friction is not None
    q0 = np.radians([10.0, 40.0, 10.0, -30.0, 5.0, 10.0, 5.0])
    x = leg.internal_state(q0, np.zeros(7))
    f = leg.rhs(np.zeros(7), 0.0)
    energies = [sum(leg.energy(q0, np.zeros(7)))]
    for _ in range(5000):
        x = rk4_step(f, x, 1e-4)
        energies.append(sum(leg.energy(*leg.generalized_state(x))))
    assert np.diff(energies).max() <= 1e-9
    assert energies[-1] < energies[0]


def test_friction_in_the_plant_never_in_the_controller() -> None:
    assert make_model("leg7").friction is None  # type: ignore[attr-defined]
    plant = PlantCore(PlantConfig(model="leg7"))
    assert plant.model.friction is not None  # type: ignore[attr-defined]
    assert PlantCore(PlantConfig(model="leg7", friction=False)).model.friction is None  # type: ignore[attr-defined]


def test_reference_inside_the_joint_limits_and_smooth() -> None:
    ref = Leg7Reference()
    s = ref.sample_many(np.linspace(0.0, ref.duration_s, 401))
    lo, hi = np.radians(np.array(JOINT_LIMITS_DEG)).T
    assert np.all(s.q >= lo - 1e-12) and np.all(s.q <= hi + 1e-12)
    assert np.allclose(s.q[0], 0) and np.allclose(s.qd[0], 0) and np.allclose(s.qd[-1], 0)
    h = 1e-6
    for t in (0.3, 1.0, 1.7):
        a, b, c = ref.sample(t - h), ref.sample(t + h), ref.sample(t)
        assert np.allclose((b.q - a.q) / (2 * h), c.qd, atol=1e-7)
        assert np.allclose((b.qd - a.qd) / (2 * h), c.qdd, atol=1e-5)


def test_reference_outside_the_limits_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"amplitudes_deg.*joint 4"):
        Leg7Reference(amplitudes_deg=(0, 0, 0, -150.0, 0, 0, 0))
    with pytest.raises(ParameterError, match="period_s"):
        Leg7Reference(period_s=0.0)


def test_linearization_matches_finite_differences() -> None:
    leg = Leg7Model()
    q = np.radians([5.0, 30.0, 5.0, -20.0, 2.0, 5.0, 3.0])
    qd = np.full(7, 0.3)
    u = np.full(7, 1.0)
    a, b = leg.linearize(q, qd, u)
    x = np.concatenate((q, qd))

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.concatenate((x[7:], leg.acceleration(x[:7], x[7:], u)))

    eps = 1e-6
    a_fd = np.column_stack(
        [(f(x + eps * e, u) - f(x - eps * e, u)) / (2 * eps) for e in np.eye(14)]
    )
    b_fd = np.column_stack([(f(x, u + eps * e) - f(x, u - eps * e)) / (2 * eps) for e in np.eye(7)])
    assert np.allclose(a, a_fd, rtol=1e-5, atol=1e-5)
    assert np.allclose(b, b_fd, rtol=1e-5, atol=1e-6)
    assert math.isfinite(float(np.abs(a).max()))


@pytest.mark.parametrize("controller", ["lqr", "pd", "fl_lqr", "pid", "ctc", "smc"])
def test_every_controller_tracks_the_leg_with_friction(controller: str) -> None:
    """The foundation's controllers and the paper's four all keep the leg on its reference
    (friction in the plant, none in their model copies)."""
    from exo_controllers.config import ControllerConfig
    from exo_sim.headless import simulate

    traj = simulate(
        PlantConfig(model="leg7", duration_s=0.5, seed=2),
        ControllerConfig.of(controller=controller, model="leg7"),
    )
    err = np.degrees(np.abs(traj.q - traj.q_ref))
    assert np.all(np.isfinite(err)) and traj.unanswered == 0
    assert err[-100:].max() < 15.0  # bounded: the weakest (lqr with Q = I, R = I) stays ~11 deg


def test_a_subject_of_ones_own() -> None:
    """Height and mass reach the plant and the controller through Contini's equations."""
    from exo_controllers.config import ControllerConfig, build_law

    plant = PlantCore(PlantConfig(model="leg7", subject_height_m=1.85, subject_mass_kg=90.0))
    default = PlantCore(PlantConfig(model="leg7"))
    tall = plant.model.segments  # type: ignore[attr-defined]
    assert tall.thigh.length_m > default.model.segments.thigh.length_m  # type: ignore[attr-defined]
    assert tall.thigh.mass_kg > default.model.segments.thigh.mass_kg  # type: ignore[attr-defined]
    law = build_law(
        ControllerConfig.of(
            model="leg7", controller="pd", subject_height_m=1.85, subject_mass_kg=90.0
        )
    )
    assert law.model.segments == tall.scaled(1.0)  # type: ignore[attr-defined]
    with pytest.raises(ParameterError, match="height_m"):
        PlantCore(PlantConfig(model="leg7", subject_height_m=3.5, subject_mass_kg=90.0))
    with pytest.raises(ParameterError, match="subject_height_m"):
        PlantCore(PlantConfig(subject_height_m=1.8, subject_mass_kg=80.0))  # ssp4 has its own
