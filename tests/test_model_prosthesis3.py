"""The 3-DOF prosthesis test robot: rigid body, treadmill, knee drive, capacitor, reference."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_plant.integrators import rk4_step
from exo_plant.models import make_model
from exo_plant.models.knee_drive import KneeDrive, KneeDriveParams
from exo_plant.models.prosthesis3 import Prosthesis3Model, Prosthesis3Params, tracking_budget
from exo_plant.models.treadmill import Treadmill, TreadmillParams
from exo_plant.plant_core import PlantCore
from exo_plant.references.factory import make_reference
from exo_plant.references.prosthesis3 import DEFAULT_STRIDE_S, Prosthesis3Reference
from exo_plant.references.winter import load_winter

RNG = np.random.default_rng(7)
STATES = [(RNG.normal(size=3), 3.0 * RNG.normal(size=3)) for _ in range(20)]


def test_closed_form_equals_pinocchio() -> None:
    m = Prosthesis3Model()
    cf, model, data = m.closed_form, m.pin_model, m.pin_model.createData()
    for q, qd in STATES:
        tau = 50.0 * RNG.normal(size=3)
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        assert np.allclose(cf.mass_matrix(q[1], q[2]), mass, atol=1e-12)
        nle = pin.nonLinearEffects(model, data, q, qd)
        ours = cf.coriolis_matrix(q[1], q[2], qd) @ qd + cf.gravity(q[1], q[2])
        assert np.allclose(ours, nle, atol=1e-10)
        assert np.allclose(
            cf.coriolis_matrix(q[1], q[2], qd),
            pin.computeCoriolisMatrix(model, data, q, qd),
            atol=1e-12,
        )
        assert np.allclose(
            cf.acceleration(q[1], q[2], qd, tau), pin.aba(model, data, q, qd, tau), atol=1e-10
        )
        assert np.allclose(
            cf.inverse_dynamics_many(q[None], qd[None], tau[None])[0],
            pin.rnea(model, data, q, qd, tau),
            atol=1e-10,
        )


def test_mass_matrix_is_spd_with_the_rotor_and_mdot_minus_2c_is_skew() -> None:
    m = Prosthesis3Model()
    p = m.params
    rotor = p.drive.rotor_inertia_kg_m2 * p.drive.gear_ratio**2
    assert rotor == pytest.approx(0.025)
    for q, qd in STATES:
        mass = m.mass_matrix(q)
        assert np.allclose(mass, mass.T)
        assert np.all(np.linalg.eigvalsh(mass) > 0.0)
        assert mass[0, 0] == pytest.approx(p.m1_kg + p.m2_kg + p.m3_kg)
        assert mass[2, 2] == pytest.approx(p.i3_kg_m2 + p.m3_kg * p.c3_m**2 + rotor)
        h = 1e-6
        mdot = (m.mass_matrix(q + h * qd) - m.mass_matrix(q - h * qd)) / (2 * h)
        n = mdot - 2.0 * m.coriolis_matrix(q, qd)
        assert np.allclose(n, -n.T, atol=1e-6)


def test_gravity_by_hand_with_z_down() -> None:
    m = Prosthesis3Model()
    p = m.params
    g = m.gravity(np.array([0.0, 0.0, 0.0]))  # thigh and shank horizontal, forward
    assert g[0] == pytest.approx(-9.81 * (p.m1_kg + p.m2_kg + p.m3_kg))
    assert g[1] == pytest.approx(-9.81 * (p.m2_kg * p.c2_m + p.m3_kg * (p.l2_m + p.c3_m)))
    assert g[2] == pytest.approx(-9.81 * p.m3_kg * p.c3_m)
    hanging = m.gravity(np.array([0.1, math.pi / 2, 0.0]))
    assert np.allclose(hanging[1:], 0.0, atol=1e-12)


def test_rigid_body_conserves_energy_off_the_ground_without_friction() -> None:
    params = Prosthesis3Params(
        coulomb1_n=0.0, b2_n_m_s=0.0, treadmill=TreadmillParams(standoff_m=10.0)
    )
    m = Prosthesis3Model(params)
    q, qd = np.array([0.0, 1.2, 0.4]), np.array([0.3, 2.0, -3.0])
    x = np.concatenate((q, qd))

    def f(x: np.ndarray) -> np.ndarray:
        return np.concatenate((x[3:], m.acceleration(x[:3], x[3:], np.zeros(3))))

    e0 = sum(m.energy(x[:3], x[3:]))
    peak = 0.0
    for _ in range(2000):
        x = rk4_step(f, x, 1e-4)
        peak = max(peak, m.energy(x[:3], x[3:])[0])
    assert abs(sum(m.energy(x[:3], x[3:])) - e0) < 1e-7 * peak
    assert m.energy(q, qd)[0] == pytest.approx(0.5 * qd @ m.mass_matrix(q) @ qd)


def test_treadmill_force_and_eq29_match_the_jacobian() -> None:
    m = Prosthesis3Model()
    tm = m.treadmill
    p = m.params.treadmill
    straight = np.array([0.0, math.pi / 2, 0.0])
    depth = m.params.l2_m + m.params.l3_m - p.standoff_m
    fx, fz = tm.ground_reaction(straight, np.zeros(3))
    assert depth > 0.0
    assert fz == pytest.approx(p.stiffness_n_m * depth)
    # Eq. 32 as printed: the belt surface moves along +x; a foot at rest is dragged along.
    assert fx == pytest.approx(p.friction * fz, rel=1e-9)
    # A foot moving with the belt does not slip: no friction; faster: friction holds it back.
    qd = np.array([0.0, -p.belt_speed_m_s / (m.params.l2_m + m.params.l3_m), 0.0])
    assert tm.ground_reaction(straight, qd)[0] == pytest.approx(0.0, abs=1e-6)
    assert tm.ground_reaction(straight, 2 * qd)[0] < 0.0
    # The other reading: a belt running backward under a forward walker drags the foot back.
    backward = Treadmill(TreadmillParams(belt_direction=-1.0), m.params.l2_m, m.params.l3_m)
    assert backward.ground_reaction(straight, np.zeros(3))[0] == pytest.approx(-p.friction * fz)
    assert backward.ground_reaction(straight, -qd)[0] == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(ParameterError, match="belt_direction"):
        TreadmillParams(belt_direction=0.5)
    # Swing: off the belt.
    assert tm.ground_reaction(np.array([-0.1, math.pi / 2, 0.5]), np.zeros(3)) == (0.0, 0.0)
    # T_e = -J^T f_world with the foot at (L_x, -L_z) in a z-up world.
    for q, qd in STATES:
        q = np.array([0.05, math.pi / 2 + 0.2 * q[1], abs(0.2 * q[2])])
        t_e, fx, fz = tm.generalized_force(q, qd)
        h = 1e-7
        jac = np.zeros((2, 3))
        for i in range(3):
            dq = np.zeros(3)
            dq[i] = h
            lx1, lz1, *_ = tm.foot(q + dq, qd)
            lx0, lz0, *_ = tm.foot(q - dq, qd)
            jac[:, i] = [(lx1 - lx0) / (2 * h), -(lz1 - lz0) / (2 * h)]
        assert np.allclose(t_e, -jac.T @ np.array([fx, fz]), atol=1e-5)
        assert np.allclose(tm.generalized_scalar(*q, qd[1], qd[2]), t_e, atol=1e-9)


def test_knee_drive_modulation_limit_and_backup() -> None:
    d = KneeDrive(KneeDriveParams())
    assert d.torque_constant == pytest.approx(3.0)
    assert d.back_emf_damping == pytest.approx(90.0)
    charge = 500.0 * 20.0
    r3, supply, u3 = d.modulation(100.0, charge)
    assert (r3, supply, u3) == pytest.approx((100.0 * 0.1 / (3.0 * 20.0), 0.0, 100.0))
    r3, supply, u3 = d.modulation(-1000.0, charge)  # beyond a V / R = 600 N m
    assert (r3, supply, u3) == pytest.approx((-1.0, 0.0, -600.0))
    r3, supply, u3 = d.modulation(100.0, 0.0)  # discharged: the backup supply runs the knee
    assert supply == 20.0 and u3 == pytest.approx(100.0)
    with pytest.raises(ParameterError, match="capacitance_f"):
        KneeDriveParams(capacitance_f=0.0)


def _core(**kw: object) -> PlantCore:
    return PlantCore(
        PlantConfig(
            model="prosthesis3",
            control_period_s=5e-5,
            initial_offset_std_rad=0.0,
            sensor_noise_std_rad=0.0,
            **kw,  # type: ignore[arg-type]
        )
    )


def test_capacitor_energy_balances_the_electrical_power_eq19() -> None:
    """Over a run, dE = -(int tau_m qd3 + int R i^2): exactly for the state's integrals, and to
    the sampling error for eq. 19's discrete sum over the control samples."""
    core = _core(duration_s=0.3)
    drive = core.model.drive  # type: ignore[attr-defined]
    rng = np.random.default_rng(3)
    start = core.measure().knee_energy
    discrete, gross = 0.0, 0.0
    dt = core.config.control_period_s
    while not core.done:
        m = core.measure()
        u = np.array([500.0, 0.0, 40.0 * math.sin(20 * m.t_ns * 1e-9) + rng.normal(0, 5)])
        core.advance(u)
        after = core.measure()
        # The drive's torque on the knee at the period's start and end (r3 held).
        tau0 = after.effort_applied[2] - drive.back_emf_damping * m.qd[2]
        tau1 = after.effort_applied[2] - drive.back_emf_damping * after.qd[2]
        p0 = tau0 * m.qd[2] + tau0**2 * drive.resistance_ohm / drive.torque_constant**2
        p1 = tau1 * after.qd[2] + tau1**2 * drive.resistance_ohm / drive.torque_constant**2
        discrete -= 0.5 * (p0 + p1) * dt
        gross += 0.5 * (abs(p0) + abs(p1)) * dt
    end = core.measure().knee_energy
    d_e = end.capacitor_j - start.capacitor_j
    assert abs(d_e + end.e_mech_j + end.e_loss_j) < 1e-6
    assert gross > 0.5
    assert abs(d_e - discrete) < 1e-3 * gross


