"""Scores of a walker9 run as Nataraj & van den Bogert (2017) define them (pure numpy; no ROS).

Source: ``shared/papers/nataraj_vandenbogert_2017_lqr_walking.md``, sections 2.3 and 2.5 and
Tables 2 and 3. State ``x = [q, qd]`` (18 entries) in the model's coordinates
(``exo_plant.models.walker9``): ``q = [hip_x, hip_y, trunk, hip_r, knee_r, ankle_r, hip_l,
knee_l, ankle_l]`` (m, m, rad absolute, rad relative) and their rates; torques ``u`` are the six
joint torques in ``q[3:]`` order, N m. ``x_o(t)``, ``u_o(t)`` are the optimal gait
(``exo_plant.references.walker9``); ``y = x - x_o`` and ``v = u - u_o`` are the state error and
the feedback torque (section 2.3.1, the paper's "surrogate variables").

Definitions (``n`` state samples ``t_0 .. t_{n-1}``; sample ``k`` starts control period ``k``):

* Time-to-fall (section 2.5): "A fall was defined as the instance the hip Y-position deviates
  from its optimal trajectory by more than 20 standard deviations from the mean", i.e. the first
  ``t_k`` with ``|y_hip(t_k) - y_hip,o(t_k)| > 20 sigma_y``. ``sigma_y`` is the standard
  deviation of the optimal hip height about its mean over one gait cycle: the only standard
  deviation the paper defines is that of section 2.3.3 (eqs. 9-10), "the standard deviation
  (sigma) from the mean of the optimal trajectory for each state", and the fall definition
  repeats its wording "from the mean". For the project's gait (the default reference)
  ``sigma_y = 14.46 mm`` (``optimal_state_sd``; the original gait's: 13.08 mm), so the band is
  +-0.289 m about the optimal hip height (which itself spans 0.895 to 0.936 m). Also reported:
  the first ``t_k`` with the hip below 0.75 m
  (``FALL_HEIGHT_M``), a reporting threshold of this project, not the paper's. The band's lower
  edge (0.606 to 0.647 m) lies below 0.75 m and above 0.6 m. The plant ends a walker9 run the
  first time the hip is below ``Walker9Model.fall_height_m`` = 0.6 m, past both rules, so a run
  the plant ended in a fall has both times, and for a fall down the 0.75 m one <= the 20-sigma
  one <= the end of the run. That end is ``RunData.time_to_fall_s`` (the plant's ``plant/fall``
  diagnostic in a bag, ``Trajectory.fallen_ns`` headless): when the run stopped, not the time of
  either rule.
* Effort (section 2.5): "the RMS of the torque signal at each joint across an entire
  simulation, and then summed across all six leg joints", for the total torque ``u`` and the
  feedback torque ``v = u - u_o`` alike: ``sum_k sqrt(mean_t u_k(t)^2)`` (the sum of per-joint
  RMS values, not the RMS of the summed torque). ``u`` is the torque the plant applied over each
  control period (after saturation), held constant over it, so with equal periods the mean over
  periods is the exact time mean.
* State errors (Table 2, first column): ``sqrt(mean_t y_j(t)^2)`` per state ``j``.
* Feedback contributions (Table 2, section 2.3.3's law ``v = -K y``): the torque that state
  ``j`` produces at joint ``k`` is ``-K_kj(t) y_j(t)``; its RMS over the run is
  ``C_kj = sqrt(mean_t (K_kj(t) y_j(t))^2)`` N m, and the share of state ``j`` in all torques is
  ``sum_k C_kj / sum_kj C_kj`` (Table 2's "% all torque contributions", sums of RMS values as in
  Table 3: the paper's percentages are 100 x row sum / grand total of its three torque columns,
  to 0.005 points).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Final, Protocol

import numpy as np
from numpy.typing import ArrayLike

from exo_core.errors import ScoringError
from exo_core.records import RunData
from exo_core.units import FloatArray

if TYPE_CHECKING:
    from exo_controllers.config import ControllerConfig
    from exo_core.records import Trajectory
    from exo_plant.references.base import ReferenceSample

COORDINATE_NAMES: Final = (
    "hip_x",
    "hip_y",
    "trunk",
    "hip_r",
    "knee_r",
    "ankle_r",
    "hip_l",
    "knee_l",
    "ankle_l",
)
STATE_NAMES: Final = COORDINATE_NAMES + tuple(f"{name}_dot" for name in COORDINATE_NAMES)
TORQUE_NAMES: Final = COORDINATE_NAMES[3:]
NQ: Final = 9
N_STATES: Final = 18
N_JOINTS: Final = 6
HIP_Y: Final = 1  # index of the hip height in q
# The hip-height rule, m: reported beside the paper's; the plant runs on to 0.6 m
# (Walker9Model.fall_height_m) so that both can be observed.
FALL_HEIGHT_M: Final = 0.75
FALL_N_SD: Final = 20.0  # section 2.5

# Table 2 rows: the paper's label, the unit of the state, the states it gathers (right and left).
_TABLE2_STATES: Final = (
    ("HIP-X Pos", "m", (0,)),
    ("HIP-Y Pos", "m", (1,)),
    ("TORSO Ang Pos", "rad", (2,)),
    ("HIP Ang Pos", "rad", (3, 6)),
    ("KNE Ang Pos", "rad", (4, 7)),
    ("ANK Ang Pos", "rad", (5, 8)),
    ("HIP-X Vel", "m/s", (9,)),
    ("HIP-Y Vel", "m/s", (10,)),
    ("TORSO Ang Vel", "rad/s", (11,)),
    ("HIP Ang Vel", "rad/s", (12, 15)),
    ("KNE Ang Vel", "rad/s", (13, 16)),
    ("ANK Ang Vel", "rad/s", (14, 17)),
)
_TABLE2_JOINTS: Final = ((0, 3), (1, 4), (2, 5))  # hip, knee, ankle torque: right, left
# Table 3 groups, as indices of the Table 2 rows.
_TABLE3_GROUPS: Final = (
    ("Leg-joint angles", (3, 4, 5, 9, 10, 11)),
    ("Hip position", (0, 1, 6, 7)),
    ("Global torso angle", (2, 8)),
)


class OptimalGait(Protocol):
    """What the scores need of the optimal gait (``Walker9Reference`` offers it)."""

    @property
    def phase_duration_s(self) -> float:
        """One gait cycle, s."""
        ...

    def sample_many(self, t_s: FloatArray) -> ReferenceSample:
        """``x_o`` at many times: ``q`` and ``qd`` rows."""
        ...

    def feedforward_many(self, t_s: FloatArray) -> FloatArray:
        """``u_o`` at many times: rows of six joint torques, N m."""
        ...


def _default_reference(t_end_s: float = 0.0) -> OptimalGait:
    """The packaged optimal gait, with enough cycles to cover ``[0, t_end_s]``."""
    from exo_plant.references.walker9 import HALF_CYCLE_S, Walker9Reference

    cycles = max(1, math.ceil(t_end_s / (2.0 * HALF_CYCLE_S) - 1e-9))
    return Walker9Reference(cycles)


def _array(name: str, values: ArrayLike, shape: tuple[int | None, ...]) -> FloatArray:
    """``values`` as a float array of ``shape`` (``None``: any length), or ``ScoringError``."""
    out = np.asarray(values, dtype=np.float64)
    if out.ndim != len(shape) or any(
        want is not None and have != want for have, want in zip(out.shape, shape, strict=True)
    ):
        expected = tuple("n" if want is None else want for want in shape)
        raise ScoringError(f"{name} has shape {out.shape}, expected {expected}")
    return out


def optimal_state_sd(reference: OptimalGait | None = None, n_samples: int = 800) -> FloatArray:
    """Standard deviation of each optimal-gait state about its mean over one cycle (eq. 9's sigma).

    Sampled at ``n_samples`` equally spaced times over one cycle (population SD, ``ddof=0``);
    the default 800 is a multiple of both packaged gaits' node grids (100 and 800 per cycle),
    where the spline equals the nodes. The
    hip x SD includes the forward progression over the cycle, as the paper's node series does.

    Args:
        reference: The optimal gait (default: the packaged one).
        n_samples: Samples over the cycle, >= 2.

    Returns:
        18 values: m, m, rad (x7), then m/s, m/s, rad/s (x7).

    Raises:
        ScoringError: ``n_samples`` < 2.
    """
    if n_samples < 2:
        raise ScoringError(f"n_samples must be >= 2, got {n_samples}")
    gait = _default_reference() if reference is None else reference
    t = np.arange(n_samples, dtype=np.float64) * (gait.phase_duration_s / n_samples)
    sample = gait.sample_many(t)
    x = np.hstack((np.asarray(sample.q), np.asarray(sample.qd)))
    return np.asarray(np.std(x, axis=0), dtype=np.float64)


def hip_height_sd_m(reference: OptimalGait | None = None) -> float:
    """``sigma_y`` of the fall rule: SD of the optimal hip height over one cycle, m."""
    return float(optimal_state_sd(reference)[HIP_Y])


@cache
def _packaged_hip_height_sd_m() -> float:
    """``hip_height_sd_m()`` of the default gait, computed once (14.46 mm)."""
    return hip_height_sd_m()


def time_to_fall_sd(
    t_s: ArrayLike,
    hip_y: ArrayLike,
    hip_y_ref: ArrayLike,
    sd: float,
    n_sd: float = FALL_N_SD,
) -> float | None:
    """First time the hip height leaves the optimal curve by more than ``n_sd`` SDs (section 2.5).

    ``min {t_k : |hip_y_k - hip_y_ref_k| > n_sd * sd}``, at the samples (no interpolation), the
    inequality strict ("by more than"), both directions. The paper's ``sd`` is the optimal hip
    height's SD about its mean (``hip_height_sd_m``; see the module docstring for why). NaN
    samples never count as a fall.

    Args:
        t_s: Sample times, s, shape (n,).
        hip_y: Hip height, m, shape (n,).
        hip_y_ref: Optimal hip height at the same times, m, shape (n,).
        sd: The standard deviation, m, > 0.
        n_sd: How many of them, > 0 (the paper: 20).

    Returns:
        The time of the first sample beyond the band, s, or ``None`` if there is none.

    Raises:
        ScoringError: Shapes disagree, or ``sd`` or ``n_sd`` is not a positive finite number.
    """
    t = _array("t_s", t_s, (None,))
    y = _array("hip_y", hip_y, t.shape)
    y_ref = _array("hip_y_ref", hip_y_ref, t.shape)
    for name, value in (("sd", sd), ("n_sd", n_sd)):
        if not (math.isfinite(value) and value > 0.0):
            raise ScoringError(f"{name} must be finite and > 0, got {value}")
    beyond = np.flatnonzero(np.abs(y - y_ref) > n_sd * sd)
    return float(t[beyond[0]]) if beyond.size else None


def time_to_fall_height(
    t_s: ArrayLike, hip_y: ArrayLike, threshold_m: float = FALL_HEIGHT_M
) -> float | None:
    """First time the hip is below ``threshold_m`` (strictly: ``q[1] < 0.75`` by default).

    Args:
        t_s: Sample times, s, shape (n,).
        hip_y: Hip height, m, shape (n,).
        threshold_m: The fall height, m, finite.

    Returns:
        The time of the first sample below, s, or ``None``.

    Raises:
        ScoringError: Shapes disagree or the threshold is not finite.
    """
    t = _array("t_s", t_s, (None,))
    y = _array("hip_y", hip_y, t.shape)
    if not math.isfinite(threshold_m):
        raise ScoringError(f"threshold_m must be finite, got {threshold_m}")
    below = np.flatnonzero(y < threshold_m)
    return float(t[below[0]]) if below.size else None


def rms(values: ArrayLike) -> FloatArray:
    """RMS of each column over time (axis 0): ``sqrt(mean_t v^2)``.

    Raises:
        ScoringError: ``values`` is not a non-empty (n, m) array.
    """
    v = _array("values", values, (None, None))
    if v.shape[0] == 0:
        raise ScoringError("values has no samples")
    return np.asarray(np.sqrt(np.mean(v**2, axis=0)), dtype=np.float64)


def summed_rms(torque: ArrayLike) -> float:
    """The paper's effort: each joint's RMS over the run, summed over the joints, N m."""
    return float(np.sum(rms(torque)))


def state_error(q: ArrayLike, qd: ArrayLike, q_ref: ArrayLike, qd_ref: ArrayLike) -> FloatArray:
    """``y = x - x_o`` with ``x = [q, qd]``: shape (n, 18) (section 2.3.1).

    Raises:
        ScoringError: An array is not (n, 9) or they disagree in n.
    """
    arrays = [
        _array(name, a, (None, NQ))
        for name, a in zip(("q", "qd", "q_ref", "qd_ref"), (q, qd, q_ref, qd_ref), strict=True)
    ]
    n = arrays[0].shape[0]
    if any(a.shape[0] != n for a in arrays):
        raise ScoringError(f"q, qd, q_ref, qd_ref disagree in length: {[a.shape for a in arrays]}")
    q_, qd_, q_ref_, qd_ref_ = arrays
    return np.hstack((q_ - q_ref_, qd_ - qd_ref_))


def pd_gain_matrix(kp: ArrayLike, kd: ArrayLike) -> FloatArray:
    """The joint PD law as a full-state gain ``K`` (6 x 18) with ``v = -K y``.

    ``PdLaw``: ``u = u_o + Kp (q_o - q) + Kd (qd_o - qd)`` on the six joints, so
    ``K[k, 3 + k] = kp[k]`` and ``K[k, 12 + k] = kd[k]``, all else zero (no feedback from the hip
    position or the trunk, which is what the paper's PD comparison lacks).

    Args:
        kp: Six position gains, N m/rad.
        kd: Six velocity gains, N m s/rad.

    Raises:
        ScoringError: Not six gains each.
    """
    p = _array("kp", kp, (N_JOINTS,))
    d = _array("kd", kd, (N_JOINTS,))
    gain = np.zeros((N_JOINTS, N_STATES))
    joints = np.arange(N_JOINTS)
    gain[joints, 3 + joints] = p
    gain[joints, NQ + 3 + joints] = d
    return gain


def feedback_gain(controller: ControllerConfig, t_s: ArrayLike) -> FloatArray | None:
    """The full-state feedback gain ``K`` of ``controller``'s law at the run's sample times.

    ``pd``: its joint gains as a constant (6, 18) ``K`` (``pd_gain_matrix``); a scheduled gain
    (``periodic_lqr``): ``K(t_k)`` per sample, (n, 6, 18), exactly as the law applied it.
    Other laws have no such gain: ``None``.
    """
    from exo_controllers.config import build_law
    from exo_controllers.laws.lqr import ScheduledGainLaw
    from exo_controllers.laws.pd import PdLaw

    law = build_law(controller)
    if isinstance(law, PdLaw):
        return pd_gain_matrix(law.kp, law.kd)
    if isinstance(law, ScheduledGainLaw):
        stamps = np.round(np.asarray(t_s, dtype=np.float64) * 1e9).astype(np.int64)
        return law.gains_many(stamps)
    return None


def _gain_series(gain: ArrayLike, n: int) -> FloatArray:
    """``gain`` as (n, 6, 18): a constant (6, 18) gain repeated, or a per-sample one checked."""
    k = np.asarray(gain, dtype=np.float64)
    if k.shape == (N_JOINTS, N_STATES):
        return np.broadcast_to(k, (n, N_JOINTS, N_STATES))
    if k.shape == (n, N_JOINTS, N_STATES):
        return k
    raise ScoringError(
        f"gain has shape {k.shape}, expected ({N_JOINTS}, {N_STATES}) or "
        f"({n}, {N_JOINTS}, {N_STATES}) (one per sample)"
    )


def feedback_torque(gain: ArrayLike, error: ArrayLike) -> FloatArray:
    """``v = -K y`` at each sample: shape (n, 6), N m.

    Args:
        gain: ``K``, (6, 18) constant or (n, 6, 18) per sample (time-varying LQR).
        error: ``y``, (n, 18).
    """
    y = _array("error", error, (None, N_STATES))
    k = _gain_series(gain, y.shape[0])
    return np.asarray(-np.einsum("nkj,nj->nk", k, y), dtype=np.float64)


def feedback_contributions(gain: ArrayLike, error: ArrayLike) -> FloatArray:
    """RMS torque each feedback state produces at each joint: ``C_kj``, shape (6, 18), N m.

    ``C_kj = sqrt(mean_t (K_kj(t) y_j(t))^2)``; for a constant gain ``|K_kj| RMS(y_j)``.

    Args:
        gain: ``K``, (6, 18) constant or (n, 6, 18) per sample.
        error: ``y``, (n, 18), n >= 1.

    Raises:
        ScoringError: Shapes disagree or there are no samples.
    """
    y = _array("error", error, (None, N_STATES))
    if y.shape[0] == 0:
        raise ScoringError("error has no samples")
    k = _gain_series(gain, y.shape[0])
    per_sample = k * y[:, np.newaxis, :]
    return np.asarray(np.sqrt(np.mean(per_sample**2, axis=0)), dtype=np.float64)


def contribution_shares(contributions: ArrayLike) -> FloatArray:
    """Share of each state in all feedback torques: ``sum_k C_kj / sum_kj C_kj``, sums to 1.

    NaN everywhere when there is no feedback torque at all (zero error or zero gain).

    Raises:
        ScoringError: ``contributions`` is not (6, 18).
    """
    c = _array("contributions", contributions, (N_JOINTS, N_STATES))
    per_state = np.sum(c, axis=0)
    total = float(np.sum(per_state))
    if not total > 0.0:
        return np.full(N_STATES, np.nan)
    return np.asarray(per_state / total, dtype=np.float64)


@dataclass(frozen=True)
class Table2Row:
    """One row of the paper's Table 2 (right and left merged; see ``table2``).

    Attributes:
        state: The paper's label, e.g. ``HIP Ang Pos``.
        unit: Unit of the state and of ``rms_error``.
        rms_error: RMS state error (mean of the right and left values).
        rms_hip_torque_nm, rms_knee_torque_nm, rms_ankle_torque_nm: RMS torque this state
            produces at that joint, N m.
        percent: Its share of all feedback torques, %.
    """

    state: str
    unit: str
    rms_error: float
    rms_hip_torque_nm: float
    rms_knee_torque_nm: float
    rms_ankle_torque_nm: float
    percent: float


@dataclass(frozen=True)
class Table3Row:
    """One row of the paper's Table 3: a group of Table 2 rows, torques and percents summed."""

    group: str
    rms_hip_torque_nm: float
    rms_knee_torque_nm: float
    rms_ankle_torque_nm: float
    percent: float


def table2(rms_state_error: ArrayLike, contributions: ArrayLike) -> tuple[Table2Row, ...]:
    """Table 2 of the paper from the 18 RMS errors and the (6, 18) contributions ``C_kj``.

    Twelve rows (hip x, hip y, trunk, hip, knee, ankle; positions then velocities). The paper
    gives "the average (across right and left sides) RMS value of the respective joint feedback
    torque". Here a joint-angle row gathers both legs' states: its hip column is
    ``sum_{j in {right, left}} mean_{k in {hip_r, hip_l}} C_kj`` (for the hip x, hip y and trunk
    rows the sum has one term). Summing over the two states (not averaging) keeps every entry of
    ``C`` counted once, so the percent column, ``100 x row sum / sum of all rows``, is exactly
    the shares of ``contribution_shares`` added over right and left, and sums to 100. The error
    column is the mean of the right and left RMS errors.

    Args:
        rms_state_error: 18 RMS errors in ``STATE_NAMES`` order.
        contributions: ``C``, (6, 18), N m.

    Raises:
        ScoringError: Wrong shapes.
    """
    err = _array("rms_state_error", rms_state_error, (N_STATES,))
    c = _array("contributions", contributions, (N_JOINTS, N_STATES))
    cells = np.array(
        [
            [sum(float(np.mean(c[list(joints), j])) for j in states) for joints in _TABLE2_JOINTS]
            for _, _, states in _TABLE2_STATES
        ]
    )
    total = float(np.sum(cells))
    percent = 100.0 * np.sum(cells, axis=1) / total if total > 0.0 else np.full(len(cells), np.nan)
    return tuple(
        Table2Row(
            state=label,
            unit=unit,
            rms_error=float(np.mean(err[list(states)])),
            rms_hip_torque_nm=float(cells[i, 0]),
            rms_knee_torque_nm=float(cells[i, 1]),
            rms_ankle_torque_nm=float(cells[i, 2]),
            percent=float(percent[i]),
        )
        for i, (label, unit, states) in enumerate(_TABLE2_STATES)
    )


def table3(rows: Sequence[Table2Row]) -> tuple[Table3Row, ...]:
    """Table 3 of the paper: leg-joint angles, hip position and torso rows of Table 2 summed.

    Raises:
        ScoringError: ``rows`` is not the twelve rows of ``table2``.
    """
    if [row.state for row in rows] != [label for label, _, _ in _TABLE2_STATES]:
        raise ScoringError("table3 needs the twelve rows of table2, in order")
    return tuple(
        Table3Row(
            group=group,
            rms_hip_torque_nm=sum(rows[i].rms_hip_torque_nm for i in members),
            rms_knee_torque_nm=sum(rows[i].rms_knee_torque_nm for i in members),
            rms_ankle_torque_nm=sum(rows[i].rms_ankle_torque_nm for i in members),
            percent=sum(rows[i].percent for i in members),
        )
        for group, members in _TABLE3_GROUPS
    )


def _aligned(cells: list[list[str]]) -> list[str]:
    """Rows of cells as lines: first column left, the others right aligned, a rule below."""
    widths = [max(len(row[i]) for row in cells) for i in range(len(cells[0]))]

    def line(row: list[str]) -> str:
        rest = (cell.rjust(width) for cell, width in zip(row[1:], widths[1:], strict=True))
        return "  ".join([row[0].ljust(widths[0]), *rest]).rstrip()

    return [line(cells[0]), "  ".join("-" * w for w in widths), *(line(r) for r in cells[1:])]


def format_table2(rows: Sequence[Table2Row], groups: Sequence[Table3Row] = ()) -> str:
    """Table 2 as aligned text, in the paper's columns; Table 3's groups below when given."""
    head = [
        "State feedback",
        "RMS state error",
        "RMS hip torque [N m]",
        "RMS knee torque [N m]",
        "RMS ankle torque [N m]",
        "% all torque",
    ]
    cells = [head] + [
        [
            f"{row.state} ({row.unit})",
            f"{row.rms_error:.2e}",
            f"{row.rms_hip_torque_nm:.2f}",
            f"{row.rms_knee_torque_nm:.2f}",
            f"{row.rms_ankle_torque_nm:.2f}",
            f"{row.percent:.2f}",
        ]
        for row in rows
    ]
    lines = _aligned(cells)
    if groups:
        group_cells = [["State feedback (group)", *head[2:]]] + [
            [
                g.group,
                f"{g.rms_hip_torque_nm:.2f}",
                f"{g.rms_knee_torque_nm:.2f}",
                f"{g.rms_ankle_torque_nm:.2f}",
                f"{g.percent:.2f}",
            ]
            for g in groups
        ]
        lines += ["", *_aligned(group_cells)]
    return "\n".join(lines)


@dataclass(frozen=True)
class Walker9Series:
    """The aligned samples of one walker9 run that the scores need.

    Sample ``k`` is the state at ``t_k``, from which the command of control period ``k`` (from
    ``t_k`` to ``t_{k+1}``) was computed; the torque arrays have one row per period, i.e. one
    fewer than the states.

    Attributes:
        t_s: State sample times, s, shape (n,), non-decreasing, n >= 2.
        q, qd: True coordinates and rates, shape (n, 9) (``COORDINATE_NAMES``).
        q_ref, qd_ref: The optimal gait ``x_o`` at ``t_k``, shape (n, 9).
        torque: The six joint torques applied over each period, N m, shape (n - 1, 6).
        u_ff: The optimal gait's torque ``u_o(t_k)`` of each period, N m, shape (n - 1, 6).

    Raises:
        ScoringError: Shapes disagree, fewer than two samples, or time runs backwards.
    """

    t_s: FloatArray
    q: FloatArray
    qd: FloatArray
    q_ref: FloatArray
    qd_ref: FloatArray
    torque: FloatArray
    u_ff: FloatArray

    def __post_init__(self) -> None:
        t = _array("t_s", self.t_s, (None,))
        n = t.shape[0]
        if n < 2:
            raise ScoringError(f"a walker9 run needs at least two samples, got {n}")
        if np.any(np.diff(t) < 0.0):
            raise ScoringError("t_s must be non-decreasing")
        for name in ("q", "qd", "q_ref", "qd_ref"):
            _array(name, getattr(self, name), (n, NQ))
        for name in ("torque", "u_ff"):
            _array(name, getattr(self, name), (n - 1, N_JOINTS))

    @property
    def error(self) -> FloatArray:
        """``y = x - x_o`` at every sample, (n, 18)."""
        return state_error(self.q, self.qd, self.q_ref, self.qd_ref)


def series_from_trajectory(traj: Trajectory) -> Walker9Series:
    """The series of a headless walker9 run.

    Period ``k``'s torque is ``effort_applied[k + 1]`` (the plant reports the effort held over
    the period ending at each state), its feedforward ``u_ff[k]``.

    Raises:
        ScoringError: The trajectory is not a walker9 run.
    """
    if tuple(traj.joint_names) != COORDINATE_NAMES:
        raise ScoringError(
            f"not a walker9 run: joints {list(traj.joint_names)}, expected {list(COORDINATE_NAMES)}"
        )
    return Walker9Series(
        t_s=np.asarray(traj.t_ns, dtype=np.float64) * 1e-9,
        q=traj.q,
        qd=traj.qd,
        q_ref=traj.q_ref,
        qd_ref=traj.qd_ref,
        torque=traj.effort_applied[1:, 3:],
        u_ff=traj.u_ff[:-1],
    )


def is_walker9_run(run: RunData) -> bool:
    """Whether ``run`` holds every walker9 coordinate (a bag names its model only so)."""
    return set(COORDINATE_NAMES) <= set(run.joint_names)


def series_from_run_data(run: RunData, reference: OptimalGait | None = None) -> Walker9Series:
    """The series of a scored run (a bag, or ``run_data_from_trajectory``).

    ``RunData`` carries no feedforward, so ``u_o(t_k)`` is taken from ``reference`` (default:
    the packaged optimal gait with enough cycles to cover the run, which is the controller's
    feedforward for every ``pd`` run on walker9). Columns are matched by joint name.

    Raises:
        ScoringError: The run lacks a walker9 coordinate.
    """
    index = {name: i for i, name in enumerate(run.joint_names)}
    missing = [name for name in COORDINATE_NAMES if name not in index]
    if missing:
        raise ScoringError(f"not a walker9 run: joints {missing} missing")
    cols = [index[name] for name in COORDINATE_NAMES]
    t = run.t_s
    gait = _default_reference(float(t[-1])) if reference is None else reference
    return Walker9Series(
        t_s=t,
        q=run.q[:, cols],
        qd=run.qd[:, cols],
        q_ref=run.q_ref[:, cols],
        qd_ref=run.qd_ref[:, cols],
        torque=run.effort[1:, cols[3:]],
        u_ff=np.asarray(gait.feedforward_many(t[:-1]), dtype=np.float64),
    )


def _json_float(value: float) -> float | None:
    """NaN and infinities are not JSON; report them as null."""
    return value if math.isfinite(value) else None


@dataclass(frozen=True)
class Walker9Scores:
    """The paper's scores of one run (definitions in the module docstring).

    Attributes:
        time_to_fall_sd_s: First time hip height left the optimal curve by more than
            ``n_sd * hip_y_sd_m``, s; ``None``: never.
        time_to_fall_height_s: First time the hip was below ``fall_height_m``, s; ``None``: never.
        hip_y_sd_m: The SD of the fall rule, m.
        n_sd: How many SDs make a fall.
        fall_height_m: The height rule's threshold, m.
        peak_hip_y_deviation_sd: ``max_t |y_hip - y_hip,o| / hip_y_sd_m`` over the run.
        duration_s: Last sample time minus first, s.
        rms_total_torque_nm: Sum over the six joints of the RMS applied torque, N m.
        rms_feedback_torque_nm: The same for ``u - u_o``, N m.
        rms_total_torque_per_joint_nm: The six RMS values summed above (``TORQUE_NAMES``).
        rms_feedback_torque_per_joint_nm: Likewise for the feedback torque.
        rms_state_error: 18 RMS errors (``STATE_NAMES``; m, rad, m/s, rad/s).
        contributions_nm: ``C_kj``, 6 rows (joints) of 18 (states), N m; ``None`` without a gain.
        contribution_shares: 18 shares summing to 1; ``None`` without a gain.
    """

    time_to_fall_sd_s: float | None
    time_to_fall_height_s: float | None
    hip_y_sd_m: float
    n_sd: float
    fall_height_m: float
    peak_hip_y_deviation_sd: float
    duration_s: float
    rms_total_torque_nm: float
    rms_feedback_torque_nm: float
    rms_total_torque_per_joint_nm: tuple[float, ...]
    rms_feedback_torque_per_joint_nm: tuple[float, ...]
    rms_state_error: tuple[float, ...]
    contributions_nm: tuple[tuple[float, ...], ...] | None = None
    contribution_shares: tuple[float, ...] | None = None

    def table2(self) -> tuple[Table2Row, ...] | None:
        """The paper's Table 2 for this run, or ``None`` without a gain."""
        if self.contributions_nm is None:
            return None
        return table2(np.array(self.rms_state_error), np.array(self.contributions_nm))

    def to_dict(self) -> dict[str, object]:
        """Plain JSON-ready data, units in the keys, NaN as ``None``."""
        rows = self.table2()
        return {
            "time_to_fall_sd_s": self.time_to_fall_sd_s,
            "time_to_fall_height_s": self.time_to_fall_height_s,
            "hip_y_sd_m": self.hip_y_sd_m,
            "n_sd": self.n_sd,
            "fall_height_m": self.fall_height_m,
            "peak_hip_y_deviation_sd": _json_float(self.peak_hip_y_deviation_sd),
            "duration_s": self.duration_s,
            "rms_total_torque_nm": _json_float(self.rms_total_torque_nm),
            "rms_feedback_torque_nm": _json_float(self.rms_feedback_torque_nm),
            "rms_total_torque_per_joint_nm": dict(
                zip(TORQUE_NAMES, map(_json_float, self.rms_total_torque_per_joint_nm), strict=True)
            ),
            "rms_feedback_torque_per_joint_nm": dict(
                zip(
                    TORQUE_NAMES,
                    map(_json_float, self.rms_feedback_torque_per_joint_nm),
                    strict=True,
                )
            ),
            "rms_state_error": dict(
                zip(STATE_NAMES, map(_json_float, self.rms_state_error), strict=True)
            ),
            "contributions_nm": None
            if self.contributions_nm is None
            else {
                joint: dict(zip(STATE_NAMES, map(_json_float, row), strict=True))
                for joint, row in zip(TORQUE_NAMES, self.contributions_nm, strict=True)
            },
            "contribution_shares": None
            if self.contribution_shares is None
            else dict(zip(STATE_NAMES, map(_json_float, self.contribution_shares), strict=True)),
            "table2": None
            if rows is None
            else [
                {
                    "state": row.state,
                    "unit": row.unit,
                    "rms_error": _json_float(row.rms_error),
                    "rms_hip_torque_nm": _json_float(row.rms_hip_torque_nm),
                    "rms_knee_torque_nm": _json_float(row.rms_knee_torque_nm),
                    "rms_ankle_torque_nm": _json_float(row.rms_ankle_torque_nm),
                    "percent": _json_float(row.percent),
                }
                for row in rows
            ],
        }

    def format_table(self) -> str:
        """The scores as text: fall times, effort, then Tables 2 and 3 when there is a gain."""

        def when(t: float | None) -> str:
            return "none" if t is None else f"{t:.4g} s"

        lines = [
            f"time to fall, hip height off the optimal by > {self.n_sd:g} SD "
            f"({self.n_sd * self.hip_y_sd_m:.4g} m): {when(self.time_to_fall_sd_s)} "
            f"(peak deviation {self.peak_hip_y_deviation_sd:.3g} SD)",
            f"time to fall, hip below {self.fall_height_m:g} m: {when(self.time_to_fall_height_s)}",
            f"RMS torque summed over the six joints [N m]: total {self.rms_total_torque_nm:.4g}, "
            f"feedback {self.rms_feedback_torque_nm:.4g} (over {self.duration_s:.4g} s)",
        ]
        rows = self.table2()
        if rows is None:
            lines.append("RMS state errors (m, rad, m/s, rad/s):")
            lines += [
                f"  {name}: {value:.3e}"
                for name, value in zip(STATE_NAMES, self.rms_state_error, strict=True)
            ]
        else:
            lines += ["", format_table2(rows, table3(rows))]
        return "\n".join(lines)


def score_series(
    series: Walker9Series,
    gain: ArrayLike | None = None,
    hip_y_sd_m: float | None = None,
    n_sd: float = FALL_N_SD,
    fall_height_m: float = FALL_HEIGHT_M,
) -> Walker9Scores:
    """The scores of aligned walker9 samples.

    Args:
        series: The run.
        gain: ``K`` of ``v = -K y`` for the contributions: (6, 18), or (n - 1, 6, 18) one per
            control period (the state at its start); ``None``: no contributions. For ``pd``
            use ``pd_gain_matrix``. The contributions use the TRUE state error; a law fed noisy
            measurements produced its torque from those instead.
        hip_y_sd_m: The fall rule's SD, m (default: ``hip_height_sd_m()`` of the packaged gait).
        n_sd: SDs that make a fall (the paper: 20).
        fall_height_m: The height rule, m (default 0.75; the plant's end of run is 0.6).

    Returns:
        The scores.

    Raises:
        ScoringError: A bad gain shape or SD.
    """
    sd = _packaged_hip_height_sd_m() if hip_y_sd_m is None else hip_y_sd_m
    t = series.t_s
    hip, hip_ref = series.q[:, HIP_Y], series.q_ref[:, HIP_Y]
    fall_sd = time_to_fall_sd(t, hip, hip_ref, sd, n_sd)
    fall_height = time_to_fall_height(t, hip, fall_height_m)
    deviation = np.abs(hip - hip_ref) / sd
    peak = float(np.max(deviation)) if np.any(np.isfinite(deviation)) else math.nan
    total = rms(series.torque)
    feedback = rms(series.torque - series.u_ff)
    error = series.error
    contributions = shares = None
    if gain is not None:
        c = feedback_contributions(gain, error[:-1])  # the states the commands came from
        contributions = tuple(tuple(float(v) for v in row) for row in c)
        shares = tuple(float(v) for v in contribution_shares(c))
    return Walker9Scores(
        time_to_fall_sd_s=fall_sd,
        time_to_fall_height_s=fall_height,
        hip_y_sd_m=float(sd),
        n_sd=float(n_sd),
        fall_height_m=float(fall_height_m),
        peak_hip_y_deviation_sd=peak,
        duration_s=float(t[-1] - t[0]),
        rms_total_torque_nm=float(np.sum(total)),
        rms_feedback_torque_nm=float(np.sum(feedback)),
        rms_total_torque_per_joint_nm=tuple(float(v) for v in total),
        rms_feedback_torque_per_joint_nm=tuple(float(v) for v in feedback),
        rms_state_error=tuple(float(v) for v in rms(error)),
        contributions_nm=contributions,
        contribution_shares=shares,
    )


def score_walker9(
    run: Trajectory | RunData,
    gain: ArrayLike | None = None,
    *,
    hip_y_sd_m: float | None = None,
    reference: OptimalGait | None = None,
) -> Walker9Scores:
    """The paper's scores of a headless ``Trajectory`` or a ``RunData`` (bag) of walker9.

    Both give the same scores for the same run (``RunData``'s feedforward is recomputed from
    ``reference``; a ``Trajectory`` carries its own).

    Args:
        run: The run.
        gain: ``K`` for the contributions (see ``score_series``); ``None``: none.
        hip_y_sd_m: The fall rule's SD, m (default: from ``reference``).
        reference: The optimal gait (default: the packaged one).

    Raises:
        ScoringError: Not a walker9 run, or a bad gain.
    """
    if isinstance(run, RunData):
        series = series_from_run_data(run, reference)
    else:
        series = series_from_trajectory(run)
    sd = hip_y_sd_m
    if sd is None and reference is not None:
        sd = hip_height_sd_m(reference)
    return score_series(series, gain, sd)
