"""The passivity-based tracking/impedance law (Khademi et al. 2018, eqs 5, 7-17) and its scores."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from exo_bag.reader import read_messages
from exo_bringup.cli import main
from exo_bringup.graph import run_graph
from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.impedance import (
    ImpedanceLaw,
    ImpedanceParams,
    PeriodicProfile,
    compensator_gains,
)
from exo_controllers.settings import IMPEDANCE_PRESETS
from exo_core.errors import ParameterError, ScoringError
from exo_core.records import RunData
from exo_plant.config import PlantConfig
from exo_scoring.prosthesis import (
    ProsthesisSeries,
    link_efforts,
    score_prosthesis,
    series_from_bag,
    series_from_trajectory,
)
from exo_sim.headless import simulate

DT = 5e-5


def _configs(
    duration: float, preset: str = "high", **plant: object
) -> tuple[PlantConfig, ControllerConfig]:
    return (
        PlantConfig(
            model="prosthesis3",
            control_period_s=DT,
            duration_s=duration,
            initial_offset_std_rad=0.0,
            sensor_noise_std_rad=0.0,
            **plant,  # type: ignore[arg-type]
        ),
        ControllerConfig.of(
            controller="impedance",
            model="prosthesis3",
            control_period_s=DT,
            impedance_preset=preset,
        ),
    )


def _law(preset: str = "high", period: float = DT) -> ImpedanceLaw:
    law = build_law(
        ControllerConfig.of(
            controller="impedance",
            model="prosthesis3",
            control_period_s=period,
            impedance_preset=preset,
        )
    )
    assert isinstance(law, ImpedanceLaw)
    return law


def test_eq17_makes_the_compensator_the_target_impedance() -> None:
    """With z and z' of eqs 14-15, eq. 8's residual is minus eq. 7's: they hold together."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        inertia, b, k = rng.uniform(0.1, 50), rng.uniform(1, 7000), rng.uniform(1, 6e4)
        lam, a = rng.uniform(1, 4000), -rng.uniform(1, 50)
        e, ed, edd, t_ic = rng.normal(size=4)
        f_r, kd, kp, kf = compensator_gains(inertia, b, k, lam, a)
        assert f_r == pytest.approx(1 / inertia) and kf == 1.0
        z = -(ed + lam * e) / f_r
        zd = -(edd + lam * ed) / f_r
        residual = zd - (a * z + kp * e + kd * ed + kf * t_ic)
        target = inertia * edd + b * ed + k * e + t_ic
        assert residual == pytest.approx(-target, rel=1e-9, abs=1e-6)


def test_on_the_reference_without_force_the_law_is_inverse_dynamics_plus_back_emf() -> None:
    law = _law()
    robot = law.robot
    for t_ns in (0, 123 * 50_000, 9_000 * 50_000):
        law.reset()
        q0, qd0, _ = law.reference_at(t_ns)
        qdd0 = law.reference_acc_at(t_ns)
        law.set_ground_reaction(0.0, 0.0)
        u = law.command(t_ns, q0, qd0)
        expected = robot.inverse_dynamics(q0, qd0, qdd0)
        expected[2] += robot.drive.back_emf_damping * qd0[2]
        assert np.allclose(u, expected, atol=1e-8)
        # The measured belt force enters as T_e (eq. 9).
        law.reset()
        law.set_ground_reaction(30.0, 400.0)
        u_f = law.command(t_ns, q0, qd0)
        # With z = 0 it enters twice: eq. 9's + T_e, and through z' (eq. 8, k_f = 1) into a3.
        t_e = robot.treadmill.external_torques(q0, 30.0, 400.0)
        f_r = 1.0 / law.params.inertia[0]
        expected_change = t_e - robot.mass_matrix(q0)[:, 2] * f_r * t_e[2]
        assert np.allclose(u_f - u, expected_change, atol=1e-8)


def test_compensator_integrates_exactly_and_resets() -> None:
    law = _law()
    q0, qd0, _ = law.reference_at(0)
    law.set_ground_reaction(0.0, 100.0)  # a knee torque T_IC drives z
    law.command(0, q0, qd0)
    w = law._z_input
    assert w != 0.0
    law.command(50_000, q0, qd0)
    a = law.params.compensator_a
    assert law.z == pytest.approx((math.exp(a * DT) - 1) / a * w, rel=1e-12)
    z = law.z
    law.command(50_000, q0, qd0)  # the same stamp again: no time has passed
    assert law.z == z
    law.reset()
    assert law.z == 0.0


