"""Feedback-linearized LQR, computed torque, PID and sliding mode laws (Hasan & Dhingra 2022)."""

from __future__ import annotations

import ast
import importlib
import math
from pathlib import Path

import numpy as np
import pytest

from exo_controllers.config import CONTROLLER_NAMES, ControllerConfig, build_law
from exo_controllers.laws.base import TrackingLaw
from exo_controllers.laws.ctc import (
    ComputedTorqueLaw,
    FeedbackLinearizedLaw,
    error_double_integrator,
    sampled_spectral_radius,
)
from exo_controllers.laws.fl_lqr import PAPER_Q_DIAG, PAPER_R_DIAG, FeedbackLinearizedLqr
from exo_controllers.laws.impedance import ImpedanceLaw
from exo_controllers.laws.lqr import lqr_gain
from exo_controllers.laws.pd import PdLaw
from exo_controllers.laws.periodic_lqr import PeriodicLqr
from exo_controllers.laws.pid import PidLaw
from exo_controllers.laws.smc import SlidingModeLaw, sat
from exo_controllers.settings import (
    CTC_DEFAULTS,
    FL_LQR_DEFAULTS,
    PD_DEFAULTS,
    PID_DEFAULTS,
    SMC_DEFAULTS,
)
from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_plant.models import make_model
from exo_plant.references.factory import make_reference
from exo_plant.registry import BUILTIN_MODELS as MODEL_NAMES
from exo_sim.headless import simulate

ROOT = Path(__file__).resolve().parents[1]
MS = 1_000_000  # ns


@pytest.fixture(scope="module")
def ssp4() -> tuple[object, object]:
    model = make_model("ssp4")
    return model, make_reference(model)


# --- fl_lqr -----------------------------------------------------------------------------------


def test_fl_lqr_gains_match_the_double_integrator_closed_form(ssp4: tuple) -> None:
    """Diagonal Q = diag(q1, q2), R = r per joint: kp = sqrt(q1 / r), kd = sqrt(q2 / r + 2 kp)."""
    model, ref = ssp4
    q1 = np.array([1000.0, 50.0, 9.0, 2.0])
    q2 = np.array([10.0, 1.0, 2.0, 0.5])
    r = np.array([1e-2, 0.5, 0.25, 1e-3])
    law = FeedbackLinearizedLqr(model, ref, np.diag(np.r_[q1, q2]), np.diag(r))
    kp = np.sqrt(q1 / r)
    kd = np.sqrt(q2 / r + 2.0 * kp)
    assert np.allclose(law.gain[:, :4], np.diag(kp), rtol=1e-9, atol=1e-9)
    assert np.allclose(law.gain[:, 4:], np.diag(kd), rtol=1e-9, atol=1e-9)


def test_fl_lqr_sign_convention_pushes_toward_the_reference() -> None:
    """e = q_d - q (eq. 64): a joint below its reference gets more acceleration than qdd_d."""
    law = build_law(ControllerConfig.of(controller="fl_lqr"))
    assert isinstance(law, FeedbackLinearizedLqr)
    q0, qd0, _ = law.reference_at(20 * MS)
    qdd0 = law.reference_acc_at(20 * MS)
    below = q0 - np.array([0.01, 0.0, 0.0, 0.0])
    a = law.outer_loop(20 * MS, below, qd0)
    assert a[0] - qdd0[0] == pytest.approx(law.gain[0, 0] * 0.01)
    assert a[0] > qdd0[0]


