"""walker9 (gait2dem): conformance with the original model, contact law, energy, standing, A/B."""

from __future__ import annotations

import dataclasses
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import fsolve

from exo_core.errors import ParameterError
from exo_plant.integrators import rk4_step
from exo_plant.models.contact import ContactLaw, contact_force, contact_partials
from exo_plant.models.walker9 import (
    CONTACT_POINT_NAMES,
    JOINT_NAMES,
    Walker9Model,
    Walker9Params,
    passive_joint_moments,
    passive_joint_stiffness,
)

PARAMS = Walker9Params.from_yaml()
LAW = PARAMS.contact
ZERO9 = np.zeros(9)


def _reference() -> tuple[np.ndarray, np.ndarray]:
    path = resources.files("exo_plant").joinpath("data/walker9_reference_accelerations.npz")
    with path.open("rb") as fh, np.load(fh) as data:
        return np.array(data["X"]), np.array(data["R"])


X_REF, R_REF = _reference()


# --- (a) conformance with the original model -----------------------------------------------------


def test_accelerations_match_the_original_model() -> None:
    """All 40 states: qdd within 1e-9 relative (measured 3.0e-12; passive moments off)."""
    walker = Walker9Model(passive=False)
    worst = 0.0
    for x, r in zip(X_REF, R_REF, strict=True):
        qdd = walker.acceleration_full(x[:9], x[9:18], x[18:])
        worst = max(worst, float(np.abs(qdd - r[:9]).max() / np.abs(r[:9]).max()))
    assert worst < 1e-9
    # The set exercises the contact: some states have feet in the ground.
    heights = [walker.contact_point_positions(x[:9])[:, 1].min() for x in X_REF]
    assert min(heights) < -0.01


def test_every_one_of_the_ten_contact_points_matters() -> None:
    """The weak -y term acts at all heights, so dropping the six non-foot points is visible."""
    walker = Walker9Model(passive=False)
    no_contact = walker.with_options(contact=False)
    x = X_REF[0]
    airborne = walker.contact_point_positions(x[:9])[:, 1].min() > 0.0
    assert airborne
    diff = walker.acceleration_full(x[:9], x[9:18], x[18:]) - no_contact.acceleration_full(
        x[:9], x[9:18], x[18:]
    )
    assert np.abs(diff).max() > 0.1


def test_ground_reaction_outputs_are_force_and_moment_about_the_origin_per_foot() -> None:
    """R[:, 9:] = [Fx_r, Fy_r, Mz_r, Fx_l, Fy_l, Mz_l], heel + toe, moment about (0, 0)."""
    walker = Walker9Model(passive=False)
    for x, r in zip(X_REF, R_REF, strict=True):
        grf = walker.ground_reaction(x[:9], x[9:18])
        assert np.allclose(grf, r[9:], rtol=1e-10, atol=1e-7)
    assert np.abs(R_REF[:, 9:]).max() > 1e3  # deep contact states are included


def test_acceleration_is_acceleration_full_with_fx_as_the_hip_force() -> None:
    walker = Walker9Model()
    x = X_REF[5]
    q, qd, u = x[:9], x[9:18], x[21:]
    full = walker.acceleration_full(q, qd, np.concatenate(([12.0, 0.0, 0.0], u)))
    assert np.allclose(walker.acceleration(q, qd, u, 12.0), full, rtol=0, atol=1e-12)
    f = walker.rhs(u, 12.0)
    assert np.allclose(f(walker.internal_state(q, qd)), np.concatenate((qd, full)), atol=1e-12)


def test_hip_force_acts_at_the_trunk_centre_of_mass() -> None:
    """Fx at (0, 0.3155) on an upright trunk: ``J^T F = [F, 0, -0.3155 F, 0, ...]``."""
    walker = Walker9Model(passive=False, contact=False)
    q = np.zeros(9)
    q[1] = 1.0
    tau = walker.generalized_forces(q, ZERO9, np.array([10.0, 0, 0, 0, 0, 0, 0, 0, 0]))
    expected = np.zeros(9)
    expected[0], expected[2] = 10.0, -PARAMS.trunk.com_m[1] * 10.0
    assert np.allclose(tau, expected, atol=1e-12)


