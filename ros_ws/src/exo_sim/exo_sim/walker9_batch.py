"""walker9 runs in machine code, one after the other: the Q/R study's and the bench's fast path.

Each run keeps its own seed (initial offset), hip-force schedule, effort limit and controller
(``pd`` or a scheduled gain such as ``periodic_lqr``); they share the control period, the
integrator, the substeps and the number of steps. The plant side is ``walker9_kernel``'s step
(``step_in_place`` on one ``Work`` per loop, the plant's ``step`` on one per call: the
closed-form dynamics, equal to the Pinocchio model to 1e-14, by the plant's configured
integrator: RK4 or the Rosenbrock-W step); the control side uses each law's own start-up
tables as one form ``u = u_ff - K (x - x_ref)`` (the PD law's ``K`` constant, the scheduled
gain's with the law's interpolation weights), so a run reproduces ``simulate`` of it to
integration round-off (``exo_sim/test/test_walker9_batch.py``). The loop (``walk``) is compiled
by numba: a run pays no Python per step. A run that falls (hip below
``Walker9Model.fall_height_m``) stops there, as the plant stops it.

Scope: exact sensors (the study's plant); a scenario with sensor noise is refused.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial

import numpy as np
from numba import njit

from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.lqr import ScheduledGainLaw
from exo_controllers.laws.pd import PdLaw
from exo_core.config import STATE_LIMIT
from exo_core.errors import EngineError
from exo_core.records import Trajectory
from exo_plant.config import PlantConfig
from exo_plant.integrators import INTEGRATORS
from exo_plant.models.walker9 import NQ, Walker9Model
from exo_plant.models.walker9_kernel import KernelTables, kernel_tables, step_in_place, work
from exo_plant.plant_core import PlantCore
from exo_sim.batch import SHARED_FIELDS


def _hip_force_table(schedule: Sequence[tuple[int, float]], n: int, dt_ns: int) -> np.ndarray:
    """The force held over each control period ``k`` (the latest stamp <= ``t_k``), (n,)."""
    out = np.zeros(n)
    t = np.arange(n, dtype=np.int64) * dt_ns
    for stamp, force in sorted(schedule):  # later stamps overwrite from their start on
        out[t >= stamp] = force
    return out


def _tables(law: PdLaw | ScheduledGainLaw, rows: int, dt_ns: int) -> list[np.ndarray]:
    """``q0``, ``qd0``, ``u0`` at the ``rows`` control steps.

    The law's start-up table, and where the run outlasts it (rounding of the reference's
    duration), ``reference_at``.
    """
    have = min(rows, law.grid_steps)
    out = [np.asarray(law.reference_table[i][:have]) for i in range(3)]
    extra = [law.reference_at(k * dt_ns) for k in range(have, rows)]
    return [np.vstack([out[i], *[e[i][None] for e in extra]]) for i in range(3)]


def _gain_schedules(
    laws: Sequence[PdLaw | ScheduledGainLaw], act: np.ndarray, rows: int, dt_ns: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every law as ``u = u_ff - K(t) (x - x_ref)``: node gains, each row's node and weight.

    A scheduled gain is its node table with the law's own interpolation weights; the PD law
    is the constant ``K`` with ``kp`` on the actuated positions' columns and ``kd`` on their
    rates' (``u_ff + kp (q_ref - q) + kd (qd_ref - qd)``), as two equal nodes. Returns
    ``(B, nodes, 6, 18)``, ``(B, rows)`` node indices and ``(B, rows)`` weights; laws with
    fewer nodes are padded (their indices never reach the padding).
    """
    schedules = []
    for law in laws:
        if isinstance(law, PdLaw):
            gain = np.zeros((len(act), 2 * NQ))
            gain[np.arange(len(act)), act] = law.kp
            gain[np.arange(len(act)), NQ + act] = law.kd
            schedules.append((np.stack((gain, gain)), np.zeros(rows, np.int64), np.zeros(rows)))
        else:
            weights = [law.interpolation_weight(k * dt_ns) for k in range(rows)]
            schedules.append(
                (
                    np.asarray(law.gains),
                    np.array([i for i, _ in weights], dtype=np.int64),
                    np.array([w for _, w in weights]),
                )
            )
    nodes = max(g.shape[0] for g, _, _ in schedules)
    gains = np.zeros((len(laws), nodes, len(act), 2 * NQ))
    for r, (g, _, _) in enumerate(schedules):
        gains[r, : g.shape[0]] = g
    return gains, np.stack([i for _, i, _ in schedules]), np.stack([w for _, _, w in schedules])