def test_paper_eq77_weights_and_the_sampled_loop() -> None:
    """Eq. 77 gives kp = 20000, kd = 2010; a 1 ms hold cannot follow that, the defaults can."""
    a, b = error_double_integrator(7)
    k = lqr_gain(a, b, np.diag(PAPER_Q_DIAG), np.diag(PAPER_R_DIAG))
    kp, kd = np.diag(k[:, :7]), np.diag(k[:, 7:])
    assert np.allclose(kp[:6], 20000.0) and kp[6] == pytest.approx(math.sqrt(100.0 / 0.25e-5))
    assert np.allclose(kd[:6], math.sqrt(10.0 / 0.25e-5 + 2 * 20000.0))
    assert sampled_spectral_radius(k, 1e-3) > 1.0  # diverges at the default period
    assert sampled_spectral_radius(k, 5e-4) < 1.0
    for name, weights in FL_LQR_DEFAULTS.items():
        n = len(weights.R)
        a, b = error_double_integrator(n)
        k = lqr_gain(a, b, np.diag(weights.Q), np.diag(weights.R))
        assert sampled_spectral_radius(k, 1e-3) < 1.0, name
    assert FL_LQR_DEFAULTS["leg7"].Q == PAPER_Q_DIAG


def test_paper_r_scale_passes_the_weight_checks(ssp4: tuple) -> None:
    model, ref = ssp4
    law = FeedbackLinearizedLqr(model, ref, np.diag([1000.0] * 4 + [10.0] * 4), 0.25e-5 * np.eye(4))
    assert law.gain[0, 0] == pytest.approx(20000.0)
    with pytest.raises(ParameterError, match=r"'R'.*leading minor 2"):
        FeedbackLinearizedLqr(model, ref, np.eye(8), 1e-6 * np.diag([1.0, -1.0, 1.0, 1.0]))


# --- ctc and the shared feedback-linearized structure -------------------------------------------


def test_reference_acceleration_on_and_off_the_grid(ssp4: tuple) -> None:
    model, ref = ssp4
    table = TrackingLaw(model, ref, control_period_s=0.001)
    direct = TrackingLaw(model, ref)
    for t_ns in (0, 7 * MS, 250 * MS, 7 * MS + 500_000):
        expected = ref.sample(t_ns / 1e9).qdd
        assert np.allclose(table.reference_acc_at(t_ns), expected, rtol=1e-12, atol=1e-9)
        assert np.allclose(direct.reference_acc_at(t_ns), expected, rtol=1e-12, atol=1e-9)
    # The extension keeps the tables of the reference and feedforward as they were.
    q, qd, u0 = table.reference_table
    assert q.shape == qd.shape == u0.shape == table.table._acc_table.shape


@pytest.mark.parametrize("controller", ["ctc", "fl_lqr", "smc"])
def test_model_based_laws_command_the_feedforward_on_the_reference(controller: str) -> None:
    """On the reference state the feedback vanishes and ``ID(q0, qd0, qdd0)`` is exact."""
    law = build_law(ControllerConfig.of(controller=controller))
    assert isinstance(law, TrackingLaw)
    for t_ns in (0, 123 * MS, 123 * MS + 1):  # on the grid and off it
        q0, qd0, u0 = law.reference_at(t_ns)
        assert np.allclose(law.command(t_ns, q0, qd0), u0, rtol=1e-12, atol=1e-9)


def test_ctc_exact_model_error_is_the_zero_order_hold() -> None:
    """No offset, no noise, exact model: what remains is O(dt), from holding the torque."""
    peaks = []
    for dt in (1e-3, 5e-4):
        plant = PlantConfig(
            duration_s=0.3, control_period_s=dt, initial_offset_std_rad=0.0, sensor_noise_std_rad=0
        )
        traj = simulate(plant, ControllerConfig.of(controller="ctc", control_period_s=dt))
        peaks.append(np.abs(traj.q - traj.q_ref).max(axis=0))
    assert peaks[0].max() < 5e-3  # the light swing foot; the other joints < 3e-4
    assert peaks[0][:3].max() < 3e-4
    assert np.allclose(peaks[0] / peaks[1], 2.0, rtol=0.05)  # first order in dt


