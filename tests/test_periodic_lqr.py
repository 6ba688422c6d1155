"""Periodic discrete LQR (Nataraj & van den Bogert 2017, eqs 5-10) and the PD built from it."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from exo_controllers.builtin import periodic_design
from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.pd import PdLaw
from exo_controllers.laws.periodic_lqr import (
    DesignError,
    PeriodicLqr,
    backward_euler,
    pd_gains,
    periodic_riccati,
    sd_weights,
)
from exo_core.errors import ParameterError
from exo_plant.config import PlantConfig
from exo_plant.perturbation import PerturbationConfig, schedule
from exo_scoring.walker9.feedback import feedback_gain
from exo_scoring.walker9.scores import score_walker9
from exo_sim.headless import simulate

CYCLE_S = 1.1396
LQR = ControllerConfig.of(controller="periodic_lqr", model="walker9", qr_ratio=1.0)


def _unstable_pair() -> tuple[np.ndarray, np.ndarray]:
    a = np.array([[1.05, 0.1], [0.0, 0.97]])
    b = np.array([[0.0], [0.1]])
    return a, b


def test_backward_euler_is_eqs_7_and_8() -> None:
    rng = np.random.default_rng(0)
    fx, fu = rng.normal(size=(3, 4, 4)), rng.normal(size=(3, 4, 2))
    a, b, cond = backward_euler(fx, fu, 0.01)
    for i in range(3):
        lhs = np.eye(4) - 0.01 * fx[i]
        assert np.allclose(lhs @ a[i], np.eye(4), atol=1e-12)
        assert np.allclose(lhs @ b[i], 0.01 * fu[i], atol=1e-12)
        assert cond[i] == pytest.approx(np.linalg.cond(lhs))


def test_an_ill_conditioned_node_is_refused_by_index() -> None:
    fx = np.zeros((4, 2, 2))
    fx[2] = np.diag([100.0, 1.0])  # I - h fx singular at h = 0.01
    with pytest.raises(DesignError, match=r"at node 3.*condition number") as err:
        backward_euler(fx, np.ones((4, 2, 1)), 0.01)
    assert err.value.node == 3  # fx[i] is the Jacobian of node i + 1


def test_time_invariant_cycle_gives_the_dare_gain() -> None:
    """Every node equal: the periodic solution is the stationary DARE's."""
    a, b = _unstable_pair()
    q, r = np.array([2.0, 1.0]), np.array([0.5])
    k, sweeps, change, residual, rho = periodic_riccati(
        np.repeat(a[None], 5, 0), np.repeat(b[None], 5, 0), q, r
    )
    p = scipy.linalg.solve_discrete_are(a, b, np.diag(q), np.diag(r))
    k_dare = np.linalg.solve(np.diag(r) + b.T @ p @ b, b.T @ p @ a)
    assert np.abs(k - k_dare).max() < 1e-8
    assert change < 1e-10 and residual < 1e-9 and sweeps > 1
    assert rho == pytest.approx(np.abs(np.linalg.eigvals(a - b @ k_dare)).max() ** 5, rel=1e-8)


def test_no_convergence_is_reported_with_the_residual() -> None:
    a, b = _unstable_pair()
    with pytest.raises(DesignError, match="not converged after 2 sweeps: relative change"):
        periodic_riccati(a[None], b[None], np.ones(2), np.ones(1), max_sweeps=2)


def test_an_unstabilizable_cycle_is_refused() -> None:
    a, _ = _unstable_pair()
    with pytest.raises(DesignError):
        periodic_riccati(a[None], np.zeros((1, 2, 1)), np.ones(2), np.ones(1), max_sweeps=500)


def test_weights_are_eqs_9_and_10() -> None:
    x = np.array([[0.0, 1.0], [2.0, 3.0]])  # SDs 1, 1
    u = np.array([[0.0], [4.0]])  # SD 2
    q, r = sd_weights(x, u, 10.0)
    assert q.tolist() == [10.0, 10.0] and r.tolist() == [0.25]
    with pytest.raises(ParameterError, match=r"optimal state 1.*does not vary"):
        sd_weights(np.array([[0.0, 1.0], [2.0, 1.0]]), u, 1.0)
    with pytest.raises(ParameterError, match="qr_ratio"):
        sd_weights(x, u, 0.0)


def test_pd_counterpart_takes_the_largest_own_joint_gains() -> None:
    gains = np.zeros((3, 2, 8))  # nq = 4, joints at coordinates 2 and 3
    gains[1, 0, 2], gains[2, 0, 2] = -5.0, 3.0
    gains[0, 1, 4 + 3] = 7.0
    gains[0, 0, 3] = 100.0  # another joint's state: not a PD gain
    kp, kd = pd_gains(gains, [2, 3], 4)
    assert kp.tolist() == [5.0, 0.0] and kd.tolist() == [0.0, 7.0]


