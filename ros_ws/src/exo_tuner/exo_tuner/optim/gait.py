"""walker9's optimal periodic gait by direct collocation (Nataraj & van den Bogert 2017, s. 2.2).

Source: ``shared/papers/nataraj_vandenbogert_2017_lqr_walking.md`` section 2.2 (after its ref. 23,
Ackermann & van den Bogert 2010): minimize the squared tracking deviations from Winter's joint
angles and ground reaction forces plus a torque-effort term, subject to the dynamics, periodic
with the forward translation, 1.325 m/s over a 1.1396 s cycle, by direct collocation with
backward Euler.

Formulation (the choices where the paper is silent are stated here and tested):

* Left-right symmetry, as the original did: ``N`` nodes over the half cycle ``T/2`` (``N = 50``:
  the paper's 100 nodes over the cycle), ``h = T / (2 N)``. Unknowns are the states ``x_i``
  (18) and joint torques ``u_i`` (6) at ``t_i = i h``, ``i = 0 .. N-1``; node ``N`` is node 0
  mirrored (right and left joints exchanged) and moved forward by ``speed T / 2``, which makes
  the gait periodic and sets its mean speed.
* Dynamics, backward Euler: ``x_(i+1) - x_i - h f(x_(i+1), u_(i+1)) = 0`` for ``i = 0 .. N-1``,
  with ``f`` the plant's model (``Walker9Model``: contact, passive moments) and its Jacobian from
  ``Walker9Model.linearize`` (Pinocchio's ABA derivatives plus the analytic partials of the
  contact and passive forces, which ABA's derivatives treat as constant).
* Objective: ``J = mean_i [ mean_k ((q_ik - q_W,ik) / sd_q,ik)^2 + w_F mean_k ((F_ik - F_W,ik) /
  sd_F,ik)^2 ] + w_u mean_ik (u_ik / u_ref)^2``: the six joint angles and both feet's fore-aft
  and vertical forces (body weights) against Winter's means, each normalized by Winter's SD at
  that instant (the CSV's variance columns; an SD below 0.05 BW or 2 deg is raised to it, so a
  near-zero spread does not dominate). Winter's 2 %-spaced nodes are interpolated by their
  periodic Fourier fits (``exo_plant.references.winter``). The right side at ``t_i`` tracks
  Winter's right columns at ``t_i``, the left side Winter's left columns; symmetry supplies the
  second half. Defaults ``w_F = 1``, ``w_u = 1``, ``u_ref = 100 N m`` (a balance we chose: the
  paper gives no weights, only that the trajectories be "smooth, efficient, and realistic").
  The ground reaction's derivatives are central finite differences of
  ``Walker9Model.ground_reaction`` (the contact law only).
* Solver: scipy's SLSQP (SQP, dense BFGS Hessian; the analytic sparse Jacobian densified,
  900 x 1200) by default, or ``trust-constr`` (trust-region SQP with the sparse Jacobian and
  BFGS Hessians), both with the exact objective gradient. On the default problem SLSQP
  converges where ``trust-constr`` stalls (README). The first-order optimality is reported the
  same way for both (``kkt_residual``). Variables are scaled (positions 0.1, velocities 1,
  torques 100). The initial guess is the original model's optimal
  gait (``exo_plant.references.walker9``), sampled at the nodes.
"""

from __future__ import annotations

import csv
import io
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import scipy.optimize
import scipy.sparse

from exo_core.units import FloatArray
from exo_plant.models.walker9 import CONTACT_POINT_NAMES, NQ, NU, Walker9Model
from exo_plant.references.walker9 import (
    COORDINATE_COLUMNS,
    MIRROR_Q,
    MIRROR_U,
    SPEED_M_S,
    TORQUE_COLUMNS,
    packaged_text,
    read_columns,
)
from exo_plant.references.winter import STRIDE_S, load_winter
from exo_tuner.errors import ExoTunerError

NX = 2 * NQ
_MIRROR_X = np.concatenate((MIRROR_Q, NQ + np.array(MIRROR_Q)))
_MIRROR_U = np.array(MIRROR_U)
_STATE_COLUMNS = (*COORDINATE_COLUMNS, *(f"{c}_dot" for c in COORDINATE_COLUMNS))
_ANGLES = ("hip_flexion", "knee_angle", "ankle_angle")
_SD_FLOOR_RAD = np.radians(2.0)
_SD_FLOOR_BW = 0.05
SOLVERS = ("slsqp", "trust-constr")