def test_periodic_spline_passes_through_its_knots() -> None:
    knots = [1.0, 2.0, 5.0, 3.0, 2.0, 1.5, 1.0, 4.0, 2.0, 1.2]
    profile = PeriodicProfile(knots, 1.2)
    t = np.arange(10) * 0.12
    assert np.allclose(profile.many(t), knots)
    assert profile(0.05) == pytest.approx(profile(1.25))
    h = 1e-6
    slope_end = (profile(1.2 - h) - profile(1.2 - 2 * h)) / h
    slope_start = (profile(h) - profile(0.0)) / h
    assert slope_end == pytest.approx(slope_start, abs=1e-3)
    assert PeriodicProfile([3.0], 1.0)(0.7) == 3.0


def test_bad_parameters_are_refused_by_name_and_odd_ones_warned() -> None:
    with pytest.raises(ParameterError, match="inertia"):
        ImpedanceParams((0.0,), (1.0,), (1.0,), lam_ic=1.0, k_ic=1.0)
    with pytest.raises(ParameterError, match="damping"):
        ImpedanceParams((1.0,), (-5.0,), (1.0,), lam_ic=1.0, k_ic=1.0)
    with pytest.raises(ParameterError, match="stiffness"):
        ImpedanceParams((1.0,), (1.0,), (1.0, 2.0), lam_ic=1.0, k_ic=1.0)
    with pytest.raises(ParameterError, match="k_ic"):
        ImpedanceParams((1.0,), (1.0,), (1.0,), lam_ic=1.0, k_ic=0.0)
    with pytest.raises(ParameterError, match="impedance_preset"):
        ControllerConfig.of(controller="impedance", model="prosthesis3", impedance_preset="medium")
    with pytest.raises(ParameterError, match="controller"):
        build_law(ControllerConfig.of(controller="impedance", model="ssp4"))
    odd = ImpedanceParams((100.0,), (1.0,), (1.0,), lam_ic=1.0, k_ic=1.0)
    assert any("inertia" in w and "Table III" in w for w in odd.outside_search_domain())
    assert IMPEDANCE_PRESETS["p1"].outside_search_domain() == []
    assert any("chatters" in w for w in _law("high", 1e-3).warnings())
    assert _law("high", DT).warnings() == []


def test_presets_trade_knee_tracking_against_energy() -> None:
    """One stride: the stiff knee (Table V P1) tracks closer and drains; ``low`` charges."""
    scores = {}
    for preset in ("high", "low"):
        plant, ctrl = _configs(1.15, preset)
        traj = simulate(plant, ctrl)
        scores[preset] = score_prosthesis(series_from_trajectory(traj))
        assert traj.stats["drive_limited"] == 0
    high, low = scores["high"], scores["low"]
    for sc in (high, low):  # eq. 19 from the samples: work + loss = -dE
        gross = abs(sc.knee_drive_work_j) + sc.resistive_loss_j
        assert sc.knee_drive_work_j + sc.resistive_loss_j == pytest.approx(
            -sc.energy_change_j, abs=2e-3 * gross
        )
    assert high.f1_knee_rms_rad < 0.2 * low.f1_knee_rms_rad
    assert high.energy_change_j < 0.0 < low.energy_change_j
    assert high.r3_max < 1.0 and high.r3_saturated_share == 0.0


def test_scores_by_hand() -> None:
    t = np.linspace(0.0, 2.3, 5)
    series = ProsthesisSeries(
        t_s=t,
        knee_rad=np.array([0.0, 0.1, math.radians(-5.0), 0.0, 0.0]),
        knee_ref_rad=np.zeros(5),
        capacitor_v=np.array([20.0, 19.0, 14.0, 16.0, 18.0]),
        capacitor_j=0.5 * 500 * np.array([20.0, 19.0, 14.0, 16.0, 18.0]) ** 2,
        knee_command_n_m=np.array([0.0, 600.0, 300.0, -700.0, math.nan]),
        knee_rate_rad_s=np.zeros(5),
        knee_effort_n_m=np.array([0.0, 30.0, 30.0, 30.0, 30.0]),
    )
    s = score_prosthesis(series, v_threshold_v=15.0, stride_s=1.15)
    assert s.f1_knee_rms_rad == pytest.approx(math.sqrt((0.01 + math.radians(5) ** 2) / 5))
    assert s.energy_change_j == pytest.approx(0.5 * 500 * (18**2 - 20**2))
    assert s.energy_per_stride_j == pytest.approx(s.energy_change_j / 2)
    assert s.phi_voltage_penalty == pytest.approx(1000.0)
    g = (math.radians(5.0) - math.radians(2.3)) ** 1.5
    assert 0.01 < g <= 0.02
    assert s.f3_hyperextension == pytest.approx(3 * g)  # G in (T1, T2] = (0.01, 0.02]: R2 = 3
    # r3 = u R / (a V): 600 * 0.1 / (3 * 19) > 1; 300 * 0.1 / (3 * 14) < 1; 700 / 16 > 1.
    assert s.r3_saturated_share == pytest.approx(0.5)
    assert s.r3_max == 1.0
    # A knee held still by 30 N m: no work, a loss of R (30 / a)^2 over 2.3 s.
    assert s.knee_drive_work_j == 0.0
    assert s.resistive_loss_j == pytest.approx(0.1 * (30.0 / 3.0) ** 2 * 2.3)