def test_u_has_six_entries() -> None:
    walker = Walker9Model()
    assert walker.nq == 9 and walker.nu == 6 and len(walker.joint_names) == 9
    assert walker.joint_names == JOINT_NAMES
    with pytest.raises(ParameterError, match="u"):
        walker.acceleration(X_REF[0, :9], X_REF[0, 9:18], np.zeros(9))


# --- kinematic conventions -----------------------------------------------------------------------


def test_upright_geometry_and_joint_signs() -> None:
    walker = Walker9Model()
    q = np.zeros(9)
    q[:2] = (0.3, 1.0)
    p = dict(zip(CONTACT_POINT_NAMES, walker.contact_point_positions(q), strict=True))
    thigh, shank = PARAMS.thigh.length_m, PARAMS.shank.length_m
    assert np.allclose(p["trunk_com"], [0.3, 1.0 + 0.3155], atol=1e-12)
    assert np.allclose(p["knee_r"], [0.3, 1.0 - thigh], atol=1e-12)
    assert np.allclose(p["ankle_l"], [0.3, 1.0 - thigh - shank], atol=1e-12)
    assert np.allclose(p["heel_r"], [0.3 - 0.06, 1.0 - thigh - shank - 0.07], atol=1e-12)
    assert np.allclose(p["toe_l"], [0.3 + 0.15, 1.0 - thigh - shank - 0.07], atol=1e-12)
    for index, point, axis, sign in (
        (3, "knee_r", 0, +1),  # hip flexion brings the knee forward
        (4, "ankle_r", 0, +1),  # knee + is hyperextension: the ankle goes forward
        (8, "toe_l", 1, +1),  # ankle + is dorsiflexion: the toe goes up
        (2, "trunk_com", 0, -1),  # trunk + (counter-clockwise) leans it backward
    ):
        moved = q.copy()
        moved[index] = 0.2
        shift = walker.contact_point_positions(moved)[CONTACT_POINT_NAMES.index(point)] - p[point]
        assert sign * shift[axis] > 0.01


def test_point_positions_agree_with_pinocchio_frames() -> None:
    walker = Walker9Model()
    data = walker.pin_model.createData()
    for x in X_REF[:5]:
        pin.framesForwardKinematics(walker.pin_model, data, x[:9])
        frames = [walker.pin_model.getFrameId(n) for n in CONTACT_POINT_NAMES]
        expected = np.array([data.oMf[f].translation[:2] for f in frames])
        assert np.allclose(walker.contact_point_positions(x[:9]), expected, atol=1e-12)


def test_mass_matrix_and_total_mass() -> None:
    walker = Walker9Model()
    assert walker.total_mass_kg == pytest.approx(75.0, abs=1e-9)
    for x in X_REF[:5]:
        m = walker.mass_matrix(x[:9])
        assert np.allclose(m, m.T) and np.linalg.eigvalsh(m).min() > 0
        assert m[0, 0] == pytest.approx(75.0) and m[1, 1] == pytest.approx(75.0)


def test_inverse_dynamics_round_trip() -> None:
    walker = Walker9Model()
    x = X_REF[12]
    q, qd, u = x[:9], x[9:18], x[21:]
    qdd = walker.acceleration(q, qd, u)
    torques, residual = walker.inverse_dynamics_joint(q, qd, qdd)
    assert np.allclose(torques, u, rtol=1e-9, atol=1e-6)
    assert np.abs(residual).max() < 1e-6


# --- (b) contact law -----------------------------------------------------------------------------


def test_contact_well_above_ground_is_only_the_weak_linear_term() -> None:
    y = np.array([0.05, 0.5, 2.0])
    yd = np.array([0.0, 1.0, -1.0])
    fx, fy = contact_force(y, np.full(3, 3.0), yd, LAW)
    assert np.allclose(fy, -y * (1.0 - LAW.damping_s_m * yd), rtol=1e-15)
    assert np.abs(fy).max() < 0.01 * 75.0 * 9.81  # 3.7 N at 2 m: under 1 % of body weight
    assert np.all(np.abs(fx) <= np.abs(fy) + 1e-15)