@dataclass(frozen=True)
class GaitSettings:
    """The optimal control problem's settings (stored with the result)."""

    nodes: int = 50  # per half cycle
    cycle_s: float = STRIDE_S
    speed_m_s: float = SPEED_M_S
    grf_weight: float = 1.0
    effort_weight: float = 1.0
    torque_ref_n_m: float = 100.0
    max_iter: int = 1000
    tol: float = 1e-10
    solver: str = "slsqp"

    def __post_init__(self) -> None:
        if self.nodes < 4:
            raise ExoTunerError(f"nodes must be >= 4, got {self.nodes}")
        for name in ("cycle_s", "speed_m_s", "torque_ref_n_m", "tol"):
            if not getattr(self, name) > 0.0:
                raise ExoTunerError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.solver not in SOLVERS:
            raise ExoTunerError(f"solver must be one of {', '.join(SOLVERS)}, got {self.solver!r}")
        for name in ("grf_weight", "effort_weight"):
            if not getattr(self, name) >= 0.0:
                raise ExoTunerError(f"{name} must be >= 0, got {getattr(self, name)}")

    @property
    def h_s(self) -> float:
        """Node spacing, s."""
        return 0.5 * self.cycle_s / self.nodes


@dataclass(frozen=True)
class GaitResult:
    """The optimal half cycle and how the solver got there."""

    settings: GaitSettings
    t_s: FloatArray  # (N,)
    x: FloatArray  # (N, 18)
    u: FloatArray  # (N, 6)
    objective: float
    tracking: float
    effort: float
    max_violation: float  # max |backward Euler residual| over the nodes, state units (m, rad, /s)
    optimality: float  # kkt_residual: max |Lagrangian gradient| (scaled z), least-sq. multipliers
    iterations: int
    wall_s: float
    solver: str
    message: str