@pytest.mark.parametrize("controller", ["ctc", "fl_lqr"])
def test_feedback_linearization_returns_a_perturbed_state_to_the_reference(
    controller: str,
) -> None:
    plant = PlantConfig(duration_s=0.3, initial_offset_std_rad=0.02, sensor_noise_std_rad=0.0)
    traj = simulate(plant, ControllerConfig.of(controller=controller))
    err = np.abs(traj.q - traj.q_ref)
    start, end = float(np.linalg.norm(err[0])), float(np.linalg.norm(err[-1]))
    assert start > 0.02
    assert end < 0.1 * start
    assert traj.unanswered == 0


def test_ctc_gains_are_the_diagonal_of_its_gain_matrix(ssp4: tuple) -> None:
    model, ref = ssp4
    law = ComputedTorqueLaw(model, ref, [1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0])
    assert np.array_equal(law.gain, np.hstack((np.diag(law.kp), np.diag(law.kd))))
    assert isinstance(law, FeedbackLinearizedLaw)


# --- pid -----------------------------------------------------------------------------------------


def _pid_run(law: PidLaw, steps: int = 50) -> np.ndarray:
    out = []
    for k in range(steps):
        q0, qd0, _ = law.reference_at(k * MS)
        q = q0 + 0.01 * np.sin(0.3 * k + np.arange(4))
        out.append(law.command(k * MS, q, qd0 - 0.1))
    return np.array(out)


def test_pid_is_stateful_but_deterministic(ssp4: tuple) -> None:
    model, ref = ssp4
    gains = PID_DEFAULTS["ssp4"]
    first = PidLaw(model, ref, gains.kp, gains.ki, gains.kd, control_period_s=0.001)
    second = PidLaw(model, ref, gains.kp, gains.ki, gains.kd, control_period_s=0.001)
    a = _pid_run(first)
    assert np.array_equal(a, _pid_run(second))
    first.reset()
    assert np.array_equal(a, _pid_run(first))
    assert np.array_equal(a, _pid_run(first))  # time going back to 0: a fresh integral


def test_pid_integral_is_the_trapezoid_over_sim_time(ssp4: tuple) -> None:
    model, ref = ssp4
    zeros, ones = [0.0] * 4, [1.0] * 4
    law = PidLaw(model, ref, zeros, ones, zeros)
    assert np.array_equal(law.reference_at(0)[2], np.zeros(4))  # no feedforward, none reported

    def err_at(t_ns: int, e: float) -> np.ndarray:
        q_ref, qd_ref, _ = law.reference_at(t_ns)
        return law.command(t_ns, q_ref - e, qd_ref)

    assert np.allclose(err_at(0, 1.0), 0.0)  # first call: I = 0
    assert np.allclose(err_at(2 * MS, 3.0), 0.5 * 0.002 * (1.0 + 3.0))  # uneven step
    assert np.allclose(err_at(2 * MS, 3.0), 0.004)  # repeated stamp adds nothing
    assert np.allclose(err_at(3 * MS, 3.0), 0.004 + 0.003)
    assert np.allclose(law.integral, 0.007)


def test_pid_anti_windup_and_feedforward(ssp4: tuple) -> None:
    model, ref = ssp4
    zeros, ones = [0.0] * 4, [1.0] * 4
    law = PidLaw(model, ref, zeros, ones, zeros, integral_limit=0.005)
    for k in range(20):
        q0, qd0, _ = law.reference_at(k * MS)
        u = law.command(k * MS, q0 - 1.0, qd0)
    assert np.allclose(u, 0.005) and np.allclose(law.integral, 0.005)
    ff = PidLaw(model, ref, ones, zeros, zeros, feedforward=True)
    q0, qd0, u0 = ff.reference_at(40 * MS)
    assert np.allclose(u0, model.inverse_dynamics(q0, qd0, ref.sample(0.04).qdd))
    assert np.allclose(ff.command(40 * MS, q0 - 0.5, qd0), u0 + 0.5)


# --- smc -----------------------------------------------------------------------------------------


def test_sat_is_linear_inside_the_boundary_layer_and_saturates_outside() -> None:
    x = np.array([-3.0, -1.0, -0.4, 0.0, 0.25, 1.0, 7.0])
    assert np.array_equal(sat(x), [-1.0, -1.0, -0.4, 0.0, 0.25, 1.0, 1.0])