def test_discharged_capacitor_runs_on_the_backup_without_crashing() -> None:
    core = _core(duration_s=0.01, capacitor_initial_v=0.1)
    while not core.done:
        core.advance(np.array([500.0, 0.0, 30.0]))
    m = core.measure()
    assert core.backup_since_ns == 0
    knee = m.knee_energy
    assert m.drive is not None and m.drive.backup
    assert knee is not None and knee.capacitor_v == pytest.approx(0.1)  # bypassed
    assert knee.e_backup_j != 0.0
    assert abs(knee.e_backup_j - knee.e_mech_j - knee.e_loss_j) < 1e-9
    assert np.all(np.isfinite(m.q_true))
    with pytest.raises(ParameterError, match="only prosthesis3"):
        PlantConfig(model="ssp4", capacitor_initial_v=5.0)


def test_knee_command_beyond_the_supply_is_realised_smaller_and_counted() -> None:
    core = _core(duration_s=0.001)
    core.advance(np.array([500.0, 0.0, 5000.0]))
    m = core.measure()
    assert m.effort_applied[2] == pytest.approx(600.0, rel=1e-3)
    assert m.drive is not None and m.drive.r3 == 1.0 and m.drive.r3_limited
    assert core.stats["drive_limited"] == 1


def test_reference_is_winter_scaled_to_the_gait_frequency_and_smooth() -> None:
    m = make_model("prosthesis3")
    ref = make_reference(m, 1, (), 0.0)
    assert isinstance(ref, Prosthesis3Reference)
    assert ref.duration_s == 10.0
    assert pytest.approx(2 * math.pi / 5.46) == DEFAULT_STRIDE_S
    t = np.arange(0.0, 2 * DEFAULT_STRIDE_S, 1e-3)
    s = ref.sample_many(t)
    # Periodic with the stride, derivatives consistent with the positions.
    later = ref.sample_many(t + DEFAULT_STRIDE_S)
    assert np.allclose(s.q, later.q, atol=1e-9)
    assert np.allclose(np.gradient(s.q, t, axis=0)[2:-2], s.qd[2:-2], atol=2e-3)
    assert np.allclose(np.gradient(s.qd, t, axis=0)[2:-2], s.qdd[2:-2], rtol=0, atol=0.2)
    # Knee flexes 0-65 deg, thigh swings about the vertical, hip drops a few cm.
    assert -2.0 < np.degrees(s.q[:, 2]).min() < 5.0 < 60.0 < np.degrees(s.q[:, 2]).max() < 70.0
    assert 60.0 < np.degrees(s.q[:, 1]).min() < 90.0 < np.degrees(s.q[:, 1]).max() < 105.0
    assert -0.03 < s.q[:, 0].min() < s.q[:, 0].max() < 0.05
    # The foot clears the belt in mid swing.
    tm = m.treadmill  # type: ignore[attr-defined]
    swing = int(0.75 * DEFAULT_STRIDE_S / 1e-3)
    assert tm.ground_reaction(s.q[swing], s.qd[swing]) == (0.0, 0.0)
    with pytest.raises(ParameterError, match="reference_period_s"):
        make_reference(m, 1, (), 10.0)
    with pytest.raises(ParameterError, match="reference_amplitudes_deg"):
        make_reference(m, 1, (5.0,), 0.0)