class GaitProblem:
    """Objective, constraints and their derivatives over ``z = [x_0 .. x_(N-1), u_0 .. u_(N-1)]``.

    ``z`` is in scaled units: ``x / x_scale``, ``u / u_scale``.
    """

    def __init__(self, settings: GaitSettings, model: Walker9Model | None = None) -> None:
        self.s = settings
        self.model = model if model is not None else Walker9Model()
        n = settings.nodes
        self.n = n
        self.x_scale = np.concatenate((np.full(NQ, 0.1), np.full(NQ, 1.0)))
        self.u_scale = np.full(NU, 100.0)
        self.scale = np.concatenate((np.tile(self.x_scale, n), np.tile(self.u_scale, n)))
        self.t: FloatArray = np.arange(n, dtype=np.float64) * settings.h_s
        self.shift = np.zeros(NX)
        self.shift[0] = settings.speed_m_s * 0.5 * settings.cycle_s
        self.body_weight_n = self.model.total_mass_kg * self.model.params.gravity_m_s2
        self._targets()

    # --- data --------------------------------------------------------------------------------

    def _targets(self) -> None:
        """Winter's means and SDs at the node times: angles (N, 6) and forces (N, 4)."""
        winter = load_winter()
        names, force_names = [], []
        for side in ("r", "l"):
            names += [f"{a}_{side}" for a in _ANGLES]
            force_names += [f"GRF_x_{side}", f"GRF_y_{side}"]

        def at(cols: list[str]) -> FloatArray:
            return np.asarray(winter.series(tuple(cols)).evaluate(self.t)[0])

        self.q_target = at([f"{c}_mean" for c in names])
        self.q_sd = np.maximum(
            np.sqrt(np.maximum(at([f"{c}_var" for c in names]), 0.0)), _SD_FLOOR_RAD
        )
        self.f_target = at([f"{c}_mean" for c in force_names])
        self.f_sd = np.maximum(
            np.sqrt(np.maximum(at([f"{c}_var" for c in force_names]), 0.0)), _SD_FLOOR_BW
        )

    def initial_guess(self) -> FloatArray:
        """The original model's optimal gait at the nodes (scaled).

        In the spline reading (rates from a spline through the positions,
        ``exo_plant.references.walker9``): the guess the packaged gait was made from, kept so
        that ``exo gait optimize`` still reproduces it. The solve makes the states consistent.
        """
        from exo_plant.references.walker9 import Walker9Reference

        ref = Walker9Reference(1, gait="original_spline")
        s = ref.sample_many(self.t)
        x = np.hstack((s.q, s.qd))
        u = ref.feedforward_many(self.t)
        return self.pack(x, u)

    def pack(self, x: FloatArray, u: FloatArray) -> FloatArray:
        """``z`` of states (N, 18) and torques (N, 6)."""
        z: FloatArray = np.concatenate((x.ravel(), u.ravel())) / self.scale
        return z

    def unpack(self, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        """States (N, 18) and torques (N, 6) of ``z``."""
        v = z * self.scale
        n = self.n
        return v[: n * NX].reshape(n, NX), v[n * NX :].reshape(n, NU)

    # --- objective ---------------------------------------------------------------------------

    def _grf(self, x: FloatArray) -> FloatArray:
        """Fore-aft and vertical force of each foot, body weights, (N, 4)."""
        g = np.array([self.model.ground_reaction(xi[:NQ], xi[NQ:]) for xi in x])
        return g[:, [0, 1, 3, 4]] / self.body_weight_n

    def _grf_jacobian(self, x: FloatArray) -> FloatArray:
        """``d grf / d x`` per node by central differences, (N, 4, 18)."""
        out = np.zeros((self.n, 4, NX))
        for i, xi in enumerate(x):
            for j in range(NX):
                step = 1e-6 * self.x_scale[j]
                hi, lo = xi.copy(), xi.copy()
                hi[j] += step
                lo[j] -= step
                gh = self.model.ground_reaction(hi[:NQ], hi[NQ:])[[0, 1, 3, 4]]
                gl = self.model.ground_reaction(lo[:NQ], lo[NQ:])[[0, 1, 3, 4]]
                out[i, :, j] = (gh - gl) / (2.0 * step * self.body_weight_n)
        return out

    def terms(self, z: FloatArray) -> tuple[float, float]:
        """``(tracking, effort)`` of ``J``."""
        x, u = self.unpack(z)
        eq = (x[:, 3:NQ] - self.q_target) / self.q_sd
        ef = (self._grf(x) - self.f_target) / self.f_sd
        tracking = float(np.mean(eq**2) + self.s.grf_weight * np.mean(ef**2))
        effort = float(self.s.effort_weight * np.mean((u / self.s.torque_ref_n_m) ** 2))
        return tracking, effort

    def objective(self, z: FloatArray) -> float:
        """``J``."""
        tracking, effort = self.terms(z)
        return tracking + effort

    def gradient(self, z: FloatArray) -> FloatArray:
        """``dJ / dz``."""
        x, u = self.unpack(z)
        n = self.n
        gx = np.zeros((n, NX))
        eq = (x[:, 3:NQ] - self.q_target) / self.q_sd
        gx[:, 3:NQ] += 2.0 * eq / self.q_sd / eq.size
        ef = (self._grf(x) - self.f_target) / self.f_sd
        jf = self._grf_jacobian(x)
        gx += np.einsum("nk,nkj->nj", 2.0 * self.s.grf_weight * ef / self.f_sd / ef.size, jf)
        gu = 2.0 * self.s.effort_weight * u / self.s.torque_ref_n_m**2 / u.size
        grad: FloatArray = np.concatenate((gx.ravel(), gu.ravel())) * self.scale
        return grad

    # --- dynamics ----------------------------------------------------------------------------

    def _next(self, x: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Nodes ``1 .. N`` (node ``N`` = node 0 mirrored and moved on)."""
        x_end = x[0][_MIRROR_X] + self.shift
        return np.vstack((x[1:], x_end)), np.vstack((u[1:], u[0][_MIRROR_U]))

    def _f(self, x: FloatArray, u: FloatArray) -> FloatArray:
        return np.concatenate((x[NQ:], self.model.acceleration(x[:NQ], x[NQ:], u)))

    def constraints(self, z: FloatArray) -> FloatArray:
        """Backward Euler residuals, (N * 18,), divided by the state scale."""
        x, u = self.unpack(z)
        xn, un = self._next(x, u)
        res = np.array([xn[i] - x[i] - self.s.h_s * self._f(xn[i], un[i]) for i in range(self.n)])
        out: FloatArray = (res / self.x_scale).ravel()
        return out

    def jacobian(self, z: FloatArray) -> scipy.sparse.csr_matrix:
        """Sparse ``d constraints / d z``."""
        x, u = self.unpack(z)
        xn, un = self._next(x, u)
        n, h = self.n, self.s.h_s
        rows, cols, vals = [], [], []
        eye = np.eye(NX)
        px = eye[_MIRROR_X]  # d x_N / d x_0
        pu = np.eye(NU)[_MIRROR_U]

        def block(r0: int, c0: int, m: FloatArray) -> None:
            rr, cc = np.nonzero(m)
            rows.append(r0 + rr)
            cols.append(c0 + cc)
            vals.append(m[rr, cc])

        u0 = n * NX
        for i in range(n):
            a, b = self.model.linearize(xn[i][:NQ], xn[i][NQ:], un[i])
            d_next = eye - h * a
            d_u = -h * b
            j = i + 1
            r0 = i * NX
            block(r0, i * NX, -eye)
            if j < n:
                block(r0, j * NX, d_next)
                block(r0, u0 + j * NU, d_u)
            else:
                block(r0, 0, d_next @ px)
                block(r0, u0, d_u @ pu)
        jac = scipy.sparse.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(n * NX, n * (NX + NU)),
        )
        # Rows / x_scale, columns * scale.
        return (
            scipy.sparse.diags(1.0 / np.tile(self.x_scale, n))
            @ jac
            @ scipy.sparse.diags(self.scale)
        )


def kkt_residual(problem: GaitProblem, z: FloatArray) -> float:
    """``max |grad J + A^T lambda|`` with the least-squares multipliers ``lambda`` (scaled ``z``).

    The first-order optimality of an equality-constrained problem, the same measure for every
    solver (``trust-constr`` reports its own version of it as ``optimality``).
    """
    g = problem.gradient(z)
    a = problem.jacobian(z).toarray()
    lam, *_ = np.linalg.lstsq(a.T, -g, rcond=None)
    return float(np.abs(g + a.T @ lam).max())


def optimize_gait(
    settings: GaitSettings,
    z0: FloatArray | None = None,
    progress: Callable[[int], None] | None = None,
) -> GaitResult:
    """Solve the problem from the original gait (or ``z0``) with ``settings.solver``.

    ``progress`` gets the number of iterations done after each one (scipy's ``callback``).

    ``slsqp`` (default): scipy's SLSQP, sequential quadratic programming with a dense BFGS
    Hessian of the Lagrangian; the sparse Jacobian is handed over densified (900 x 1200 at the
    default size). ``trust-constr``: scipy's trust-region SQP with the sparse Jacobian and BFGS
    Hessians. Measured on the default problem (README): SLSQP converges in minutes where
    ``trust-constr`` stalls far from the optimum.
    """
    problem = GaitProblem(settings)
    start = problem.initial_guess() if z0 is None else z0
    iterations = [0]

    def callback(*_: object) -> None:
        iterations[0] += 1
        if progress is not None:
            progress(iterations[0])

    t0 = time.perf_counter()
    if settings.solver == "slsqp":
        res = scipy.optimize.minimize(
            problem.objective,
            start,
            jac=problem.gradient,
            method="SLSQP",
            constraints=[
                {
                    "type": "eq",
                    "fun": problem.constraints,
                    "jac": lambda z: problem.jacobian(z).toarray(),
                }
            ],
            options={"maxiter": settings.max_iter, "ftol": settings.tol},
            callback=callback,
        )
        solver = "scipy.optimize.minimize(method='SLSQP'), dense BFGS SQP, analytic Jacobian"
    else:
        constraint = scipy.optimize.NonlinearConstraint(
            problem.constraints, 0.0, 0.0, jac=problem.jacobian, hess=scipy.optimize.BFGS()
        )
        res = scipy.optimize.minimize(
            problem.objective,
            start,
            jac=problem.gradient,
            hess=scipy.optimize.BFGS(),
            constraints=[constraint],
            method="trust-constr",
            options={"maxiter": settings.max_iter, "gtol": settings.tol, "xtol": 1e-12},
            callback=callback,
        )
        solver = "scipy.optimize.minimize(method='trust-constr'), sparse constraint Jacobian, BFGS"
    wall = time.perf_counter() - t0
    x, u = problem.unpack(res.x)
    tracking, effort = problem.terms(res.x)
    violation = float(
        np.abs(problem.constraints(res.x) * np.tile(problem.x_scale, settings.nodes)).max()
    )
    return GaitResult(
        settings=settings,
        t_s=problem.t.copy(),
        x=x,
        u=u,
        objective=float(res.fun),
        tracking=tracking,
        effort=effort,
        max_violation=violation,
        optimality=kkt_residual(problem, res.x),
        iterations=int(res.nit),
        wall_s=wall,
        solver=solver,
        message=str(res.message),
    )


def write_gait(result: GaitResult, path: Path) -> None:
    """The half cycle as CSV (the packaged layout), the settings and solver report as comments."""
    buf = io.StringIO()
    for key, value in asdict(result.settings).items():
        buf.write(f"# {key}: {value}\n")
    keys = (
        "objective",
        "tracking",
        "effort",
        "max_violation",
        "optimality",
        "iterations",
        "wall_s",
    )
    for key in keys:
        buf.write(f"# {key}: {getattr(result, key)}\n")
    buf.write(f"# solver: {result.solver}\n# message: {result.message}\n")
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["t", *_STATE_COLUMNS, *TORQUE_COLUMNS])
    for t, xi, ui in zip(result.t_s, result.x, result.u, strict=True):
        writer.writerow(
            [repr(float(t)), *(repr(float(v)) for v in xi), *(repr(float(v)) for v in ui)]
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(buf.getvalue())


def read_gait(path: Path | None = None) -> tuple[FloatArray, FloatArray]:
    """States (N, 18) and torques (N, 6) of a written gait (default: the packaged one)."""
    text = packaged_text("project") if path is None else Path(path).read_text()
    return read_columns(text, _STATE_COLUMNS), read_columns(text, TORQUE_COLUMNS)


_STICK = ("hip", "knee_r", "ankle_r", "heel_r", "toe_r", "ankle_r")  # one leg's outline


def plot_gait(result: GaitResult, problem: GaitProblem, path: Path) -> None:
    """Joint angles over the cycle against Winter's mean +- SD, and a stick-figure strip."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = problem.n
    # The full cycle: the half cycle, then its mirror image.
    x_full = np.vstack((result.x, result.x[:, _MIRROR_X] + problem.shift))
    t_full: FloatArray = np.arange(2 * n, dtype=np.float64) * problem.s.h_s
    winter = load_winter()
    fig = plt.figure(figsize=(11.0, 8.0))
    grid = fig.add_gridspec(3, 3, height_ratios=(1.0, 1.0, 1.2))
    for k, angle in enumerate(_ANGLES):
        for row, side in enumerate(("r", "l")):
            ax = fig.add_subplot(grid[row, k])
            series = winter.series((f"{angle}_{side}_mean", f"{angle}_{side}_var"))
            mean, var = np.asarray(series.evaluate(t_full)[0]).T
            sd = np.sqrt(np.maximum(var, 0.0))
            deg = np.degrees
            ax.fill_between(
                t_full, deg(mean - sd), deg(mean + sd), color="0.85", label="Winter +- SD"
            )
            ax.plot(t_full, deg(mean), color="0.4", lw=1.0, label="Winter mean")
            ax.plot(t_full, deg(x_full[:, 3 + 3 * row + k]), color="tab:blue", label="optimal")
            ax.set_title(f"{angle.replace('_', ' ')} ({side})", fontsize=9)
            ax.set_xlabel("t [s]", fontsize=8)
            ax.set_ylabel("deg", fontsize=8)
            ax.tick_params(labelsize=7)
            if row == 0 and k == 0:
                ax.legend(fontsize=7)
    ax = fig.add_subplot(grid[2, :])
    model = problem.model
    idx = {name: j for j, name in enumerate(CONTACT_POINT_NAMES)}
    for i in range(0, 2 * n, max(1, n // 6)):
        q = x_full[i, :NQ]
        pts = model.contact_point_positions(q)
        for side, color in (("r", "tab:blue"), ("l", "tab:red")):
            chain = [name.replace("_r", f"_{side}") for name in _STICK]
            xy = pts[[idx[c] for c in chain]]
            ax.plot(xy[:, 0], xy[:, 1], color=color, lw=1.0)
        top = pts[idx["hip"]] + 2.0 * (pts[idx["trunk_com"]] - pts[idx["hip"]])
        ax.plot([pts[idx["hip"], 0], top[0]], [pts[idx["hip"], 1], top[1]], color="k", lw=1.0)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_title("stick figures over the cycle (right blue, left red)", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