def test_smc_switching_term(ssp4: tuple) -> None:
    model, ref = ssp4
    lam, k, phi = [20.0] * 4, [10.0, 4.0, 2.0, 1.0], [0.1] * 4
    law = SlidingModeLaw(model, ref, lam, k, phi)
    t_ns = 50 * MS
    q0, qd0, _ = law.reference_at(t_ns)
    qdd0 = law.reference_acc_at(t_ns)
    for de in (0.001, 0.05):  # |s| = 20 de: inside (0.02 < 0.1), outside (1.0 > 0.1)
        q = q0 - de  # e = +de, e_dot = 0, s = 20 de
        equivalent = model.inverse_dynamics(q, qd0, qdd0)
        switching = law.command(t_ns, q, qd0) - equivalent
        expected = np.array(k) * min(20.0 * de / 0.1, 1.0)
        assert np.allclose(switching, expected, rtol=1e-9, atol=1e-9)
        assert np.allclose(law.sliding_variable(t_ns, q, qd0), 20.0 * de)


# --- configuration, defaults, validation ---------------------------------------------------------


def test_build_law_dispatches_every_controller() -> None:
    kinds = {
        "lqr": None,
        "pd": PdLaw,
        "fl_lqr": FeedbackLinearizedLqr,
        "pid": PidLaw,
        "ctc": ComputedTorqueLaw,
        "smc": SlidingModeLaw,
        "impedance": ImpedanceLaw,
        "periodic_lqr": PeriodicLqr,
    }
    models = {"impedance": "prosthesis3", "periodic_lqr": "walker9"}
    assert set(CONTROLLER_NAMES) == set(kinds)
    for name, kind in kinds.items():
        model = models.get(name, "ssp4")
        if kind is not None:
            law = build_law(ControllerConfig.of(controller=name, model=model))
            assert type(law) is kind


def test_defaults_cover_ssp4_and_leg7_with_one_value_per_joint() -> None:
    sizes = {"ssp4": 4, "leg7": 7}
    for table in (PD_DEFAULTS, CTC_DEFAULTS, PID_DEFAULTS, SMC_DEFAULTS):
        for model, n in sizes.items():
            assert all(len(v) == n and min(v) >= 0.0 for v in table[model]), model
    for model, n in sizes.items():
        assert len(FL_LQR_DEFAULTS[model].Q) == 2 * n and len(FL_LQR_DEFAULTS[model].R) == n
    for name in ("fl_lqr", "pid", "ctc", "smc", "pd"):  # every fully actuated model builds
        for model in MODEL_NAMES:
            if model == "prosthesis3":
                with pytest.raises(ParameterError, match="impedance"):
                    build_law(ControllerConfig.of(controller=name, model=model))
                continue
            if model == "walker9" and name != "pd":
                with pytest.raises(ParameterError, match="fully actuated"):
                    build_law(ControllerConfig.of(controller=name, model=model))
                continue
            law = build_law(ControllerConfig.of(controller=name, model=model))
            q0, qd0, _ = law.reference_at(0)
            assert np.all(np.isfinite(law.command(0, q0, qd0)))


def test_from_mapping_accepts_the_new_keys() -> None:
    pid = ControllerConfig.from_mapping(
        {"controller": "pid", "ki": [1, 2.5, 3, 4], "integral_limit": "inf", "feedforward": True}
    ).settings
    smc = ControllerConfig.from_mapping(
        {
            "controller": "smc",
            "lam": [10, 10, 10, 10],
            "k_smc": [1.0, 1.0, 1.0, 1.0],
            "boundary_layer": [0.1, 0.1, 0.1, 0.1],
        }
    ).settings
    assert pid.ki == (1.0, 2.5, 3.0, 4.0) and smc.lam == (10.0,) * 4
    assert pid.integral_limit == math.inf and pid.feedforward is True
    pid_only = {"controller": "pid", "feedforward": False}
    assert ControllerConfig.from_mapping(pid_only).settings.feedforward is False
    assert ControllerConfig.of("pid", integral_limit=2).settings.integral_limit == 2.0


