"""Periodic discrete LQR about an optimal gait (Nataraj & van den Bogert 2017, eqs 2-10).

Source: ``shared/papers/nataraj_vandenbogert_2017_lqr_walking.md``, section 2.3.

* Linearization (eqs 2-4): ``y = x - x_o``, ``v = u - u_o`` and ``y' = f_x y + f_u v`` with the
  Jacobians of the model (``model.linearize``: Pinocchio's ABA derivatives plus the contact and
  passive-moment partials) at the optimal gait.
* Discretization (eqs 5-8), backward Euler over the ``N`` nodes ``t_i = i h`` of one cycle,
  ``h = T / N``: ``y_(i+1) = A_i y_i + B_i v_(i+1)`` with ``A_i = (I - h f_x(i+1))^-1`` and
  ``B_i = A_i h f_u(i+1)``, the Jacobians taken at node ``i + 1`` (node ``N`` is node 0 of the
  next cycle). ``I - h f_x`` is checked for conditioning at every node.
* Weights (eqs 9-10): ``Q_ii = phi / sigma_xi^2``, ``R_jj = 1 / sigma_uj^2``, with the standard
  deviations of the optimal states and torques about their means at the ``N`` nodes (the paper's
  "time series of states x_1 .. x_100"; the hip x series includes the forward progression, as
  the node series does). A state or torque that does not vary (sigma below ``1e-9`` of the
  largest of its kind) cannot be normalized and is refused by name.
* Gains (section 2.3.3): the discrete periodic Riccati equation
  ``P_i = Q + A_i^T P_(i+1) (A_i - B_i K_i)`` with
  ``K_i = (R + B_i^T P_(i+1) B_i)^-1 B_i^T P_(i+1) A_i`` and ``P_N = P_0``. The paper used
  MATLAB's ``dpre.m`` (after its refs 26-27); here, the simplest periodic solver: backward
  sweeps over the cycle repeated until ``P_0`` stops changing (relative change below ``tol``),
  which for a stabilizable and detectable cycle converges to the same stabilizing solution
  (tested against scipy's DARE on a constant cycle). scipy has no periodic Riccati solver.
  The sweeps taken, the final change and the residual of the periodic equation are reported
  (``PeriodicLqrDesign``); a sweep that does not converge within ``max_sweeps``, or a
  closed-loop monodromy matrix with spectral radius >= 1, raises ``DesignError`` with the
  worst node and the residual instead of handing out unconverged gains.

Use (section 2.3.3): ``v_(i+1) = -K_i y_i``. The plant runs at the control period (1 ms), far
finer than ``h`` (11.4 ms), so the law applies ``u(t) = u_o(t) - K(t) (x(t) - x_o(t))`` with
``K_i`` placed at ``t_i`` (the time of the state it multiplies) and ``K(t)`` interpolated
linearly between nodes, periodically (``GainSchedule``).

The PD counterpart (section 2.3.3): per joint, the largest absolute position and velocity gain
of that joint on its own torque over the cycle (``pd_gains``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from exo_controllers.laws.lqr import ScheduledGainLaw
from exo_core.errors import ParameterError
from exo_core.units import FloatArray
from exo_plant.models.base import Model
from exo_plant.references.base import Reference
from exo_plant.references.table import nominal_effort_many

# The Riccati sweep: relative change of P_0 between sweeps that counts as converged, and the
# most sweeps taken before giving up.
DEFAULT_TOL = 1e-10
DEFAULT_MAX_SWEEPS = 20_000
# cond(I - h f_x) above this at a node: the discretization is refused (eq. 7 inverts it).
MAX_CONDITION = 1e10
_SD_FLOOR = 1e-9


class DesignError(ParameterError):
    """A periodic LQR that cannot be designed: ill-conditioned node, no convergence, unstable."""

    def __init__(self, what: str, node: int, value: float, reason: str) -> None:
        super().__init__(what, value, f"at node {node}: {reason}")
        self.node = node


@dataclass(frozen=True)
class PeriodicLqrDesign:
    """Gains over one cycle and how they were obtained.

    Attributes:
        node_times_s: ``t_i = i h``, ``N`` values.
        gains: ``K_i``, (N, nu, nx).
        a, b: the discrete system, (N, nx, nx) and (N, nx, nu).
        q_diag, r_diag: eqs 9-10's diagonals.
        sweeps: backward sweeps until convergence.
        change: relative change of ``P_0`` in the last sweep.
        residual: ``max_i |P_i - (Q + A_i^T P_(i+1) (A_i - B_i K_i))| / max |P|`` at the end.
        spectral_radius: of the closed-loop monodromy ``prod (A_i - B_i K_i)`` (< 1: stable).
        max_condition, max_condition_node: the worst ``cond(I - h f_x)`` and where.
    """

    node_times_s: FloatArray
    gains: FloatArray
    a: FloatArray
    b: FloatArray
    q_diag: FloatArray
    r_diag: FloatArray
    sweeps: int
    change: float
    residual: float
    spectral_radius: float
    max_condition: float
    max_condition_node: int

    @property
    def period_s(self) -> float:
        """One cycle, s."""
        return float(self.node_times_s[1] * len(self.node_times_s))

    def summary(self) -> dict[str, float | int]:
        """What a report prints."""
        return {
            "nodes": len(self.node_times_s),
            "sweeps": self.sweeps,
            "change": self.change,
            "residual": self.residual,
            "spectral_radius": self.spectral_radius,
            "max_condition": self.max_condition,
            "max_condition_node": self.max_condition_node,
        }


def sd_weights(
    x_nodes: FloatArray, u_nodes: FloatArray, ratio: float
) -> tuple[FloatArray, FloatArray]:
    """Eqs 9-10: ``Q_ii = phi / sigma_x_i^2`` and ``R_jj = 1 / sigma_u_j^2`` (diagonals).

    Raises:
        ParameterError: ``ratio`` not finite and > 0, or a state or torque that does not vary.
    """
    if not (np.isfinite(ratio) and ratio > 0.0):
        raise ParameterError("qr_ratio", ratio, "must be finite and > 0")
    out = []
    for what, series in (("state", x_nodes), ("torque", u_nodes)):
        sd = np.std(np.asarray(series, dtype=float), axis=0)
        flat = np.flatnonzero(~(sd > _SD_FLOOR * max(float(sd.max()), 1e-300)))
        if flat.size:
            raise ParameterError(
                f"optimal {what} {int(flat[0])}",
                float(sd[flat[0]]),
                "does not vary: eq. 9/10 cannot normalize it by its standard deviation",
            )
        out.append(1.0 / sd**2)
    return ratio * out[0], out[1]


def backward_euler(
    fx: FloatArray, fu: FloatArray, h: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Eqs 7-8 at every node: ``A_i``, ``B_i`` and ``cond(I - h f_x)``, Jacobians of node i + 1.

    ``fx`` (N, nx, nx) and ``fu`` (N, nx, nu) are the Jacobians at nodes ``1 .. N``
    (``fx[i]`` belongs to ``A_i``).

    Raises:
        DesignError: ``I - h f_x`` at a node is singular or worse conditioned than
            ``MAX_CONDITION`` (the node named is ``i + 1``, where the Jacobian was taken).
    """
    n, nx = fx.shape[0], fx.shape[1]
    lhs = np.eye(nx) - h * fx
    cond = np.linalg.cond(lhs)
    bad = np.flatnonzero(~(cond <= MAX_CONDITION))
    if bad.size:
        i = int(bad[np.argmax(np.nan_to_num(cond[bad], nan=np.inf))])
        raise DesignError(
            "I - h df/dx",
            (i + 1) % n,
            float(cond[i]),
            f"condition number {cond[i]:.3g} > {MAX_CONDITION:.0e}: the linearization is "
            "ill-conditioned (eq. 7 inverts it)",
        )
    a = np.linalg.inv(lhs)
    b = a @ (h * fu)
    return a, b, cond