def _flat_reference(m: Prosthesis3Model) -> Prosthesis3Reference:
    """The older reference: the belt carries the robot's weight all through stance."""
    return Prosthesis3Reference(
        m.params.l2_m,
        m.params.l3_m,
        hip_height_m=m.params.treadmill.standoff_m + m.static_foot_depth_m(),
    )


def _exact_walk(duration_s: float) -> PlantConfig:
    """A prosthesis3 walk at the paper's 20 kHz from the reference, with exact sensors."""
    return PlantConfig(
        model="prosthesis3",
        control_period_s=5e-5,
        duration_s=duration_s,
        initial_offset_std_rad=0.0,
        sensor_noise_std_rad=0.0,
    )


def test_the_belt_carries_winters_ground_reaction_until_the_push_off() -> None:
    m = make_model("prosthesis3")
    assert isinstance(m, Prosthesis3Model)
    ref = make_reference(m, 1, (), 0.0)
    winter = load_winter()
    weight = 9.81 * (m.params.m1_kg + m.params.m2_kg + m.params.m3_kg)
    s = ref.sample_many(winter.pct / 100.0 * DEFAULT_STRIDE_S)
    grf = np.array([m.treadmill.ground_reaction(q, qd)[1] for q, qd in zip(s.q, s.qd, strict=True)])
    early = winter.pct <= 36.0  # heel strike to mid stance: the robot's leg carries the hip
    assert np.abs(grf[early] / weight - winter.columns["GRF_y_r_mean"][early]).max() < 0.015
    assert grf.max() / weight == pytest.approx(1.1, abs=0.01)  # the first hump
    # From the push-off on the robot's foot unloads early: no ankle (documented).
    assert np.all(grf[winter.pct >= 50.0] == 0.0)
    # The older flat load: the robot's weight all through the stance.
    flat = _flat_reference(m)
    f = flat.sample_many(np.array([0.3 * DEFAULT_STRIDE_S]))
    assert m.treadmill.ground_reaction(f.q[0], f.qd[0])[1] == pytest.approx(weight, rel=0.01)
    with pytest.raises(ParameterError, match="hip_mode"):
        Prosthesis3Reference(0.4, 0.5, hip_mode="nope")
    with pytest.raises(ParameterError, match="depth_per_bw_m"):
        Prosthesis3Reference(0.4, 0.5, hip_mode="grf")