def test_graph_equals_headless_and_the_bag_scores_alike(tmp_path: Path) -> None:
    plant, ctrl = _configs(0.02)
    traj = simulate(plant, ctrl)
    bag = tmp_path / "p3.mcap"
    result = run_graph(plant, ctrl, bag)
    assert result.steps == len(traj.t_ns) - 1 and not result.faults
    from_bag = series_from_bag(bag)
    from_sim = series_from_trajectory(traj)
    assert np.array_equal(from_bag.knee_rad, from_sim.knee_rad)
    # BatteryState's fields are float32: volts to ~1e-6 V, energy to ~0.01 J of 100 kJ.
    assert np.allclose(from_bag.capacitor_v, from_sim.capacitor_v, rtol=2e-7, atol=0)
    assert np.allclose(from_bag.capacitor_j, from_sim.capacitor_j, rtol=0, atol=0.05)
    a, b = score_prosthesis(from_bag), score_prosthesis(from_sim)
    assert a.f1_knee_rms_rad == b.f1_knee_rms_rad and a.f3_hyperextension == b.f3_hyperextension
    assert a.energy_change_j == pytest.approx(b.energy_change_j, abs=0.05)
    assert a.r3_max == pytest.approx(b.r3_max, rel=1e-5)
    kinds = {m.topic: m.type_name for m in read_messages(bag)}
    assert kinds["/ground_reaction"] == "geometry_msgs/msg/WrenchStamped"
    assert kinds["/capacitor"] == "sensor_msgs/msg/BatteryState"


def test_discharged_capacitor_is_reported_on_diagnostics(tmp_path: Path) -> None:
    plant, ctrl = _configs(0.005, capacitor_initial_v=0.2)
    bag = tmp_path / "flat.mcap"
    run_graph(plant, ctrl, bag)
    statuses = [
        s
        for m in read_messages(bag)
        if m.topic == "/diagnostics"
        for s in m.msg.status
        if s.name == "plant/knee_backup"
    ]
    assert len(statuses) == 1 and "backup" in statuses[0].message


def test_cli_sim_presets_files_and_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = ["sim", "--model", "prosthesis3", "--duration", "0.01", "--json"]
    assert main([*base, "--impedance", "low"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["controller"] == "impedance"
    assert set(report["prosthesis"]) >= {"f1_knee_rms_rad", "f2_final_energy_j", "r3_max"}
    params = tmp_path / "knee.yaml"
    params.write_text("inertia: [2.0]\ndamping: [100.0]\nstiffness: [3000.0]\n")
    assert main([*base, "--impedance", str(params)]) == 0
    capsys.readouterr()
    params.write_text("impedance:\n  ros__parameters:\n    inertia: [0.0]\n")
    assert main([*base, "--impedance", str(params)]) == 2
    assert "inertia" in capsys.readouterr().err
    assert main([*base, "--impedance", "medium"]) == 2
    assert "preset" in capsys.readouterr().err
    plot = tmp_path / "p.png"
    assert main(["sim", "--model", "prosthesis3", "--duration", "0.01", "--plot", str(plot)]) == 0
    assert plot.stat().st_size > 1000


def test_the_knee_row_is_the_torque_on_the_link() -> None:
    """The plant's knee effort is the drive input u3; the link feels u3 - (a^2/R) qd3."""
    t = np.array([0.0, 0.1, 0.2])
    qd = np.array([[0.0, 0.0, 2.0], [0.0, 0.0, -6.0], [0.0, 0.0, 1.0]])
    effort = np.array([[0.0, 0.0, 0.0], [5.0, 1.0, -530.0], [5.0, 1.0, 100.0]])
    run = RunData(
        t_s=t,
        joint_names=("hip_vertical", "thigh", "knee"),
        q=np.zeros((3, 3)),
        qd=qd,
        effort=effort,
        q_ref=np.zeros((3, 3)),
        qd_ref=np.zeros((3, 3)),
        steps_total=3,
        steps_late=0,
        steps_unanswered=0,
    )
    linked = link_efforts(run)
    damping = 0.06 * 50 * 0.06 * 50 / 0.1  # a^2 / R of Table I: 90 N m s
    assert linked.effort[:, 2].tolist() == pytest.approx([0.0, -530.0 + 6.0 * damping, 10.0])
    assert np.array_equal(linked.effort[:, :2], effort[:, :2])  # driven directly: unchanged
    assert run.effort[1, 2] == -530.0  # the input is not modified
    with pytest.raises(ScoringError, match="knee"):
        link_efforts(replace(run, joint_names=("a", "b", "c")))