@pytest.mark.parametrize(
    "values, name",
    [
        ({"controller": "ctc", "kp": (-1.0, 1.0, 1.0, 1.0)}, "kp"),
        ({"controller": "ctc", "kd": (1.0, 1.0, 1.0)}, "kd"),
        ({"controller": "pid", "ki": (1.0, -1.0, 1.0, 1.0)}, "ki"),
        ({"controller": "pid", "ki": (1.0,) * 5}, "ki"),
        ({"controller": "pid", "kp": (math.nan, 1.0, 1.0, 1.0)}, "kp"),
        ({"controller": "pid", "integral_limit": 0.0}, "integral_limit"),
        ({"controller": "pid", "integral_limit": -1.0}, "integral_limit"),
        ({"controller": "pid", "integral_limit": math.nan}, "integral_limit"),
        ({"controller": "pid", "feedforward": "yes"}, "feedforward"),
        ({"controller": "smc", "boundary_layer": (0.1, 0.0, 0.1, 0.1)}, "boundary_layer"),
        ({"controller": "smc", "boundary_layer": (0.1, -0.1, 0.1, 0.1)}, "boundary_layer"),
        ({"controller": "smc", "boundary_layer": (0.1,) * 3}, "boundary_layer"),
        ({"controller": "smc", "lam": (20.0, 20.0, 0.0, 20.0)}, "lam"),
        ({"controller": "smc", "k_smc": (1.0, 1.0, 1.0, -1.0)}, "k_smc"),
        ({"controller": "smc", "k_smc": (1.0,) * 2}, "k_smc"),
        ({"controller": "fl_lqr", "Q": (1.0,) * 5}, "Q"),
        ({"controller": "fl_lqr", "R": (1.0, 1.0, -1.0, 1.0)}, "R"),
        ({"controller": "fl_lqr", "Q": (1.0,) * 7 + (-1.0,)}, "Q"),
    ],
)
def test_invalid_parameters_are_named(values: dict[str, object], name: str) -> None:
    with pytest.raises(ParameterError, match=f"'{name}'") as info:
        build_law(ControllerConfig.from_mapping(values))
    assert info.value.name == name


def test_laws_reject_bad_gains_when_built_directly(ssp4: tuple) -> None:
    model, ref = ssp4
    ok = [1.0] * 4
    with pytest.raises(ParameterError, match="'kd'"):
        ComputedTorqueLaw(model, ref, ok, [1.0, -1.0, 1.0, 1.0])
    with pytest.raises(ParameterError, match="'boundary_layer'"):
        SlidingModeLaw(model, ref, ok, ok, [1.0, 1.0, 1.0, 0.0])
    with pytest.raises(ParameterError, match="'integral_limit'"):
        PidLaw(model, ref, ok, ok, ok, integral_limit=0.0)
    with pytest.raises(ParameterError, match="'K'"):
        FeedbackLinearizedLaw(model, ref, np.zeros((4, 4)))


# --- nodes ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["fl_lqr", "pid", "ctc", "smc"])
def test_executables_are_importable_and_registered(name: str) -> None:
    module = importlib.import_module(f"exo_controllers.nodes.{name}_node")
    assert callable(module.main)
    setup = (ROOT / "ros_ws/src/exo_controllers/setup.py").read_text()
    entries = [
        node.value
        for node in ast.walk(ast.parse(setup))
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and "=" in node.value
    ]
    # Started through exo_core.launcher, which imports the node's module under its handlers.
    assert f"{name} = exo_controllers.executables:{name}" in entries
    executables = (ROOT / "ros_ws/src/exo_controllers/exo_controllers/executables.py").read_text()
    assert f'{name} = executable("{name}", "exo_controllers.nodes.{name}_node:main")' in executables
