"""Gain-scheduled LQR about a reference trajectory (Gupta et al., eqs 15-18).

At ``n_nodes`` times per phase the model (the controller's copy) is linearized about the
reference with Pinocchio's analytical ABA derivatives, ``xdot = A x + B u`` (eq. 16); the
continuous algebraic Riccati equation ``A^T S + S A - S B R^-1 B^T S + Q = 0`` is solved at each
node and ``K = R^-1 B^T S`` (eq. 18). Between nodes ``K(t)`` is interpolated linearly, and the law
is ``u = u0(t) - K(t) (x - x0(t))`` with ``u0`` the inverse-dynamics feedforward.
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import scipy.linalg

from exo_controllers.laws.base import TrackingLaw
from exo_controllers.laws.scheduled_kernel import scheduled_command
from exo_core.errors import ParameterError
from exo_core.units import NS_PER_S, FloatArray
from exo_plant.models.base import Model
from exo_plant.references.base import Reference

_TOL = 1e-12
MAX_WEIGHT = 1e12
"""Largest weight entry: the papers' weights span 1e-3 to 1e4; a Riccati solution stops being
computable in double precision well before weights 1e12 apart (``build_law`` says so)."""


def weight_matrix(name: str, values: Sequence[float], n: int) -> FloatArray:
    """Square weight matrix from a flat parameter list.

    ``n`` values: the diagonal; ``n * n``: the full matrix, row-major; ``n (n + 1) / 2``: the upper
    triangle row by row, as the paper's eq. 20 numbers ``x1 ... x10`` for a 4 x 4 R.
    """
    v = np.asarray(values, dtype=float)
    if not (v.size == 0 or float(np.abs(v).max()) <= MAX_WEIGHT):  # NaN is not
        raise ParameterError(name, list(values), f"entries must be finite, within +-{MAX_WEIGHT:g}")
    if v.size == n:
        return np.diag(v)
    if v.size == n * n:
        m = v.reshape(n, n)
        if not np.allclose(m, m.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(m).max()))):
            raise ParameterError(name, list(values), "must be symmetric")
        return np.asarray(0.5 * (m + m.T))
    if v.size == n * (n + 1) // 2:
        m = np.zeros((n, n))
        m[np.triu_indices(n)] = v
        return m + np.triu(m, 1).T
    raise ParameterError(
        name,
        list(values),
        f"needs {n} (diagonal), {n * (n + 1) // 2} (upper triangle) or {n * n} entries",
    )


def validate_weights(q: FloatArray, r: FloatArray, nq: int | None = None) -> None:
    """Reject a Q that is not positive semidefinite or an R that is not positive definite.

    With ``nq``, first reject a Q that is not ``2 nq`` square or an R that is not ``nq`` square.
    R: Sylvester's criterion, every LEADING principal minor > 0; the first that fails is named.
    Q: semidefiniteness needs EVERY principal minor >= 0 (leading ones are not enough); the
    smallest failing index set is named.
    """
    if nq is not None:
        if q.shape != (2 * nq, 2 * nq):
            raise ParameterError("Q", q.shape, f"must be {2 * nq} x {2 * nq}")
        if r.shape != (nq, nq):
            raise ParameterError("R", r.shape, f"must be {nq} x {nq}")
    scale_r = float(np.abs(r).max()) or 1.0  # relative: a valid R may be tiny (1e-6 I)
    for k in range(1, r.shape[0] + 1):
        minor = float(np.linalg.det(r[:k, :k]))
        if not minor > _TOL * scale_r**k:
            raise ParameterError(
                "R",
                r.tolist(),
                f"not positive definite: leading minor {k} = {minor:.6g} (must be > 0)",
            )
    n = q.shape[0]
    scale_q = float(np.abs(q).max()) or 1.0
    if float(np.linalg.eigvalsh(q).min()) >= -_TOL * scale_q:
        return
    for k in range(1, n + 1):
        for idx in itertools.combinations(range(n), k):
            minor = float(np.linalg.det(q[np.ix_(idx, idx)]))
            if minor < -_TOL * scale_q**k:
                raise ParameterError(
                    "Q",
                    q.tolist(),
                    f"not positive semidefinite: principal minor {list(idx)} = {minor:.6g} "
                    "(must be >= 0)",
                )
    raise ParameterError("Q", q.tolist(), "not positive semidefinite")


def care(a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
    """Stabilizing solution ``S`` of ``A^T S + S A - S B R^-1 B^T S + Q = 0``.

    Laub's Schur method: the stable invariant subspace ``[U1; U2]`` of the Hamiltonian
    ``[[A, -B R^-1 B^T], [-Q, -A^T]]`` gives ``S = U2 U1^-1``. It is about 8x faster than
    ``scipy.linalg.solve_continuous_are`` on these 8-state systems (0.35 ms against 2.8 ms,
    measured), which matters when a tuner designs thousands of schedules. The residual is
    checked against the size of the equation's terms and scipy's solver (with balancing) takes
    over above 1e-7; on the ``ssp4`` schedule the two solutions agree to ~1e-8 relative, the
    conditioning of ``U1`` (~1e5) times machine precision.
    """
    n = a.shape[0]
    g = b @ np.linalg.solve(r, b.T)
    ham = np.block([[a, -g], [-q, -a.T]])
    _, z, stable = scipy.linalg.schur(ham, sort="lhp")
    if stable == n:
        s = np.linalg.solve(z[:n, :n].T, z[n:, :n].T).T
        s = 0.5 * (s + s.T)
        ats, sgs = a.T @ s, s @ g @ s
        residual = ats + ats.T - sgs + q
        scale = max(float(np.abs(q).max()), float(np.abs(ats).max()), float(np.abs(sgs).max()))
        if np.all(np.isfinite(s)) and float(np.abs(residual).max()) <= 1e-7 * scale:
            return np.asarray(s)
    return np.asarray(scipy.linalg.solve_continuous_are(a, b, q, r))


def lqr_gain(a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
    """Continuous-time LQR gain ``K = R^-1 B^T S`` with S from the CARE (eq. 18)."""
    return np.asarray(np.linalg.solve(r, b.T @ care(a, b, q, r)))


class GridTables(NamedTuple):
    """``scheduled_command``'s tables on the control grid, rows per step, each C-contiguous."""

    u0: FloatArray  # (rows, inputs): the feedforward
    gain_q: FloatArray  # (rows, inputs, n): the feedback on q - q0
    gain_qd: FloatArray  # (rows, inputs, n): on qd - qd0
    q0: FloatArray  # (rows, n)
    qd0: FloatArray  # (rows, n)


