"""walker9 scores (Nataraj & van den Bogert 2017) against hand-made cases, then two real runs."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig
from exo_controllers.settings import PD_DEFAULTS
from exo_core.errors import ScoringError
from exo_core.records import Trajectory, run_data_from_trajectory
from exo_plant.config import PlantConfig
from exo_plant.models.walker9 import JOINT_NAMES, Walker9Model
from exo_plant.perturbation import PerturbationConfig, schedule
from exo_plant.references.base import ReferenceSample
from exo_plant.references.walker9 import Walker9Reference
from exo_scoring.walker9.coordinates import COORDINATE_NAMES, STATE_NAMES
from exo_scoring.walker9.falls import (
    FALL_HEIGHT_M,
    hip_height_sd_m,
    optimal_state_sd,
    time_to_fall_height,
    time_to_fall_sd,
)
from exo_scoring.walker9.feedback import (
    contribution_shares,
    feedback_contributions,
    feedback_torque,
    pd_gain_matrix,
)
from exo_scoring.walker9.measures import rms, state_error, summed_rms
from exo_scoring.walker9.scores import Walker9Scores, score_series, score_walker9
from exo_scoring.walker9.series import Walker9Series
from exo_scoring.walker9.tables import format_table2, table2, table3
from exo_sim.headless import simulate

PD = ControllerConfig.of(controller="pd", model="walker9")
PD_GAIN = pd_gain_matrix(*PD_DEFAULTS["walker9"])

# The paper's Table 2: RMS hip, knee, ankle torque (N m) and % of all torque, per state row.
PAPER_TABLE2 = np.array(
    [
        [5.25, 3.20, 1.65, 4.89],
        [7.64, 7.79, 12.90, 13.71],
        [7.23, 5.53, 5.15, 8.67],
        [10.66, 9.98, 10.90, 15.26],
        [9.54, 9.21, 9.63, 13.74],
        [1.61, 2.11, 2.64, 3.08],
        [3.69, 5.84, 5.94, 7.49],
        [3.20, 5.43, 6.81, 7.47],
        [8.18, 8.52, 6.85, 11.40],
        [5.30, 5.45, 4.54, 7.40],
        [5.92, 4.63, 2.10, 6.12],
        [0.58, 0.47, 0.55, 0.77],
    ]
)
PAPER_TABLE3 = np.array(
    [[33.61, 31.85, 30.35, 46.37], [19.78, 22.26, 27.30, 33.56], [15.41, 14.04, 12.00, 20.06]]
)


# --- time to fall -------------------------------------------------------------------------


def test_sd_rule_fires_at_the_first_sample_strictly_beyond_the_band() -> None:
    # sd = 1/80 m, so 20 sd = 0.25 m exactly; 0.25 itself is not "more than". Dyadic values
    # keep every difference exact.
    t = np.arange(6) * 0.125
    ref = 0.875 + 0.0625 * (np.arange(6) % 2)
    deviation = np.array([0.0, 0.125, 0.25, 0.25, 0.375, 0.0])
    assert time_to_fall_sd(t, ref - deviation, ref, sd=1.0 / 80.0) == t[4]
    assert time_to_fall_sd(t, ref + deviation, ref, sd=1.0 / 80.0) == t[4]  # upwards too
    assert time_to_fall_sd(t, ref - deviation, ref, sd=1.0 / 80.0, n_sd=10.0) == t[2]
    assert time_to_fall_sd(t, ref - deviation, ref, sd=1.0 / 80.0, n_sd=40.0) is None


def test_sd_rule_on_a_sinking_hip_crosses_at_the_known_time() -> None:
    # The hip sinks at 1 m/s from the optimal curve: 20 * 10 mm is reached at t = 0.2 s.
    t = np.arange(1001) * 1e-3
    ref = 0.91 + 0.013 * np.sin(2.0 * np.pi * t / 1.1396)
    fall = time_to_fall_sd(t, ref - 1.0 * t, ref, sd=0.01)
    assert fall is not None and 0.2 - 1e-12 <= fall <= 0.201 + 1e-12


def test_sd_rule_ignores_nan_and_checks_its_arguments() -> None:
    t = np.array([0.0, 1.0])
    assert time_to_fall_sd(t, np.array([np.nan, 0.9]), np.array([0.9, 0.9]), 0.01) is None
    for sd in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ScoringError, match="sd"):
            time_to_fall_sd(t, t, t, sd)
    with pytest.raises(ScoringError, match="n_sd"):
        time_to_fall_sd(t, t, t, 0.01, n_sd=0.0)
    with pytest.raises(ScoringError, match="hip_y_ref has shape"):
        time_to_fall_sd(t, t, np.zeros(3), 0.01)


def test_height_rule_is_strictly_below_its_threshold() -> None:
    t = np.arange(5) * 0.5
    hip = np.array([0.9, 0.8, 0.75, 0.7499, 0.6])
    assert time_to_fall_height(t, hip) == 1.5
    assert time_to_fall_height(t, hip, threshold_m=0.85) == 0.5
    assert time_to_fall_height(t, np.full(5, 0.9)) is None


class _SineGait:
    """A fake optimal gait: hip height 0.9 + a sin(2 pi t / T), everything else zero."""

    phase_duration_s = 1.2
    amplitude_m = 0.02

    def sample_many(self, t_s: np.ndarray) -> ReferenceSample:
        q = np.zeros((len(t_s), 9))
        q[:, 1] = 0.9 + self.amplitude_m * np.sin(2.0 * np.pi * t_s / self.phase_duration_s)
        return ReferenceSample(q, np.zeros_like(q), np.zeros_like(q))

    def feedforward_many(self, t_s: np.ndarray) -> np.ndarray:
        return np.full((len(t_s), 6), 1.0)


def test_the_sd_is_that_of_the_optimal_hip_height_about_its_mean() -> None:
    # A sine sampled evenly over whole periods has SD amplitude / sqrt(2).
    assert hip_height_sd_m(_SineGait()) == pytest.approx(0.02 / math.sqrt(2.0), rel=1e-12)
    sd = optimal_state_sd()
    assert sd.shape == (18,)
    original = optimal_state_sd(Walker9Reference(1, gait="original"))
    assert original[1] == pytest.approx(0.0130838, abs=1e-6)  # the original gait: 13.08 mm
    assert 0.01 < sd[1] < 0.02  # the project's (the default)
    assert hip_height_sd_m() == sd[1]
    # Its 20-SD band reaches below the 0.75 m rule everywhere on the cycle, and stays above the
    # plant's end of run (0.6 m), so a fall shows both rules before the run stops.
    hip_ref = Walker9Reference(1).sample_many(np.linspace(0.0, 1.1396, 1000)).q[:, 1]
    assert hip_ref.max() - 20.0 * sd[1] < FALL_HEIGHT_M
    assert hip_ref.min() - 20.0 * sd[1] > Walker9Model.fall_height_m
    with pytest.raises(ScoringError, match="n_samples"):
        optimal_state_sd(n_samples=1)


# --- RMS ------------------------------------------------------------------------------------


def test_rms_of_constant_and_sinusoidal_torques() -> None:
    t = np.arange(1000) / 1000.0  # one whole period of 1 s
    u = np.zeros((1000, 6))
    u[:, 0] = -7.0
    u[:, 1] = 3.0 * np.sin(2.0 * np.pi * t)
    u[:, 2] = 4.0 * np.sin(2.0 * np.pi * 3.0 * t + 0.3)
    per_joint = rms(u)
    np.testing.assert_allclose(per_joint, [7.0, 3.0 / math.sqrt(2), 4.0 / math.sqrt(2), 0, 0, 0])
    # The paper's effort sums the per-joint RMS values (not the RMS of the summed signal).
    assert summed_rms(u) == pytest.approx(7.0 + 7.0 / math.sqrt(2.0))
    with pytest.raises(ScoringError, match="no samples"):
        rms(np.zeros((0, 6)))


def _series(n: int = 5, torque: float = 2.0, u_ff: float = 0.5) -> Walker9Series:
    t = np.arange(n, dtype=np.float64) * 0.001
    q_ref = np.tile(np.linspace(0.0, 0.8, 9), (n, 1))
    q_ref[:, 1] = 0.91
    q = q_ref.copy()
    q[:, 4] += 0.01  # right knee 0.01 rad off all along
    qd = np.zeros((n, 9))
    qd[:, 2] = 0.2  # trunk rate, state 11
    return Walker9Series(
        t_s=t,
        q=q,
        qd=qd,
        q_ref=q_ref,
        qd_ref=np.zeros((n, 9)),
        torque=np.full((n - 1, 6), torque),
        u_ff=np.full((n - 1, 6), u_ff),
    )


def test_state_errors_and_torques_of_a_hand_made_series() -> None:
    scores = score_series(_series(), hip_y_sd_m=0.01)
    expected = np.zeros(18)
    expected[4], expected[11] = 0.01, 0.2
    np.testing.assert_allclose(scores.rms_state_error, expected, atol=1e-15)
    assert scores.rms_total_torque_nm == pytest.approx(12.0)  # 6 joints x 2 N m
    assert scores.rms_feedback_torque_nm == pytest.approx(9.0)  # 6 x (2 - 0.5)
    assert scores.time_to_fall_sd_s is None and scores.time_to_fall_height_s is None
    assert scores.peak_hip_y_deviation_sd == 0.0 and scores.duration_s == pytest.approx(0.004)
    assert scores.contributions_nm is None and scores.table2() is None
    assert "RMS state errors" in scores.format_table()


def test_state_error_layout() -> None:
    q, qd = np.ones((2, 9)), np.full((2, 9), 2.0)
    y = state_error(q, qd, np.zeros((2, 9)), np.ones((2, 9)))
    assert y.shape == (2, 18) and np.all(y == 1.0)
    assert STATE_NAMES[:9] == COORDINATE_NAMES == JOINT_NAMES and STATE_NAMES[9] == "hip_x_dot"
    with pytest.raises(ScoringError, match="disagree in length"):
        state_error(q, qd, np.zeros((3, 9)), np.ones((2, 9)))


def test_series_rejects_misaligned_arrays() -> None:
    good = _series()
    with pytest.raises(ScoringError, match="torque has shape"):
        dataclasses.replace(good, torque=np.zeros((5, 6)))
    with pytest.raises(ScoringError, match="at least two samples"):
        _series(n=1)
    with pytest.raises(ScoringError, match="non-decreasing"):
        dataclasses.replace(good, t_s=good.t_s[::-1].copy())


# --- feedback contributions -----------------------------------------------------------------


def test_pd_gain_feeds_back_each_joint_only() -> None:
    kp, kd = [1.0, 2, 3, 4, 5, 6], [10.0, 20, 30, 40, 50, 60]
    gain = pd_gain_matrix(kp, kd)
    y = np.zeros((1, 18))
    y[0, 3:9] = 0.1  # joint angle errors
    y[0, 12:18] = -0.01  # joint rate errors
    y[0, :3] = 5.0  # base and trunk: no PD feedback
    np.testing.assert_allclose(
        feedback_torque(gain, y)[0], -0.1 * np.array(kp) + 0.01 * np.array(kd)
    )
    with pytest.raises(ScoringError, match="kp has shape"):
        pd_gain_matrix([1.0] * 5, kd)


def test_contributions_of_constant_and_time_varying_gains() -> None:
    n = 400
    t = np.arange(n) / n
    y = np.zeros((n, 18))
    y[:, 1] = 0.02 * np.sin(2.0 * np.pi * t)  # hip height: RMS 0.02 / sqrt(2)
    y[:, 4] = 0.01  # right knee: RMS 0.01
    gain = np.zeros((6, 18))
    gain[:, 1] = 1000.0
    gain[1, 4] = -300.0
    c = feedback_contributions(gain, y)
    assert c[0, 1] == pytest.approx(1000.0 * 0.02 / math.sqrt(2.0))
    assert c[1, 4] == pytest.approx(3.0) and c[2, 4] == 0.0
    shares = contribution_shares(c)
    assert shares.sum() == pytest.approx(1.0)
    hip_y = 6 * 1000.0 * 0.02 / math.sqrt(2.0)
    assert shares[1] == pytest.approx(hip_y / (hip_y + 3.0))
    # A gain whose sign flips every sample gives the same RMS contributions.
    flips = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)[:, None, None] * gain
    np.testing.assert_allclose(feedback_contributions(flips, y), c)
    assert np.all(np.isnan(contribution_shares(np.zeros((6, 18)))))
    with pytest.raises(ScoringError, match="gain has shape"):
        feedback_contributions(np.zeros((6, 9)), y)


def test_table2_reproduces_the_papers_percent_and_table3() -> None:
    # Spread the paper's rows over C: non-joint states act on both legs' joints alike; a
    # joint-angle row's value is split equally over the right and left states.
    c = np.zeros((6, 18))
    rows = [(0,), (1,), (2,), (3, 6), (4, 7), (5, 8)]
    states = rows + [tuple(j + 9 for j in r) for r in rows]
    for (hip, knee, ankle, _), js in zip(PAPER_TABLE2, states, strict=True):
        for j in js:
            c[[0, 3], j] = hip / len(js)
            c[[1, 4], j] = knee / len(js)
            c[[2, 5], j] = ankle / len(js)
    err = np.linspace(1e-3, 1e-1, 18)
    out = table2(err, c)
    np.testing.assert_allclose([r.rms_hip_torque_nm for r in out], PAPER_TABLE2[:, 0])
    np.testing.assert_allclose([r.percent for r in out], PAPER_TABLE2[:, 3], atol=0.005)
    assert sum(r.percent for r in out) == pytest.approx(100.0)
    # The percent column is the 18 shares, right and left added.
    shares = contribution_shares(c)
    assert out[3].percent == pytest.approx(100.0 * (shares[3] + shares[6]))
    assert out[3].rms_error == pytest.approx((err[3] + err[6]) / 2.0)
    groups = table3(out)
    got = [
        [g.rms_hip_torque_nm, g.rms_knee_torque_nm, g.rms_ankle_torque_nm, g.percent]
        for g in groups
    ]
    np.testing.assert_allclose(got, PAPER_TABLE3, atol=0.015)
    text = format_table2(out, groups)
    assert "HIP-Y Pos (m)" in text and "13.71" in text and "Global torso angle" in text
    assert len(text.splitlines()) == 2 + 12 + 1 + 2 + 3


def test_table2_sums_a_joint_rows_two_states_and_averages_its_two_torques() -> None:
    c = np.zeros((6, 18))
    c[0, 3], c[3, 6] = 4.0, 2.0  # each hip on its own angle (PD)
    c[3, 3] = 1.0  # right hip angle onto the left hip torque
    (row,) = [r for r in table2(np.zeros(18), c) if r.state == "HIP Ang Pos"]
    assert row.rms_hip_torque_nm == pytest.approx((4.0 + 1.0) / 2.0 + 2.0 / 2.0)
    assert row.percent == pytest.approx(100.0)
    with pytest.raises(ScoringError, match="twelve rows"):
        table3(table2(np.zeros(18), c)[:3])


# --- real runs ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def walk() -> Trajectory:
    """0.3 s of the default pd on the optimal gait, perfect sensors (the torque is then -K y)."""
    plant = PlantConfig(model="walker9", duration_s=0.3, seed=1, sensor_noise_std_rad=0.0)
    return simulate(plant, PD)


@pytest.fixture(scope="module")
def shoved() -> Trajectory:
    """A 600 N forward shove from 0.05 s on: hip below 0.75 m at 0.49 s, the run ends at 0.57 s."""
    plant = PlantConfig(model="walker9", duration_s=1.0, seed=1)
    shove = PerturbationConfig(kind="step", force_n=600.0, start_s=0.05)
    return simulate(plant, PD, hip_forces=schedule(shove, 1.0))


def _assert_finite(scores: Walker9Scores) -> None:
    values = [
        scores.rms_total_torque_nm,
        scores.rms_feedback_torque_nm,
        scores.peak_hip_y_deviation_sd,
        *scores.rms_state_error,
        *scores.rms_total_torque_per_joint_nm,
        *scores.rms_feedback_torque_per_joint_nm,
    ]
    assert all(math.isfinite(v) for v in values)


def test_a_short_pd_walk_scores(walk: Trajectory) -> None:
    scores = score_walker9(walk, PD_GAIN)
    _assert_finite(scores)
    assert walk.fallen_ns is None
    assert scores.time_to_fall_sd_s is None and scores.time_to_fall_height_s is None
    assert 0.0 < scores.peak_hip_y_deviation_sd < 20.0
    assert scores.rms_total_torque_nm > scores.rms_feedback_torque_nm > 0.0
    shares = scores.contribution_shares
    assert shares is not None and sum(shares) == pytest.approx(1.0)
    assert all(shares[j] == 0.0 for j in (0, 1, 2, 9, 10, 11))  # PD: no hip or trunk feedback
    rows = scores.table2()
    assert rows is not None and len(rows) == 12
    json.dumps(scores.to_dict())
    assert "KNE Ang Pos (rad)" in scores.format_table()


def test_the_pd_feedback_is_minus_k_times_the_state_error(walk: Trajectory) -> None:
    """The gain convention and the sample alignment agree with what the law actually did."""
    error = state_error(walk.q, walk.qd, walk.q_ref, walk.qd_ref)[:-1]
    np.testing.assert_allclose(
        walk.command[:-1] - walk.u_ff[:-1], feedback_torque(PD_GAIN, error), atol=1e-9
    )
    np.testing.assert_array_equal(walk.effort_applied[1:, 3:], walk.command[:-1])


def test_trajectory_and_run_data_score_alike(walk: Trajectory) -> None:
    direct = dataclasses.asdict(score_walker9(walk, PD_GAIN))
    via_run = dataclasses.asdict(score_walker9(run_data_from_trajectory(walk), PD_GAIN))
    assert direct.keys() == via_run.keys()
    for key, value in direct.items():
        if value is None:
            assert via_run[key] is None
        else:
            np.testing.assert_allclose(np.asarray(via_run[key]), np.asarray(value), rtol=1e-12)


def test_score_walker9_refuses_another_model(walk: Trajectory) -> None:
    other = dataclasses.replace(walk, joint_names=tuple(f"j{i}" for i in range(9)))
    with pytest.raises(ScoringError, match="not a walker9 run"):
        score_walker9(other)
    with pytest.raises(ScoringError, match="not a walker9 run"):
        score_walker9(run_data_from_trajectory(other))


def test_a_fall_shows_both_rules_before_the_plant_stops(shoved: Trajectory) -> None:
    """Hip below 0.75 m first, then 20 SD off the optimal curve, then the plant's 0.6 m stop."""
    assert shoved.fallen_ns is not None
    end_s = shoved.fallen_ns * 1e-9
    assert shoved.t_ns[-1] == shoved.fallen_ns and shoved.q[-1, 1] < Walker9Model.fall_height_m
    scores = score_walker9(shoved)
    _assert_finite(scores)
    assert scores.time_to_fall_height_s is not None and scores.time_to_fall_sd_s is not None
    assert scores.time_to_fall_height_s < scores.time_to_fall_sd_s < end_s
    assert scores.peak_hip_y_deviation_sd > 20.0
    # Each time is the first sample past its rule.
    t = shoved.t_ns * 1e-9
    k = int(np.searchsorted(t, scores.time_to_fall_height_s))
    assert shoved.q[k, 1] < FALL_HEIGHT_M <= shoved.q[:k, 1].min()
    # A narrower band (10 SD) fires earlier.
    ten = score_walker9(shoved, hip_y_sd_m=scores.hip_y_sd_m / 2.0)
    assert ten.time_to_fall_sd_s is not None and ten.time_to_fall_sd_s < scores.time_to_fall_sd_s