def test_walker9_design_converges_and_stabilizes() -> None:
    d = periodic_design(LQR)
    assert d.gains.shape == (100, 6, 18)
    assert d.change < 1e-10 and d.residual < 1e-8 and d.spectral_radius < 1.0
    assert d.node_times_s[1] == pytest.approx(CYCLE_S / 100)
    # Left-right symmetry of the gait: the left hip's gain on its own angle half a cycle on.
    assert d.gains[0, 0, 3] == pytest.approx(d.gains[50, 3, 6], rel=0.02)


def test_higher_ratio_gives_higher_gains() -> None:
    low = periodic_design(
        ControllerConfig.of(controller="periodic_lqr", model="walker9", qr_ratio=0.01)
    )
    high = periodic_design(LQR)
    assert np.abs(high.gains).max() > np.abs(low.gains).max()


def test_the_law_uses_the_gains_at_their_nodes() -> None:
    law = build_law(LQR)
    assert isinstance(law, PeriodicLqr)
    d = law.design
    k10 = law.gain_at(round(d.node_times_s[10] * 1e9))
    assert np.abs(k10 - d.gains[10]).max() < 1e-6 * np.abs(d.gains[10]).max() + 1e-9
    # periodic: the next cycle starts on node 0's gain
    two = build_law(ControllerConfig.of(controller="periodic_lqr", model="walker9", phases=2))
    assert np.allclose(two.gain_at(round(CYCLE_S * 1e9)), d.gains[0])


def test_pd_built_from_the_lqr_gains() -> None:
    cfg = ControllerConfig.of(controller="pd", model="walker9", qr_ratio=1.0)
    law = build_law(cfg)
    assert isinstance(law, PdLaw)
    kp, kd = pd_gains(periodic_design(LQR).gains, list(range(3, 9)), 9)
    assert law.kp.tolist() == kp.tolist() and law.kd.tolist() == kd.tolist()
    assert feedback_gain(cfg, np.zeros(3)).shape == (6, 18)


def test_periodic_lqr_walks_a_cycle_under_type2_and_scores_table2() -> None:
    plant = PlantConfig(model="walker9", initial_offset_std_rad=0.0, sensor_noise_std_rad=0.0)
    pert = PerturbationConfig(kind="type2", seed=4)
    traj = simulate(plant, LQR, hip_forces=schedule(pert, CYCLE_S))
    assert traj.fallen_ns is None
    # 7.9 deg measured: the ankle at toe-off, where the gait has a one-node spike
    assert np.degrees(np.abs(traj.q[:, 3:] - traj.q_ref[:, 3:])).max() < 10.0
    gain = feedback_gain(LQR, traj.t_ns[:-1] * 1e-9)
    assert gain is not None and gain.shape == (len(traj.t_ns) - 1, 6, 18)
    scores = score_walker9(traj, gain)
    assert scores.time_to_fall_sd_s is None
    assert scores.contribution_shares is not None
    assert sum(scores.contribution_shares) == pytest.approx(1.0)
    # the feedback torque the scores rebuild from K y is the one the law applied
    v = traj.command[:-1] - traj.u_ff[:-1]
    y = np.hstack((traj.q - traj.q_ref, traj.qd - traj.qd_ref))[:-1]
    assert np.abs(v + np.einsum("nij,nj->ni", gain, y)).max() < 1e-9


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(ParameterError, match="qr_ratio"):
        ControllerConfig.of(controller="periodic_lqr", model="walker9", qr_ratio=float("nan"))
    with pytest.raises(ParameterError, match="cycle_nodes"):
        ControllerConfig.of(controller="periodic_lqr", model="walker9", cycle_nodes=1)
    with pytest.raises(ParameterError, match="prosthesis3 takes"):
        build_law(ControllerConfig.of(controller="periodic_lqr", model="prosthesis3"))


def test_the_design_at_the_stored_states_against_the_spline_reading() -> None:
    """Issue 16, item 1: linearized at the collocation's stored states (the default) the
    closed-loop monodromy radius at Q/R 1 is 0.704 (0.694 in the spline reading); the gains
    change by a median of 3.5 % per node and by up to 95 % around nodes 7 and 57, where the
    spline's ankle rates were furthest from the gait's. The worst-conditioned nodes are mirror
    pairs that tie to rounding: 1 and 51 at the stored states, 8 and 58 in the spline reading."""
    stored = periodic_design(LQR)
    spline = periodic_design(
        ControllerConfig.of(
            controller="periodic_lqr", model="walker9", qr_ratio=1.0, gait="project_spline"
        )
    )
    assert stored.spectral_radius == pytest.approx(0.7041, abs=1e-4)
    assert spline.spectral_radius == pytest.approx(0.6945, abs=1e-4)
    change = np.linalg.norm(stored.gains - spline.gains, axis=(1, 2)) / np.linalg.norm(
        spline.gains, axis=(1, 2)
    )
    assert np.median(change) == pytest.approx(0.035, abs=0.002)
    assert change.max() == pytest.approx(0.95, abs=0.01)
    assert set(np.argsort(change)[-6:]) == {6, 7, 8, 56, 57, 58}
    assert (
        stored.max_condition_node in (1, 51) and stored.max_condition < 0.5 * spline.max_condition
    )
    assert spline.max_condition_node in (8, 58)
