"""Many walker9 runs in lockstep in one process: the Q/R study's fast headless path.

Each run keeps its own seed (initial offset), hip-force schedule, effort limit and controller
(``pd`` or a scheduled gain such as ``periodic_lqr``); they share the control period, the
substeps and the number of steps. The plant side is ``Walker9Batch`` (the closed-form dynamics,
equal to the Pinocchio model to rounding) under the same RK4 substeps as ``PlantCore``; the
control side uses each law's own start-up tables and the same element-wise formulas (the PD law
exactly, the scheduled gain with the law's interpolation weights), so a batched run reproduces
``simulate`` of each run to integration round-off (``exo_sim/test/test_walker9_batch.py``). A
run that falls (hip below ``Walker9Model.fall_height_m``) stops there, as the plant stops it; the
others go on.

Scope: exact sensors (the study's plant); a scenario with sensor noise is refused.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.lqr import ScheduledGainLaw
from exo_controllers.laws.pd import PdLaw
from exo_core.config import STATE_LIMIT
from exo_core.errors import EngineError
from exo_core.records import Trajectory
from exo_plant.config import PlantConfig
from exo_plant.models.walker9 import NQ, Walker9Model
from exo_plant.models.walker9_batch import Walker9Batch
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


def simulate_walkers(
    plant_configs: Sequence[PlantConfig],
    controller_configs: Sequence[ControllerConfig],
    hip_forces: Sequence[Sequence[tuple[int, float]]],
) -> list[Trajectory]:
    """Every ``(plant, controller, hip-force schedule)`` run to its end, in one vectorized loop."""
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
    dyn = Walker9Batch(model.params, model.passive, model.contact)
    rows = n + 1
    tables = [_tables(law, rows, dt_ns) for law in laws]
    q_ref, qd_ref, u_ff = (np.stack([t[i] for t in tables]) for i in range(3))  # (B, rows, .)
    pd_laws = [law for law in laws if isinstance(law, PdLaw)]
    scheduled = [law for law in laws if isinstance(law, ScheduledGainLaw)]
    pd_idx = np.array([i for i, law in enumerate(laws) if isinstance(law, PdLaw)], dtype=int)
    k_idx = np.array([i for i, law in enumerate(laws) if not isinstance(law, PdLaw)], dtype=int)
    act = list(model.actuated)
    kp = np.array([law.kp for law in pd_laws]).reshape(len(pd_idx), len(act))
    kd = np.array([law.kd for law in pd_laws]).reshape(len(pd_idx), len(act))
    node_gains = np.stack([law.gains for law in scheduled]) if scheduled else None
    if scheduled and any(
        law.gains.shape != scheduled[0].gains.shape
        or law.interpolation_weight(dt_ns) != scheduled[0].interpolation_weight(dt_ns)
        for law in scheduled
    ):
        raise EngineError("batched scheduled gains must share their node grid")
    limit = np.array([c._limit for c in cores])  # (B, 6)
    force = np.stack([_hip_force_table(s, n, dt_ns) for s in hip_forces])  # (B, n)
    x = np.stack([np.concatenate((c.q, c.qd)) for c in cores])
    h = plant_configs[0].control_period_s / substeps
    fall = model.fall_height_m

    q_out = np.zeros((b, rows, NQ))
    qd_out = np.zeros((b, rows, NQ))
    eff_out = np.zeros((b, rows, NQ))
    cmd_out = np.full((b, rows, len(act)), np.nan)
    end = np.full(b, n)  # last row of each run
    fallen: list[int | None] = [None] * b
    diverged: list[int | None] = [None] * b
    active = np.arange(b)
    effort = np.zeros((b, len(act)))
    for k in range(rows):
        q_out[active, k] = x[active, :NQ]
        qd_out[active, k] = x[active, NQ:]
        eff_out[active, k, 3:] = effort[active]
        if k == n:
            break
        # Commands, per law kind (the single-run formulas, element-wise).
        u = np.empty((b, len(act)))
        if len(pd_idx):
            qa, qda = x[pd_idx][:, act], x[pd_idx][:, [NQ + a for a in act]]
            u[pd_idx] = (
                u_ff[pd_idx, k]
                + kp * (q_ref[pd_idx, k][:, act] - qa)
                + kd * (qd_ref[pd_idx, k][:, act] - qda)
            )
        if scheduled:
            assert node_gains is not None
            i, w = scheduled[0].interpolation_weight(k * dt_ns)
            gain = (1.0 - w) * node_gains[:, i] + w * node_gains[:, i + 1]
            dq = x[k_idx, :NQ] - q_ref[k_idx, k]
            dqd = x[k_idx, NQ:] - qd_ref[k_idx, k]
            u[k_idx] = (
                u_ff[k_idx, k]
                - (gain[:, :, :NQ] @ dq[..., None])[..., 0]
                - (gain[:, :, NQ:] @ dqd[..., None])[..., 0]
            )
        cmd_out[active, k] = u[active]
        u = np.clip(u, -limit, limit)
        # Integrate the runs still going.
        xa, ua, fa = x[active], u[active], force[active, k]
        with np.errstate(over="ignore", invalid="ignore"):  # a diverging run ends below
            for _ in range(substeps):
                k1 = dyn.rhs(xa, ua, fa)
                k2 = dyn.rhs(xa + 0.5 * h * k1, ua, fa)
                k3 = dyn.rhs(xa + 0.5 * h * k2, ua, fa)
                k4 = dyn.rhs(xa + h * k3, ua, fa)
                xa = xa + (h / 6.0) * (k1 + k4 + 2.0 * (k2 + k3))
        x[active] = xa
        effort[active] = ua
        # As the plant ends a run (PlantCore.advance): a diverged state first, then a fall.
        usable = np.abs(xa).max(axis=1) <= STATE_LIMIT  # NaN is not
        for r in active[~usable]:  # the run ends at row k, its last usable state
            diverged[r] = (k + 1) * dt_ns
            end[r] = k
        xa, active = xa[usable], active[usable]
        down = active[xa[:, 1] < fall]
        for r in down:
            fallen[r] = (k + 1) * dt_ns
            end[r] = k + 1
        if len(down):
            active = active[xa[:, 1] >= fall]
            for r in down:  # the plant's last row: the state at the fall, no command
                q_out[r, k + 1] = x[r, :NQ]
                qd_out[r, k + 1] = x[r, NQ:]
                eff_out[r, k + 1, 3:] = effort[r]
        if not len(active):
            break
    t_ns = np.arange(rows, dtype=np.int64) * dt_ns
    out = []
    for r in range(b):
        m = end[r] + 1
        out.append(
            Trajectory(
                joint_names=tuple(model.joint_names),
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