@njit(cache=True, error_model="numpy")
def walk(
    tables: KernelTables,
    method: int,
    x0: np.ndarray,
    q_ref: np.ndarray,
    qd_ref: np.ndarray,
    u_ff: np.ndarray,
    gains: np.ndarray,
    node_index: np.ndarray,
    node_weight: np.ndarray,
    act: np.ndarray,
    limit: np.ndarray,
    force: np.ndarray,
    h: float,
    substeps: int,
    fall_height: float,
    state_limit: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each run to its end in machine code, as ``simulate`` steps it (``PlantCore``'s checks).

    Run ``r`` starts at ``x0[r]``; at row ``k`` its command is ``u_ff - K (x - x_ref)`` with
    ``K`` interpolated between nodes ``node_index[r, k]`` and the next, clipped to
    ``limit[r]`` and held with ``force[r, k]`` over ``substeps`` steps of ``h`` by
    ``walker9_kernel.step_in_place``. A state past ``state_limit`` or not finite ends the run at the
    last usable row (``stop = -(k + 1)``); the hip below ``fall_height`` ends it at that row
    (``stop = k + 1``), as the plant stops. Returns ``q, qd, effort`` (B, rows, 9), ``command``
    (B, rows, 6; NaN where no step follows), each run's last row and its ``stop`` (0: none).
    """
    batch, rows = q_ref.shape[0], q_ref.shape[1]
    n_act = act.shape[0]
    q_out = np.zeros((batch, rows, NQ))
    qd_out = np.zeros((batch, rows, NQ))
    eff_out = np.zeros((batch, rows, NQ))
    cmd_out = np.full((batch, rows, n_act), np.nan)
    end = np.full(batch, rows - 1, dtype=np.int64)
    stop = np.zeros(batch, dtype=np.int64)
    err = np.empty(2 * NQ)
    u = np.empty(n_act)
    effort = np.zeros(n_act)
    arrays = work()  # the step's arrays, made once; ``arrays.x`` is the run's state
    x = arrays.x
    for r in range(batch):
        x[:] = x0[r]
        effort[:] = 0.0
        for k in range(rows):
            q_out[r, k] = x[:NQ]
            qd_out[r, k] = x[NQ:]
            for a in range(n_act):
                eff_out[r, k, act[a]] = effort[a]
            if k == rows - 1:
                break
            i, w = node_index[r, k], node_weight[r, k]
            for j in range(NQ):
                err[j] = x[j] - q_ref[r, k, j]
                err[NQ + j] = x[NQ + j] - qd_ref[r, k, j]
            for a in range(n_act):
                fb = 0.0
                for j in range(2 * NQ):
                    fb += ((1.0 - w) * gains[r, i, a, j] + w * gains[r, i + 1, a, j]) * err[j]
                cmd = u_ff[r, k, a] - fb
                cmd_out[r, k, a] = cmd
                u[a] = min(max(cmd, -limit[r, a]), limit[r, a])
            step_in_place(tables, method, arrays, u, force[r, k], h, substeps)
            usable = True
            for j in range(2 * NQ):
                if not abs(x[j]) <= state_limit:  # NaN is not
                    usable = False
            if not usable:
                stop[r] = -(k + 1)
                end[r] = k
                break
            effort[:] = u
            if x[1] < fall_height:
                stop[r] = k + 1
                end[r] = k + 1
                q_out[r, k + 1] = x[:NQ]
                qd_out[r, k + 1] = x[NQ:]
                for a in range(n_act):
                    eff_out[r, k + 1, act[a]] = effort[a]
                break
    return q_out, qd_out, eff_out, cmd_out, end, stop


def simulate_walkers(
    plant_configs: Sequence[PlantConfig],
    controller_configs: Sequence[ControllerConfig],
    hip_forces: Sequence[Sequence[tuple[int, float]]],
) -> list[Trajectory]:
    """Every ``(plant, controller, hip-force schedule)`` run to its end (``prepare_walkers``)."""
    return prepare_walkers(plant_configs, controller_configs, hip_forces)()


def prepare_walkers(
    plant_configs: Sequence[PlantConfig],
    controller_configs: Sequence[ControllerConfig],
    hip_forces: Sequence[Sequence[tuple[int, float]]],
) -> Callable[[], list[Trajectory]]:
    """The runs' compiled loop, set up (laws designed, tables made): call it to run them."""
    b = len(plant_configs)
    if not b or len(controller_configs) != b or len(hip_forces) != b:
        raise EngineError("simulate_walkers needs one controller and one schedule per plant")
    first = plant_configs[0]
    for cfg in plant_configs:
        if cfg.model != "walker9":
            raise EngineError(f"simulate_walkers runs walker9, not {cfg.model}")
        if cfg.sensor_noise_std_rad:
            raise EngineError("simulate_walkers needs exact sensors (sensor_noise_std_rad 0)")
        for name in SHARED_FIELDS:
            if getattr(cfg, name) != getattr(first, name):
                raise EngineError(f"batched walker9 runs must share {name!r}")
    cores = [PlantCore(cfg) for cfg in plant_configs]
    model = cores[0].model
    assert isinstance(model, Walker9Model)
    if any(np.any(j) for j in cores[0].reference.phase_jump()):
        raise EngineError("walker9's reference must be periodic (no phase jump)")
    n, dt_ns, substeps = cores[0].n_steps, cores[0].dt_ns, cores[0].substeps
    laws: list[PdLaw | ScheduledGainLaw] = []
    for ctrl in controller_configs:
        law = build_law(ctrl)
        if not isinstance(law, PdLaw | ScheduledGainLaw):
            raise EngineError(f"no batched path for the {type(law).__name__} law")
        laws.append(law)
        if law.grid_ns != dt_ns:
            raise EngineError("controller control_period_s must equal the plant's")
    if len({c.integrator for c in cores}) != 1:
        raise EngineError("batched walker9 runs must share 'integrator'")
    rows = n + 1
    tables = [_tables(law, rows, dt_ns) for law in laws]
    q_ref, qd_ref, u_ff = (np.stack([t[i] for t in tables]) for i in range(3))  # (B, rows, .)
    act = np.array(model.actuated, dtype=np.int64)
    node_gains, node_index, node_weight = _gain_schedules(laws, act, rows, dt_ns)
    limit = np.array([c._limit for c in cores])  # (B, 6)
    force = np.stack([_hip_force_table(s, n, dt_ns) for s in hip_forces])  # (B, n)
    x = np.stack([np.concatenate((c.q, c.qd)) for c in cores])
    method = INTEGRATORS.index(cores[0].integrator)
    loop = partial(
        walk,
        kernel_tables(model.params, model.passive, model.contact),
        method,
        x,
        q_ref,
        qd_ref,
        u_ff,
        node_gains,
        node_index,
        node_weight,
        act,
        limit,
        force,
        plant_configs[0].control_period_s / substeps,
        substeps,
        model.fall_height_m,
        STATE_LIMIT,
    )
    names = tuple(model.joint_names)
    return partial(_trajectories, loop, names, dt_ns, q_ref, qd_ref, u_ff)


def _trajectories(
    loop: Callable[[], tuple[np.ndarray, ...]],
    names: tuple[str, ...],
    dt_ns: int,
    q_ref: np.ndarray,
    qd_ref: np.ndarray,
    u_ff: np.ndarray,
) -> list[Trajectory]:
    """``loop()``'s arrays as one ``Trajectory`` per run."""
    q_out, qd_out, eff_out, cmd_out, end, stop = loop()
    b, rows = q_ref.shape[0], q_ref.shape[1]
    fallen = [int(stop[r]) * dt_ns if stop[r] > 0 else None for r in range(b)]
    diverged = [int(-stop[r]) * dt_ns if stop[r] < 0 else None for r in range(b)]
    t_ns = np.arange(rows, dtype=np.int64) * dt_ns
    out = []
    for r in range(b):
        m = end[r] + 1
        out.append(
            Trajectory(
                joint_names=names,
                t_ns=t_ns[:m].copy(),
                q=q_out[r, :m],
                q_measured=q_out[r, :m],
                qd=qd_out[r, :m],
                effort_applied=eff_out[r, :m],
                command=cmd_out[r, :m],
                q_ref=q_ref[r, :m],
                qd_ref=qd_ref[r, :m],
                u_ff=u_ff[r, :m],
                unanswered=0,
                fallen_ns=fallen[r],
                diverged_ns=diverged[r],
            )
        )
    return out
