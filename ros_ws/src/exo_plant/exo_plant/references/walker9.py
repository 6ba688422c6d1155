"""walker9's optimal periodic gait, as a reference: this project's, or the original model's.

``gait="project"`` (the default): ``data/walker9_project_optimal_halfcycle.csv``, made by
``exo gait optimize`` (``exo_tuner.optim.gait``: direct collocation, backward Euler, 50 nodes over
the half cycle, tracking Winter's angles and ground reaction forces; the file's comments hold the
settings and the solver's report). ``gait="original"``:
``shared/data/walker9_original_optimal_halfcycle.csv`` (csu-hmc/gait2dem
``walksim_FINAL/result005.mat``: backward Euler, 400 nodes over the half cycle of 0.5698 s,
1.325 m/s, tracking Winter's data), copied into this package's ``data/``: the comparison and the
collocation's initial guess.

The full cycle (1.1396 s) is the half cycle followed by its mirror image: right and left joint
angles, rates and torques exchanged, and the hip moved on by ``speed * T / 2``. The six joint
torques ``u_o(t)`` are periodic cubic splines through the 2n nodes (``feedforward_many``). The
three external inputs of the original model (Fx, Fy, trunk torque) are zero all along the
optimal gait.

Two readings of the states between and at the nodes (Nataraj & van den Bogert section 2.3:
the controller is linearized about "the time series of states x_1 .. x_100" of the
collocation, which satisfy the dynamics, eq. 4):

* **stored** (``gait="project"`` or ``"original"``, the default): the collocation's own states.
  At each node the reference is the stored ``(q_i, qd_i)``; between nodes a periodic cubic
  Hermite spline (scipy's ``CubicHermiteSpline``) through the stored positions with the stored
  rates as its slopes, so ``qd`` is the derivative of ``q`` everywhere and both equal the
  stored states at the nodes. The stored rates are backward differences of the positions
  (``qd_i = (q_i - q_(i-1)) / h`` to 2e-14: backward Euler), and these states satisfy the
  collocation's dynamics residual to the solver's tolerance (tested).
* **spline** (``"project_spline"``, ``"original_spline"``; the reading before 2026-12-23): each
  coordinate less ``speed * t`` is a periodic cubic spline through the node positions, and
  ``qd`` is that spline's slope, not the stored rate. The two differ by up to 10.2 rad/s at the
  left ankle, 2.3 rad/s at the knees and 0.8 rad/s at the hips (measured on the project's gait),
  so this reading linearizes and scores at states that do not satisfy the dynamics.

In both, ``qdd`` is the spline's second derivative (piecewise linear and discontinuous at the
nodes for the Hermite reading).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from functools import cache
from importlib import resources

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from exo_core.errors import ParameterError
from exo_core.units import FloatArray
from exo_plant.gaits import GAIT_FILES, GAIT_NAMES, SPLINE_READING
from exo_plant.references.base import ReferenceSample, RepeatedMovement

HALF_CYCLE_S = 0.5698
CYCLE_S = 2.0 * HALF_CYCLE_S
SPEED_M_S = 1.325
# Column names of the gait files (positions; ``<name>_dot`` their rates in the project's file).
COORDINATE_COLUMNS = (
    "hip_x",
    "hip_y",
    "trunk",
    "rhip",
    "rknee",
    "rankle",
    "lhip",
    "lknee",
    "lankle",
)
TORQUE_COLUMNS = ("u_rhip", "u_rknee", "u_rankle", "u_lhip", "u_lknee", "u_lankle")
# Their rates: the project's file names them ``<name>_dot``, the original's ``d<name>``.
RATE_COLUMNS = {
    "project": tuple(f"{c}_dot" for c in COORDINATE_COLUMNS),
    "original": tuple(f"d{c}" for c in COORDINATE_COLUMNS),
}
MIRROR_Q = (0, 1, 2, 6, 7, 8, 3, 4, 5)  # right <-> left
MIRROR_U = (3, 4, 5, 0, 1, 2)


def gait_file_and_reading(gait: str) -> tuple[str, bool]:
    """The packaged gait of a gait name and whether it takes the spline reading (see above)."""
    if gait not in GAIT_NAMES:
        raise ParameterError("gait", gait, f"must be one of {', '.join(GAIT_NAMES)}")
    return gait.removesuffix(SPLINE_READING), gait.endswith(SPLINE_READING)


def default_gait() -> str:
    """The gait a reference uses unless told: ``project`` when packaged, else ``original``."""
    packaged = resources.files("exo_plant").joinpath(GAIT_FILES["project"]).is_file()
    return "project" if packaged else "original"


def read_columns(text: str, names: Sequence[str]) -> FloatArray:
    """The named columns of a gait CSV (``#`` lines are comments), rows of floats."""
    rows = [r for r in csv.reader(text.splitlines()) if r and not r[0].startswith("#")]
    col = {name: i for i, name in enumerate(rows[0])}
    body = np.array([[float(v) for v in r] for r in rows[1:]])
    return np.asarray(body[:, [col[c] for c in names]])


def packaged_text(gait: str) -> str:
    """The CSV of a packaged gait (a reading's name gives its gait's file)."""
    base, _ = gait_file_and_reading(gait)
    return resources.files("exo_plant").joinpath(GAIT_FILES[base]).read_text()


@cache
def _half_cycle(gait: str) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Node positions and rates (n x 9 each) and joint torques (n x 6) of a packaged half cycle."""
    base, _ = gait_file_and_reading(gait)
    text = packaged_text(base)
    return (
        read_columns(text, COORDINATE_COLUMNS),
        read_columns(text, RATE_COLUMNS[base]),
        read_columns(text, TORQUE_COLUMNS),
    )


class Walker9Reference(RepeatedMovement):
    """``x_o(t)``, ``u_o(t)`` of the original optimal gait over ``n_phases`` whole cycles."""

    def __init__(self, n_phases: int = 1, gait: str | None = None) -> None:
        if n_phases < 1:
            raise ParameterError("phases", n_phases, "must be >= 1")
        self.gait = gait or default_gait()
        _, self.spline_reading = gait_file_and_reading(self.gait)
        q_half, qd_half, u_half = _half_cycle(self.gait)
        n = len(q_half)
        period = CYCLE_S
        t = np.arange(2 * n + 1) * (HALF_CYCLE_S / n)
        second = q_half[:, MIRROR_Q].copy()
        second[:, 0] += SPEED_M_S * HALF_CYCLE_S
        q_full = np.vstack((q_half, second, q_half[:1]))
        q_full[-1, 0] += SPEED_M_S * period
        qd_full = np.vstack((qd_half, qd_half[:, MIRROR_Q], qd_half[:1]))
        u_full = np.vstack((u_half, u_half[:, MIRROR_U], u_half[:1]))
        periodic = q_full.copy()
        periodic[:, 0] -= SPEED_M_S * t
        self._q: CubicSpline | CubicHermiteSpline
        if self.spline_reading:
            self._q = CubicSpline(t, periodic, bc_type="periodic")
        else:
            slopes = qd_full.copy()
            slopes[:, 0] -= SPEED_M_S
            self._q = CubicHermiteSpline(t, periodic, slopes)
        self._u = CubicSpline(t, u_full, bc_type="periodic")
        self._period = period
        self._n = n_phases
        self._nq = 9

    def sample_many(self, t_s: FloatArray) -> ReferenceSample:
        """Rows of ``q, qd, qdd`` (held at the ends outside ``[0, duration]``)."""
        t = np.clip(np.asarray(t_s, dtype=float), 0.0, self.duration_s)
        local = np.mod(t, self._period)
        q, qd, qdd = self._q(local), self._q(local, 1), self._q(local, 2)
        q[:, 0] += SPEED_M_S * t
        qd[:, 0] += SPEED_M_S
        return ReferenceSample(np.asarray(q), np.asarray(qd), np.asarray(qdd))

    def feedforward_many(self, t_s: FloatArray) -> FloatArray:
        """The optimal gait's six joint torques ``u_o(t)``, N m, rows per time."""
        t = np.clip(np.asarray(t_s, dtype=float), 0.0, self.duration_s)
        return np.asarray(self._u(np.mod(t, self._period)))