def test_normal_force_rises_cubically_with_penetration() -> None:
    depth = np.linspace(1e-4, 0.03, 50)
    _, fy = contact_force(-depth, np.zeros(50), np.zeros(50), LAW)
    assert np.all(np.diff(fy) > 0.0) and fy[0] > 0.0
    assert np.allclose(fy, LAW.stiffness_n_m3 * depth**3 + depth, rtol=1e-15)
    _, fy2 = contact_force(-2 * depth[-1:], np.zeros(1), np.zeros(1), LAW)
    assert fy2[0] / fy[-1] == pytest.approx(8.0, rel=1e-3)
    # damping: a point moving into the ground is pushed harder than one moving out of it
    _, into = contact_force(np.array([-0.01]), np.zeros(1), np.array([-0.2]), LAW)
    _, out = contact_force(np.array([-0.01]), np.zeros(1), np.array([0.2]), LAW)
    assert into[0] > contact_force(np.array([-0.01]), np.zeros(1), np.zeros(1), LAW)[1][0] > out[0]


def test_friction_opposes_slip_and_saturates_at_mu_fy() -> None:
    xd = np.array([-100.0, -1.0, -0.005, 0.0, 0.005, 1.0, 100.0])
    y = np.full(xd.size, -0.01)
    fx, fy = contact_force(y, xd, np.zeros(xd.size), LAW)
    assert np.all(np.sign(fx) == -np.sign(xd))
    assert fx[3] == 0.0
    assert np.allclose(np.abs(fx[[0, 1, 5, 6]]), LAW.friction_mu * fy[[0, 1, 5, 6]], rtol=1e-12)
    assert np.all(np.isfinite(fx))
    # the tanh form is the YAML's logistic form
    logistic = 2.0 / (1.0 + np.exp(-xd[1:-1] / LAW.velocity_v0_m_s)) - 1.0
    assert np.allclose(fx[1:-1], -LAW.friction_mu * fy[1:-1] * logistic, rtol=1e-12, atol=1e-12)


def test_contact_partials_match_finite_differences() -> None:
    rng = np.random.default_rng(3)
    y = np.concatenate((rng.uniform(-0.03, 0.0, 5), rng.uniform(0.0, 0.5, 3)))
    xd, yd = rng.normal(0, 0.02, 8), rng.normal(0, 0.5, 8)
    c = contact_partials(y, xd, yd, LAW)
    assert np.allclose(np.stack(contact_force(y, xd, yd, LAW)), np.stack((c.fx, c.fy)))
    h = 1e-7

    def diff(dy: float, dxd: float, dyd: float) -> np.ndarray:
        plus = np.stack(contact_force(y + dy, xd + dxd, yd + dyd, LAW))
        minus = np.stack(contact_force(y - dy, xd - dxd, yd - dyd, LAW))
        return (plus - minus) / (2 * h)

    for (dfx, dfy), (ax, ay) in (
        (diff(h, 0, 0), (c.dfx_dy, c.dfy_dy)),
        (diff(0, h, 0), (c.dfx_dxd, np.zeros(8))),
        (diff(0, 0, h), (c.dfx_dyd, c.dfy_dyd)),
    ):
        assert np.allclose(dfx, ax, rtol=1e-6, atol=1e-4)
        assert np.allclose(dfy, ay, rtol=1e-6, atol=1e-4)


@pytest.mark.parametrize(
    "field, value", [("stiffness_n_m3", -1.0), ("velocity_v0_m_s", 0.0), ("friction_mu", np.nan)]
)
def test_bad_contact_constants_are_refused(field: str, value: float) -> None:
    good = {"stiffness_n_m3": 5e7, "damping_s_m": 0.85, "friction_mu": 1.0, "velocity_v0_m_s": 0.01}
    with pytest.raises(ParameterError, match=field):
        ContactLaw(**{**good, field: value})


# --- passive moments and parameters --------------------------------------------------------------