class ScheduledGainLaw(TrackingLaw):
    """``u = u0(t) - K(t) (x - x0(t))`` with ``K(t)`` interpolated linearly between gain nodes.

    A subclass computes its gains and calls ``_set_schedule``: ``node_times_s`` equally spaced
    from 0 to the phase duration inclusive, one gain per node; phases share the schedule.
    """

    gains: FloatArray
    node_times_s: FloatArray

    def _set_schedule(self, node_times_s: FloatArray, gains: FloatArray) -> None:
        self.node_times_s = node_times_s
        self.gains = gains  # (n_nodes, n_inputs, 2n)
        self._phase_s = self.reference.phase_duration_s
        self._phases = max(1, round(self.reference.duration_s / self._phase_s))
        self._table_of_gains: FloatArray | None = None  # on the control grid, made on first use
        self._grid: GridTables | None = None  # the compiled step's tables, made with it

    def prepare(self) -> None:
        """Make the gain table now (a node calls it at configure, not inside its first step).

        The compiled step is called once here too: numba loads it from its cache (0.4 s in a
        fresh process) or compiles it (1.5 s without a cache, measured 2026-12-24), which must
        not fall inside step 0's wait for the answer (``command_timeout_s``).
        """
        tables = self._grid_tables()
        if len(tables.u0):
            scheduled_command(*tables, 0, tables.q0[0].copy(), tables.qd0[0].copy())

    def _grid_tables(self) -> GridTables:
        """``scheduled_command``'s tables: the reference rows and the gains split in two."""
        if self._grid is None:
            q_t, qd_t, u_t = self.reference_table
            gains, n = self.gain_table, self.model.nq
            self._grid = GridTables(
                np.ascontiguousarray(u_t),
                np.ascontiguousarray(gains[:, :, :n]),
                np.ascontiguousarray(gains[:, :, n:]),
                np.ascontiguousarray(q_t),
                np.ascontiguousarray(qd_t),
            )
        return self._grid

    @property
    def gain_table(self) -> FloatArray:
        """The feedback gain on ``[q - q0, qd - qd0]`` at each control step, made on first use."""
        if self._table_of_gains is None:
            n = self.model.nq
            self._table_of_gains = (
                np.array([self._interpolate(k * self.grid_ns) for k in range(self.grid_steps)])
                if self.grid_steps
                else np.zeros((0, len(self.actuated), 2 * n))
            )
        return self._table_of_gains

    def interpolation_weight(self, t_ns: int) -> tuple[int, float]:
        """``(i, w)`` with ``K(t) = (1 - w) K_i + w K_(i+1)``; phases share one schedule."""
        t = t_ns / NS_PER_S
        phase = min(max(int(t // self._phase_s), 0), self._phases - 1)
        tau = min(max(t - phase * self._phase_s, 0.0), self._phase_s)
        pos = tau / self._phase_s * (len(self.node_times_s) - 1)
        i = min(int(pos), len(self.node_times_s) - 2)
        return i, pos - i

    def _interpolate(self, t_ns: int) -> FloatArray:
        """``K(t)`` linearly interpolated between nodes."""
        i, w = self.interpolation_weight(t_ns)
        k: FloatArray = (1.0 - w) * self.gains[i] + w * self.gains[i + 1]
        return k

    def gain_at(self, t_ns: int) -> FloatArray:
        """``K(t)``: a table row on the control grid, interpolated off it."""
        k = self.grid_index(t_ns)
        return self.gain_table[k] if k >= 0 else self._interpolate(t_ns)

    def gains_many(self, t_ns: Sequence[int] | npt.NDArray[np.int64]) -> FloatArray:
        """``K(t)`` at many stamps (ns), (n, n_inputs, 2n): for scoring a run."""
        return np.array([self.gain_at(int(t)) for t in t_ns])

    def command(self, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
        """``u0(t) - K(t) (x - x0(t))``; on the control grid in compiled form (the same bits)."""
        k = self.grid_index(t_ns)
        if k >= 0:
            u: FloatArray = scheduled_command(*(self._grid or self._grid_tables()), k, q, qd)
            return u
        _, _, u0 = self.reference_at(t_ns)
        return u0 - self.gain_at(t_ns) @ self.state_error(t_ns, q, qd)


class GainScheduledLqr(ScheduledGainLaw):
    """The paper's controller; ``q_weight`` is 2n x 2n, ``r_weight`` n x n."""

    def __init__(
        self,
        model: Model,
        reference: Reference,
        q_weight: FloatArray,
        r_weight: FloatArray,
        n_nodes: int = 50,
        control_period_s: float | None = None,
    ) -> None:
        super().__init__(model, reference, control_period_s)
        if n_nodes < 2:
            raise ParameterError("nodes", n_nodes, "must be >= 2")
        validate_weights(q_weight, r_weight, model.nq)
        self.q_weight, self.r_weight = q_weight, r_weight
        node_times = np.linspace(0.0, reference.phase_duration_s, n_nodes)
        self._linearized: list[tuple[FloatArray, FloatArray]] = []
        for t in node_times:
            s = reference.sample(float(t))
            u0 = model.inverse_dynamics(s.q, s.qd, s.qdd)
            self._linearized.append(model.linearize(s.q, s.qd, u0))
        self._set_schedule(node_times, self._design(q_weight, r_weight))

    def _design(self, q_weight: FloatArray, r_weight: FloatArray) -> FloatArray:
        """The gain at every node for these weights."""
        return np.array([lqr_gain(a, b, q_weight, r_weight) for a, b in self._linearized])

    def reweighted(self, q_weight: FloatArray, r_weight: FloatArray) -> GainScheduledLqr:
        """The same law with other weights, sharing the reference, tables and linearizations.

        Equal to a law built with these weights (the same numbers, tested); a weight tuner
        designs hundreds of laws on one reference, and only the Riccati solves depend on them.
        """
        validate_weights(q_weight, r_weight, self.model.nq)
        law = copy.copy(self)
        law.q_weight, law.r_weight = q_weight, r_weight
        law._set_schedule(self.node_times_s, self._design(q_weight, r_weight))
        return law