def test_tracking_budget_predicts_what_a_tracking_knee_costs() -> None:
    """Inverse dynamics along the reference bounds every knee that tracks it (see the docs)."""
    from exo_controllers.settings import IMPEDANCE_PRESETS
    from exo_sim.prosthesis_batch import simulate_many

    m = make_model("prosthesis3")
    assert isinstance(m, Prosthesis3Model)
    grf = make_reference(m, 1, (), 0.0)
    flat = _flat_reference(m)
    on_grf = tracking_budget(m, grf, 0.0, 10.0, 100001)
    on_flat = tracking_budget(m, flat, 0.0, 10.0, 100001)
    # Winter's load: the stance costs less, the swing still absorbs.
    assert on_grf.capacitor_j == pytest.approx(-84.6, abs=0.5)
    assert on_flat.capacitor_j == pytest.approx(-338.3, abs=0.5)
    assert on_grf.swing_work_j < 0.0 < on_grf.stance_work_j < on_flat.stance_work_j
    assert on_grf.capacitor_j == pytest.approx(-(on_grf.knee_work_j + on_grf.copper_loss_j))
    # P1 tracks to 0.3 mrad, and its simulated walk costs what the budget says.
    (p1,) = simulate_many(_exact_walk(10.0), [IMPEDANCE_PRESETS["p1"]])
    assert p1.f1_knee_rms_rad < 5e-4
    assert p1.energy_change_j == pytest.approx(on_grf.capacitor_j, abs=1.0)
    assert p1.knee_drive_work_j == pytest.approx(on_grf.knee_work_j, abs=1.0)


def test_mass_scale_and_params_validation() -> None:
    base = Prosthesis3Params()
    heavy = base.scaled(1.1)
    assert heavy.m1_kg == pytest.approx(1.1 * base.m1_kg)
    with pytest.raises(ParameterError, match="m2_kg"):
        replace(base, m2_kg=-1.0)
    with pytest.raises(ParameterError, match="subject_height_m"):
        make_model("prosthesis3", subject_height_m=1.8, subject_mass_kg=80.0)


def test_a_damping_knee_regenerates() -> None:
    """A knee commanded as a damper c < a^2/R charges the capacitor by int c qd^2 (1 - c R/a^2)."""
    params = Prosthesis3Params(treadmill=TreadmillParams(standoff_m=10.0))  # off the belt
    config = _exact_walk(0.5)
    core = PlantCore(config, model=Prosthesis3Model(params))
    drive = core.model.drive  # type: ignore[attr-defined]
    c = 20.0  # N m s/rad
    weight = 9.81 * (params.m1_kg + params.m2_kg + params.m3_kg)
    start = core.measure().knee_energy.capacitor_j
    expected = 0.0
    while not core.done:
        m = core.measure()
        qd3 = float(m.qd[2])
        core.advance(np.array([-weight, 0.0, (drive.back_emf_damping - c) * qd3]))
        expected += c * qd3**2 * (1 - c / drive.back_emf_damping) * config.control_period_s
    gained = core.measure().knee_energy.capacitor_j - start
    assert gained > 0.1
    assert gained == pytest.approx(expected, rel=0.02)
