"""The ssp4 model against independent checks: hand computations, energy, finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exo_core.errors import ParameterError
from exo_plant.integrators import rk4_step
from exo_plant.models import make_model
from exo_plant.models.ssp4 import Ssp4Model, Ssp4Params

RNG = np.random.default_rng(1234)
STATES = [(RNG.normal(0, 0.5, 4) + np.array([0, 0, 0, 1.5]), RNG.normal(0, 2, 4)) for _ in range(5)]


def test_mass_matrix_symmetric_positive_definite() -> None:
    m = make_model("ssp4")
    for q, _ in STATES:
        h = m.mass_matrix(q)
        assert np.allclose(h, h.T, atol=1e-14)
        assert np.linalg.eigvalsh(h).min() > 0.0


def test_gravity_torque_matches_hand_computation() -> None:
    """At rest, u = dV/dq. Stance leg: V = g cos(phi) * sum(m_i h_i) with the swing leg hanging."""
    p = Ssp4Params()
    m = Ssp4Model(p)
    phi = 0.2
    q = np.array([phi, 0.0, 0.0, math.pi / 2])  # swing leg vertical, foot horizontal
    u = m.inverse_dynamics(q, np.zeros(4), np.zeros(4))
    leg = p.l_shank_m + p.l_thigh_m
    moment = (
        p.m_shank_kg * p.l_shank_m / 2
        + p.m_thigh_kg * (p.l_shank_m + p.l_thigh_m / 2)
        + (p.m_upper_body_kg + p.m_thigh_kg + p.m_shank_kg + p.m_foot_kg) * leg
    )
    assert u[0] == pytest.approx(-p.gravity_m_s2 * math.sin(phi) * moment, rel=1e-12)
    assert u[1] == pytest.approx(0.0, abs=1e-12)
    assert u[2] == pytest.approx(0.0, abs=1e-12)
    # Horizontal foot: its weight acts l_foot/2 in front of the ankle.
    assert u[3] == pytest.approx(p.m_foot_kg * p.gravity_m_s2 * p.l_foot_m / 2, rel=1e-12)


def test_forward_and_inverse_dynamics_agree() -> None:
    m = make_model("ssp4")
    for q, qd in STATES:
        u = RNG.normal(0, 20, 4)
        qdd = m.acceleration(q, qd, u)
        assert np.allclose(m.inverse_dynamics(q, qd, qdd), u, atol=1e-10)
        h = m.mass_matrix(q)
        assert np.allclose(h @ qdd + m.inverse_dynamics(q, qd, np.zeros(4)), u, atol=1e-10)


def test_fast_rhs_equals_acceleration() -> None:
    m = make_model("ssp4")
    for q, qd in STATES:
        u = RNG.normal(0, 20, 4)
        for fx in (0.0, 35.0):
            x = m.internal_state(q, qd)
            xdot = m.rhs(u, fx)(x)
            q2, qd2 = m.generalized_state(x)
            assert np.allclose(q2, q, atol=1e-14) and np.allclose(qd2, qd, atol=1e-14)
            _, qdd = m.generalized_state(np.concatenate((np.zeros(4), xdot[4:])))
            assert np.allclose(qdd, m.acceleration(q, qd, u, fx), atol=1e-10)


def test_linearization_matches_finite_differences() -> None:
    m = make_model("ssp4")
    q, qd = STATES[0]
    u = np.array([5.0, -3.0, 2.0, 0.5])
    a, b = m.linearize(q, qd, u)
    x = np.concatenate((q, qd))

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.concatenate((x[4:], m.acceleration(x[:4], x[4:], u)))

    eps = 1e-6
    a_fd = np.column_stack([(f(x + eps * e, u) - f(x - eps * e, u)) / (2 * eps) for e in np.eye(8)])
    b_fd = np.column_stack([(f(x, u + eps * e) - f(x, u - eps * e)) / (2 * eps) for e in np.eye(4)])
    assert np.allclose(a, a_fd, rtol=1e-6, atol=1e-6)
    assert np.allclose(b, b_fd, rtol=1e-6, atol=1e-8)


def test_energy_conserved_without_damping_or_torque() -> None:
    """RK4 at 1 ms over 2 s of free motion (the unactuated stance leg falls over): the energy
    error stays below 1e-6 of the peak kinetic energy (measured: 1.3e-7)."""
    m = Ssp4Model(Ssp4Params(damping_n_m_s=(0.0, 0.0, 0.0, 0.0)))
    q0 = np.array([0.05, 0.3, -0.2, 1.4])
    x = m.internal_state(q0, np.zeros(4))
    f = m.rhs(np.zeros(4), 0.0)
    e0 = sum(m.energy(q0, np.zeros(4)))
    peak = 0.0
    for _ in range(2000):
        x = rk4_step(f, x, 1e-3)
        q, qd = m.generalized_state(x)
        peak = max(peak, m.energy(q, qd)[0])
    assert peak > 100.0  # it really moved
    assert abs(sum(m.energy(q, qd)) - e0) < 1e-6 * peak


def test_damping_only_dissipates() -> None:
    """With damping and no torque, dE/dt = -sum c_i qd_i^2 <= 0 at every step."""
    m = make_model("ssp4")
    x = m.internal_state(np.array([0.0, 0.3, -0.2, 1.4]), np.zeros(4))
    f = m.rhs(np.zeros(4), 0.0)
    energies = []
    for _ in range(500):
        x = rk4_step(f, x, 1e-3)
        energies.append(sum(m.energy(*m.generalized_state(x))))
    assert np.all(np.diff(energies) <= 1e-9)
    assert energies[-1] < energies[0] - 1e-3


def test_hip_force_is_virtual_work_of_hip_motion() -> None:
    m = make_model("ssp4")
    q = np.array([0.15, 0.1, -0.1, 1.6])
    f = 40.0
    g = m.hip_generalized_force(q, f)
    eps = 1e-7
    for i in range(4):
        dq = np.zeros(4)
        dq[i] = eps
        dx = (m.hip_position(q + dq)[0] - m.hip_position(q - dq)[0]) / (2 * eps)
        assert g[i] == pytest.approx(dx * f, abs=1e-6)


@pytest.mark.parametrize(
    "field, value",
    [
        ("m_thigh_kg", -1.0),
        ("l_foot_m", 0.0),
        ("m_upper_body_kg", float("nan")),
        ("gravity_m_s2", -9.81),
    ],
)
def test_invalid_parameters_are_named(field: str, value: float) -> None:
    with pytest.raises(ParameterError, match=field):
        Ssp4Params(**{field: value})


def test_unknown_model_and_bad_mass_scale() -> None:
    with pytest.raises(ParameterError, match="'model'"):
        make_model("biped99")
    with pytest.raises(ParameterError, match="mass_scale"):
        make_model("ssp4", mass_scale=0.0)


def test_mass_scale_scales_every_mass() -> None:
    assert make_model("ssp4", 1.1).total_mass_kg == pytest.approx(
        1.1 * make_model("ssp4").total_mass_kg
    )  # type: ignore[attr-defined]