def test_passive_moments_inside_and_beyond_the_range_of_motion() -> None:
    p = PARAMS.passive
    theta = np.radians(
        [10.0, -20.0, 5.0, 170.0, 15.0, -100.0]
    )  # l hip > 160, knee > 10, ankle < -90
    thetad = np.array([0.5, -1.0, 0.0, 0.0, 0.2, 0.0])
    m = passive_joint_moments(theta, thetad, p)
    linear = -p.k1_n_m_rad * theta - p.b_n_m_s_rad * thetad
    assert np.allclose(m[:3], linear[:3])
    assert m[3] == pytest.approx(linear[3] - p.k2_n_m_rad2 * np.radians(10.0) ** 2)
    assert m[4] == pytest.approx(linear[4] - p.k2_n_m_rad2 * np.radians(5.0) ** 2)
    assert m[5] == pytest.approx(linear[5] + p.k2_n_m_rad2 * np.radians(10.0) ** 2)
    h = 1e-7
    fd = passive_joint_moments(theta + h, thetad, p) - passive_joint_moments(theta - h, thetad, p)
    assert np.allclose(fd / (2 * h), passive_joint_stiffness(theta, p), rtol=1e-6)


def test_passive_switch() -> None:
    x = X_REF[7]
    q, qd, u = x[:9], x[9:18], x[21:]
    on, off = Walker9Model(), Walker9Model(passive=False)
    extra = np.zeros(9)
    extra[3:] = passive_joint_moments(q[3:], qd[3:], PARAMS.passive)
    expected = off.acceleration(q, qd, u) + np.linalg.solve(off.mass_matrix(q), extra)
    assert np.allclose(on.acceleration(q, qd, u), expected, rtol=1e-9, atol=1e-9)


def test_parameters_from_yaml_and_refusals(tmp_path: Path) -> None:
    assert PARAMS.thigh.length_m == 0.4410 and PARAMS.contact.stiffness_n_m3 == 5.0e7
    assert PARAMS.passive.knee_range_rad == pytest.approx(tuple(np.radians([-160.0, 10.0])))
    assert PARAMS.scaled(2.0).trunk.inertia_kg_m2 == pytest.approx(2 * 3.1777)
    with pytest.raises(ParameterError, match="mass_scale"):
        PARAMS.scaled(0.0)
    with pytest.raises(ParameterError, match="mass_kg"):
        dataclasses.replace(PARAMS.foot, mass_kg=-1.0)
    text = resources.files("exo_plant").joinpath("data/gait2d_parameters.yaml").read_text()
    broken = tmp_path / "broken.yaml"
    broken.write_text(text.replace("stiffness_k:", "stiffness_kk:"))
    with pytest.raises(ParameterError, match=r"contact\.stiffness_k"):
        Walker9Params.from_yaml(broken)


# --- (c) energy ----------------------------------------------------------------------------------


def test_energy_conserved_without_contact_damping_and_passive_moments() -> None:
    """Free flight, RK4 at 1 ms for 1 s: drift 6e-14 of the peak kinetic energy (measured)."""
    walker = Walker9Model(passive=False, contact=False)
    q0 = np.array([0.0, 2.0, 0.1, 0.4, -0.6, 0.2, -0.3, -0.2, -0.1])
    qd0 = np.array([1.0, 3.0, -1.0, 2.0, -3.0, 4.0, -2.0, 3.0, -4.0])
    x = walker.internal_state(q0, qd0)
    f = walker.rhs(np.zeros(6), 0.0)
    e0 = sum(walker.energy(q0, qd0))
    peak, drift = 0.0, 0.0
    for _ in range(1000):
        x = rk4_step(f, x, 1e-3)
        kinetic, potential = walker.energy(*walker.generalized_state(x))
        peak, drift = max(peak, kinetic), max(drift, abs(kinetic + potential - e0))
    assert peak > 100.0
    assert drift < 1e-6 * peak


# --- (d) standing --------------------------------------------------------------------------------


