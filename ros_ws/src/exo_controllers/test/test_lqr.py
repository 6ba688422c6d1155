"""LQR against closed-form cases, weight checks, and the gain schedule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig, build_law, controller_keys, shared_keys
from exo_controllers.laws.lqr import GainScheduledLqr, lqr_gain, validate_weights, weight_matrix
from exo_core.errors import ParameterError


def test_scalar_lqr_closed_form() -> None:
    """xdot = u: S = sqrt(Q R), K = S / R."""
    q, r = 4.0, 0.25
    k = lqr_gain(np.zeros((1, 1)), np.ones((1, 1)), np.array([[q]]), np.array([[r]]))
    assert k[0, 0] == pytest.approx(math.sqrt(q * r) / r)


def test_double_integrator_closed_form() -> None:
    """xddot = u with Q = diag(q1, q2), R = r: K = [sqrt(q1/r), sqrt(q2/r + 2 sqrt(q1/r))]."""
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    q1, q2, r = 9.0, 2.0, 0.5
    k = lqr_gain(a, b, np.diag([q1, q2]), np.array([[r]]))
    kp = math.sqrt(q1 / r)
    assert k[0, 0] == pytest.approx(kp)
    assert k[0, 1] == pytest.approx(math.sqrt(q2 / r + 2 * kp))


def test_weight_matrix_layouts() -> None:
    x = [0.506, 0.002, 1.441, 1.692, 0.22, 0.004, 0.099, 9.999, 2.769, 9.272]  # paper eq. 23
    r = weight_matrix("R", x, 4)
    assert r[0, 3] == r[3, 0] == 1.692
    assert r[2, 2] == 9.999 and r[2, 3] == 2.769 and r[3, 3] == 9.272
    assert np.array_equal(weight_matrix("R", [1, 2, 3, 4], 4), np.diag([1.0, 2, 3, 4]))
    assert np.array_equal(weight_matrix("R", np.eye(4).ravel().tolist(), 4), np.eye(4))
    with pytest.raises(ParameterError, match=r"'R'.*entries"):
        weight_matrix("R", [1.0, 2.0], 4)
    with pytest.raises(ParameterError, match="symmetric"):
        weight_matrix("R", [1, 1, 0, 1], 2)


def test_r_not_positive_definite_names_the_leading_minor() -> None:
    r = np.array([[1.0, 2.0], [2.0, 1.0]])  # minor 2 = -3
    with pytest.raises(ParameterError, match=r"leading minor 2 = -3"):
        validate_weights(np.eye(2), r)
    with pytest.raises(ParameterError, match="leading minor 1"):
        validate_weights(np.eye(2), np.diag([-1.0, 1.0]))


def test_q_semidefinite_checked_on_all_principal_minors() -> None:
    validate_weights(np.diag([1.0, 0.0]), np.eye(1))  # PSD with a zero is fine
    q = np.array([[0.0, 0.0], [0.0, -1.0]])  # leading minors 0, 0 but not PSD
    with pytest.raises(ParameterError, match=r"principal minor \[1\]"):
        validate_weights(q, np.eye(1))


def test_paper_r_from_table_ii_is_accepted() -> None:
    law = build_law(
        ControllerConfig.of(R=(0.506, 0.002, 1.441, 1.692, 0.22, 0.004, 0.099, 9.999, 2.769, 9.272))
    )
    assert isinstance(law, GainScheduledLqr)


def test_gain_schedule_interpolates_between_nodes() -> None:
    law = build_law(ControllerConfig.of(nodes=11))
    assert isinstance(law, GainScheduledLqr)
    t = law.node_times_s
    mid = round(0.5 * (t[3] + t[4]) * 1e9)
    assert np.allclose(law.gain_at(mid), 0.5 * (law.gains[3] + law.gains[4]), atol=1e-6)
    assert np.allclose(law.gain_at(0), law.gains[0])


def test_lqr_closed_loop_is_stable_at_each_node() -> None:
    law = build_law(ControllerConfig.of(nodes=5))
    assert isinstance(law, GainScheduledLqr)
    for t, k in zip(law.node_times_s, law.gains, strict=True):
        s = law.reference.sample(float(t))
        u0 = law.model.inverse_dynamics(s.q, s.qd, s.qdd)
        a, b = law.model.linearize(s.q, s.qd, u0)
        assert np.linalg.eigvals(a - b @ k).real.max() < 0.0


def test_invalid_controller_parameters() -> None:
    with pytest.raises(ParameterError, match="'controller'"):
        ControllerConfig.of(controller="mpc")
    with pytest.raises(ParameterError, match="'kp'"):
        build_law(ControllerConfig.of(controller="pd", kp=(-1.0, 1.0, 1.0, 1.0)))
    with pytest.raises(ParameterError, match="'nodes'"):
        build_law(ControllerConfig.of(nodes=1))
    with pytest.raises(ParameterError, match="'R'"):
        build_law(ControllerConfig.of(R=(1.0, 1.0, -1.0, 1.0)))
    nearest = r"\(did you mean 'gait'\?\)"
    with pytest.raises(ParameterError, match=rf"unknown lqr parameter {nearest}; known: Q, R"):
        ControllerConfig.from_mapping({"gain": 3})


def test_each_law_takes_its_own_settings() -> None:
    """Another law's key is refused by name; a settings object of another law's type too."""
    with pytest.raises(ParameterError, match=r"'kp'.*unknown lqr parameter"):
        ControllerConfig.of("lqr", kp=(1.0,) * 4)
    with pytest.raises(ParameterError, match=r"'nodes'.*unknown pid parameter"):
        ControllerConfig.of("pid", nodes=10)
    pd = ControllerConfig.of("pd", kp=(1.0,) * 4, kd=(0.1,) * 4)
    assert type(pd.settings).__name__ == "PdSettings" and pd.settings.kp == (1.0,) * 4
    with pytest.raises(ParameterError, match="lqr takes LqrSettings"):
        ControllerConfig(controller="lqr", settings=pd.settings)
    assert pd.with_settings(kp=(2.0,) * 4).settings.kp == (2.0,) * 4
    assert controller_keys("ctc") == (*shared_keys(), "kp", "kd")


def test_tabulated_law_equals_direct_evaluation() -> None:
    """The start-up tables (one vectorized evaluation) give what per-step evaluation gives."""
    from exo_plant.models import make_model
    from exo_plant.references.factory import make_reference

    model = make_model("ssp4")
    ref = make_reference(model)
    q_w, r_w = np.eye(8), np.eye(4)
    direct = GainScheduledLqr(model, ref, q_w, r_w, 20)
    table = GainScheduledLqr(model, ref, q_w, r_w, 20, control_period_s=0.001)
    rng = np.random.default_rng(0)
    for k in (0, 1, 17, 200, 393):
        t_ns = k * 1_000_000
        assert table.grid_index(t_ns) == k
        q0, qd0, _ = direct.reference_at(t_ns)
        q, qd = q0 + rng.normal(0, 0.01, 4), qd0 + rng.normal(0, 0.1, 4)
        assert np.allclose(table.command(t_ns, q, qd), direct.command(t_ns, q, qd), atol=1e-9)
    assert table.grid_index(1_500_000) == -1  # off the grid: evaluated directly


def test_schur_care_matches_scipy_on_the_schedule() -> None:
    import scipy.linalg

    from exo_controllers.laws.lqr import care

    law = build_law(ControllerConfig.of(nodes=6))
    assert isinstance(law, GainScheduledLqr)
    r = weight_matrix("R", [0.506, 0.002, 1.441, 1.692, 0.22, 0.004, 0.099, 9.999, 2.769, 9.272], 4)
    for t in law.node_times_s:
        s = law.reference.sample(float(t))
        a, b = law.model.linearize(s.q, s.qd, law.model.inverse_dynamics(s.q, s.qd, s.qdd))
        for r_w in (np.eye(4), r):
            ours = care(a, b, np.eye(8), r_w)
            ref = scipy.linalg.solve_continuous_are(a, b, np.eye(8), r_w)
            assert np.abs(ours - ref).max() <= 1e-6 * np.abs(ref).max()


def test_a_reweighted_law_equals_one_built_with_those_weights() -> None:
    r = (5.0, 0.0, 2.0, 0.0, 10.0, 0.0, 2.0, 5.0, 0.0, 10.0)  # eq. 20's 10 numbers
    built = build_law(ControllerConfig.of(R=r))
    template = build_law(ControllerConfig.of())
    assert isinstance(built, GainScheduledLqr) and isinstance(template, GainScheduledLqr)
    law = template.reweighted(template.q_weight, weight_matrix("R", r, 4))
    np.testing.assert_array_equal(law.gains, built.gains)
    np.testing.assert_array_equal(law.gain_table, built.gain_table)
    q, qd = np.array([0.1, -0.2, 0.3, 0.0]), np.array([0.5, 0.0, -0.1, 0.2])
    np.testing.assert_array_equal(law.command(1_000_000, q, qd), built.command(1_000_000, q, qd))
    assert not np.array_equal(template.gains, law.gains)  # the template keeps its own weights
    with pytest.raises(ParameterError, match="R"):
        template.reweighted(template.q_weight, -np.eye(4))