def _sweep(
    a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray, p_end: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """One backward Riccati sweep from ``P_N = p_end``: ``(P_0 .. P_N, K_0 .. K_(N-1))``."""
    n = a.shape[0]
    p = np.empty((n + 1, *q.shape))
    k = np.empty((n, r.shape[0], q.shape[0]))
    p[n] = p_end
    for i in range(n - 1, -1, -1):
        pb = p[i + 1] @ b[i]
        k[i] = np.linalg.solve(r + b[i].T @ pb, pb.T @ a[i])
        pi = q + a[i].T @ (p[i + 1] @ (a[i] - b[i] @ k[i]))
        p[i] = 0.5 * (pi + pi.T)
    return p, k


def periodic_riccati(
    a: FloatArray,
    b: FloatArray,
    q_diag: FloatArray,
    r_diag: FloatArray,
    tol: float = DEFAULT_TOL,
    max_sweeps: int = DEFAULT_MAX_SWEEPS,
) -> tuple[FloatArray, int, float, float, float]:
    """Periodic gains by repeated backward sweeps: ``(K, sweeps, change, residual, rho)``.

    Starts from ``P_N = Q``. The change is ``max |P_0 - P_0_previous| / max |P_0|``.

    Raises:
        DesignError: no convergence within ``max_sweeps`` (the node named is the one whose gain
            changed most in the last sweep, the value the change), non-finite gains, or a
            closed loop that is not stable (spectral radius >= 1).
    """
    q, r = np.diag(q_diag), np.diag(r_diag)
    n = a.shape[0]
    p_end = q.copy()
    k_prev = np.zeros((n, r.shape[0], q.shape[0]))
    change = np.inf
    sweeps = 0
    for sweeps in range(1, max_sweeps + 1):
        p, k = _sweep(a, b, q, r, p_end)
        if not np.all(np.isfinite(p)):
            raise DesignError("Riccati sweep", 0, float("nan"), f"diverged at sweep {sweeps}")
        change = float(np.abs(p[0] - p_end).max() / max(np.abs(p[0]).max(), 1e-300))
        p_end, k_last = p[0], k_prev
        k_prev = k
        if change < tol:
            break
    else:
        worst = int(np.argmax(np.abs(k - k_last).reshape(n, -1).max(axis=1)))
        raise DesignError(
            "Riccati sweep",
            worst,
            change,
            f"not converged after {max_sweeps} sweeps: relative change of P_0 {change:.3g} "
            f"> tol {tol:.3g}",
        )
    # Residual of the periodic equation with P_N = P_0 and the final gains.
    res = 0.0
    for i in range(n):
        nxt = p[i + 1] if i + 1 < n else p[0]
        rhs = q + a[i].T @ (nxt @ (a[i] - b[i] @ k[i]))
        res = max(res, float(np.abs(p[i] - rhs).max()))
    residual = res / max(float(np.abs(p).max()), 1e-300)
    mono = np.eye(q.shape[0])
    for i in range(n):
        mono = (a[i] - b[i] @ k[i]) @ mono
    rho = float(np.abs(np.linalg.eigvals(mono)).max())
    if not rho < 1.0:
        raise DesignError(
            "closed-loop monodromy",
            0,
            rho,
            f"spectral radius {rho:.6g} >= 1: the periodic gains do not stabilize the gait",
        )
    return k, sweeps, change, residual, rho


def design(
    linearize: Callable[[int], tuple[FloatArray, FloatArray]],
    x_nodes: FloatArray,
    u_nodes: FloatArray,
    period_s: float,
    ratio: float,
    tol: float = DEFAULT_TOL,
    max_sweeps: int = DEFAULT_MAX_SWEEPS,
) -> PeriodicLqrDesign:
    """The whole of section 2.3 for an ``N``-node cycle.

    Args:
        linearize: ``i -> (f_x, f_u)`` at node ``i`` of the optimal gait (``i`` in ``1 .. N``,
            ``N`` being the start of the next cycle).
        x_nodes: The optimal states (N, nx) at ``t_0 .. t_(N-1)``, for eq. 9.
        u_nodes: The optimal torques (N, nu) at the same nodes, for eq. 10.
        period_s: the cycle ``T``, s.
        ratio: ``phi = Q/R``.
        tol: Convergence of the sweeps (relative change of ``P_0``).
        max_sweeps: Sweeps before giving up.
    """
    n = len(x_nodes)
    if n < 2:
        raise ParameterError("cycle_nodes", n, "must be >= 2")
    q_diag, r_diag = sd_weights(x_nodes, u_nodes, ratio)
    jac = [linearize(i + 1) for i in range(n)]
    fx = np.array([j[0] for j in jac])
    fu = np.array([j[1] for j in jac])
    h = period_s / n
    a, b, cond = backward_euler(fx, fu, h)
    k, sweeps, change, residual, rho = periodic_riccati(a, b, q_diag, r_diag, tol, max_sweeps)
    worst = int(np.argmax(cond))
    return PeriodicLqrDesign(
        node_times_s=np.arange(n, dtype=np.float64) * h,
        gains=k,
        a=a,
        b=b,
        q_diag=q_diag,
        r_diag=r_diag,
        sweeps=sweeps,
        change=change,
        residual=residual,
        spectral_radius=rho,
        max_condition=float(cond[worst]),
        max_condition_node=(worst + 1) % n,
    )


def pd_gains(gains: FloatArray, joints: Sequence[int], nq: int) -> tuple[FloatArray, FloatArray]:
    """The paper's PD counterpart of periodic gains ``(N, nu, 2 nq)``.

    Per joint ``j`` (coordinate ``joints[j]``): ``max_i |K_i[j, q_j]|`` and
    ``max_i |K_i[j, nq + q_j]|`` over the cycle.
    """
    idx = np.asarray(joints, dtype=int)
    rows = np.arange(len(idx))
    kp = np.abs(gains[:, rows, idx]).max(axis=0)
    kd = np.abs(gains[:, rows, nq + idx]).max(axis=0)
    return kp, kd


def design_for(
    model: Model,
    reference: Reference,
    ratio: float,
    n_nodes: int = 100,
    tol: float = DEFAULT_TOL,
    max_sweeps: int = DEFAULT_MAX_SWEEPS,
    feedforward: Callable[[FloatArray], FloatArray] | None = None,
) -> PeriodicLqrDesign:
    """``design`` about ``reference``'s cycle at ``n_nodes`` nodes on ``model``.

    ``feedforward`` gives ``u_o`` at many times (default: the reference's ``feedforward_many``).
    """
    if n_nodes < 2:
        raise ParameterError("cycle_nodes", n_nodes, "must be >= 2")
    period = reference.phase_duration_s
    t = np.arange(n_nodes + 1, dtype=np.float64) * (period / n_nodes)
    s = reference.sample_many(t)
    ff = feedforward if feedforward is not None else getattr(reference, "feedforward_many", None)
    if ff is None:
        raise ParameterError("reference", type(reference).__name__, "has no feedforward u_o(t)")
    u = np.asarray(ff(t))
    x = np.hstack((s.q, s.qd))

    def linearize(i: int) -> tuple[FloatArray, FloatArray]:
        return model.linearize(s.q[i], s.qd[i], u[i])

    return design(linearize, x[:n_nodes], u[:n_nodes], period, ratio, tol, max_sweeps)


class PeriodicLqr(ScheduledGainLaw):
    """``u = u_o(t) - K(t) (x - x_o(t))`` with the periodic gains of ``design``.

    ``periodic_design`` is the ``PeriodicLqrDesign`` (made with ``design_for`` when not given).
    """

    def __init__(
        self,
        model: Model,
        reference: Reference,
        ratio: float = 1.0,
        n_nodes: int = 100,
        control_period_s: float | None = None,
        periodic_design: PeriodicLqrDesign | None = None,
    ) -> None:
        super().__init__(model, reference, control_period_s)
        d = periodic_design or design_for(
            model, reference, ratio, n_nodes, feedforward=self._reference_feedforward
        )
        self.design = d
        times = np.append(d.node_times_s, reference.phase_duration_s)
        self._set_schedule(times, np.concatenate((d.gains, d.gains[:1])))

    def _reference_feedforward(self, t_s: FloatArray) -> FloatArray:
        samples = self.reference.sample_many(t_s)
        return nominal_effort_many(self.model, self.reference, t_s, samples)