def _standing(walker: Walker9Model) -> tuple[np.ndarray, np.ndarray]:
    """Upright trunk, straight knees, feet flat; solve hip height and hip angle for balance.

    At rest the friction is exactly zero (``tanh(0) = 0``), so the base's x residual vanishes by
    itself; ``fsolve`` zeroes the other two base residuals of ``inverse_dynamics`` (vertical force
    and trunk moment) over (hip_y, hip angle h), with the ankles at ``-h`` keeping the feet flat.
    The joint entries of ``inverse_dynamics`` are then the holding torques (passive moments
    included).
    """

    def posture(z: np.ndarray) -> np.ndarray:
        y, h = z
        return np.array([0.0, y, 0.0, h, 0.0, -h, h, 0.0, -h])

    def residual(z: np.ndarray) -> np.ndarray:
        return walker.inverse_dynamics(posture(z), ZERO9, ZERO9)[1:3]

    z, _, ier, msg = fsolve(residual, np.array([0.94, -0.05]), full_output=True, xtol=1e-14)
    assert ier == 1, msg
    q = posture(z)
    return q, walker.inverse_dynamics(q, ZERO9, ZERO9)


def test_standing_still_under_gravity_with_holding_torques() -> None:
    walker = Walker9Model()
    q, tau = _standing(walker)
    assert np.abs(tau[:3]).max() < 1e-9  # no help needed at the base
    u = tau[3:]
    heights = walker.contact_point_positions(q)[:, 1]
    assert np.all(heights[[4, 5, 8, 9]] < -0.01)  # both heels and toes carry load
    assert np.all(heights[[0, 1, 2, 3, 6, 7]] > 0.05)
    grf = walker.ground_reaction(q, ZERO9)
    # The feet carry the weight plus the weak -y pull on the six points above the ground.
    weight = walker.total_mass_kg * 9.81
    pull = heights[[0, 1, 2, 3, 6, 7]].sum()
    assert grf[1] + grf[4] == pytest.approx(weight + pull, rel=1e-9)
    assert np.abs(walker.acceleration(q, ZERO9, u)).max() < 1e-9
    x = walker.internal_state(q, ZERO9)
    f = walker.rhs(u, 0.0)
    for _ in range(2500):  # 0.5 s at 0.2 ms; RK4 diverges at 0.5 ms (see the module docstring)
        x = rk4_step(f, x, 2e-4)
    q_end, qd_end = walker.generalized_state(x)
    assert np.abs(q_end - q).max() < 1e-8 and np.abs(qd_end).max() < 1e-7


# --- (e) linearization ---------------------------------------------------------------------------


@pytest.mark.parametrize("case", ["standing", "deep_contact", "slipping", "airborne"])
def test_linearization_matches_finite_differences(case: str) -> None:
    walker = Walker9Model()
    hip_force = 7.0
    if case == "standing":
        q, tau = _standing(walker)
        qd, u = ZERO9.copy(), tau[3:]
    else:
        x = X_REF[{"deep_contact": 10, "slipping": 26, "airborne": 0}[case]]
        q, qd, u = x[:9].copy(), x[9:18].copy(), x[21:].copy()
        q[4] = 0.3  # right knee beyond its +10 deg stop: the K2 term is active
    a, b = walker.linearize(q, qd, u, hip_force)
    x0 = np.concatenate((q, qd))

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.concatenate((x[9:], walker.acceleration(x[:9], x[9:], u, hip_force)))

    eps = 1e-6
    a_fd = np.column_stack(
        [(f(x0 + eps * e, u) - f(x0 - eps * e, u)) / (2 * eps) for e in np.eye(18)]
    )
    # qdd is affine in u, so a 1 N m step is exact and keeps round-off out of B's check.
    b_fd = np.column_stack([(f(x0, u + e) - f(x0, u - e)) / 2.0 for e in np.eye(6)])
    scale = np.abs(a).max()
    assert np.abs(a - a_fd).max() < 1e-8 * scale + 1e-5
    assert np.allclose(b, b_fd, rtol=1e-9, atol=1e-9)
    assert a.shape == (18, 18) and b.shape == (18, 6)
