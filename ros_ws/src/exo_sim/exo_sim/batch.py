"""Many ``ssp4`` scenarios in lockstep in one process: the optimizers' fast headless path.

Each scenario keeps its own seed, initial offset, sensor noise, effort limit and controller (its
own LQR weights or PD gains, its own model mismatch); what they share is the model, the control
period, the substeps and the number of steps. The plant side uses the closed-form
dynamics of ``exo_plant.models.ssp4_batch`` (checked against Pinocchio), the control side the
same start-up tables as each scenario's ``ControlLaw``, and the steps run in the compiled loop
of ``ssp4_kernel``, so a batched run reproduces ``simulate`` of each scenario to integration
round-off (``exo_sim/test/test_batch.py``), and one scenario alone runs as fast per step.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.base import ControlLaw, TrackingLaw
from exo_controllers.laws.lqr import GainScheduledLqr
from exo_controllers.laws.pd import PdLaw
from exo_core.config import STATE_LIMIT
from exo_core.errors import EngineError
from exo_core.records import Trajectory
from exo_core.units import FloatArray
from exo_plant.config import PlantConfig
from exo_plant.models.ssp4 import Ssp4Model
from exo_plant.models.ssp4_batch import Ssp4Batch
from exo_plant.plant_core import PlantCore
from exo_sim.ssp4_kernel import run_many

# What batched runs share (one grid, one reference span); the rest may differ per run.
SHARED_FIELDS = ("model", "control_period_s", "substeps", "duration_s", "phases")


def simulate_batch(
    plant_configs: Sequence[PlantConfig], controller_configs: Sequence[ControllerConfig]
) -> list[Trajectory]:
    """Run every ``(plant, controller)`` pair to the end, all in one vectorized loop."""
    if not plant_configs or len(plant_configs) != len(controller_configs):
        raise EngineError("simulate_batch needs as many controller configs as plant configs")
    return run_batch(plant_configs, [build_law(c) for c in controller_configs])


def run_batch(plant_configs: Sequence[PlantConfig], laws: Sequence[ControlLaw]) -> list[Trajectory]:
    """The loop of ``simulate_batch`` with the control laws already designed."""
    first = plant_configs[0]
    for cfg in plant_configs:
        for name in SHARED_FIELDS:
            if getattr(cfg, name) != getattr(first, name):
                raise EngineError(f"batched scenarios must share {name!r}")
    plants = [PlantCore(cfg) for cfg in plant_configs]
    model = plants[0].model
    if not isinstance(model, Ssp4Model):
        raise EngineError(f"no batched dynamics for model {first.model!r}")
    batch = len(plants)
    n, nq, dt_ns = plants[0].n_steps, model.nq, plants[0].dt_ns
    tables = [law for law in laws if isinstance(law, TrackingLaw)]
    if len(tables) != len(laws):
        raise EngineError("the batched ssp4 engine runs tabulated laws (TrackingLaw) only")
    if any(law.grid_ns != dt_ns or law.grid_steps < n + 1 for law in tables):
        raise EngineError("controller control_period_s must equal the plant's")
    dyn = Ssp4Batch(model.params)
    # Per-scenario tables: reference, feedforward, and gains as one (K_q, K_qd) pair for PD too.
    q_ref = np.stack([law.reference_table[0][: n + 1] for law in tables])
    qd_ref = np.stack([law.reference_table[1][: n + 1] for law in tables])
    u_ff = np.stack([law.reference_table[2][: n + 1] for law in tables])
    gains = np.stack([_gain_table(law, n + 1, nq) for law in laws])  # (B, n+1, nq, 2nq)
    noise = np.stack([_noise(p, n + 1) for p in plants])  # (B, n+1, nq)
    limit = np.array([cfg.effort_limit_n_m for cfg in plant_configs], dtype=float)
    jump_q, jump_qd = plants[0].reference.phase_jump()
    phase_ns = round(plants[0].reference.phase_duration_s * 1e9)
    substeps = plants[0].substeps
    rows = n + 1
    # The phase changes after step k when min((k + 1) dt // T_phase, phases - 1) grows.
    phase = np.minimum((np.arange(1, rows + 1) * dt_ns) // phase_ns, first.phases - 1)
    phase_steps = (np.diff(phase, prepend=0) > 0).astype(np.int64)
    out_q, out_qd, out_eff, out_cmd = run_many(
        dyn.a,
        dyn.y,
        dyn.inertia,
        dyn.damping,
        float(dyn.g),
        np.stack([p.q for p in plants]),
        np.stack([p.qd for p in plants]),
        np.ascontiguousarray(q_ref),
        np.ascontiguousarray(qd_ref),
        np.ascontiguousarray(u_ff),
        np.ascontiguousarray(gains),
        np.ascontiguousarray(noise),
        limit,
        substeps,
        first.control_period_s / substeps,
        phase_steps,
        np.asarray(jump_q, dtype=float),
        np.asarray(jump_qd, dtype=float),
    )
    t_ns = np.arange(rows, dtype=np.int64) * dt_ns
    return [
        cut_at_divergence(
            Trajectory(
                model.joint_names,
                t_ns,
                out_q[b],
                out_q[b] + noise[b],
                out_qd[b],
                out_eff[b],
                out_cmd[b],
                q_ref[b],
                qd_ref[b],
                u_ff[b],
                0,
            )
        )
        for b in range(batch)
    ]


def cut_at_divergence(traj: Trajectory) -> Trajectory:
    """``traj`` up to its last usable state, as the plant ends a diverged run.

    ``PlantCore.advance`` stops at the first state past ``STATE_LIMIT`` or non-finite and keeps
    the rows before it (the last with its command), ``diverged_ns`` being that state's time; a
    compiled loop that integrates on is cut here to the same rows.
    """
    usable = (np.abs(traj.q) <= STATE_LIMIT).all(axis=1) & (np.abs(traj.qd) <= STATE_LIMIT).all(
        axis=1
    )  # NaN is not
    if usable.all():
        return traj
    first = int(np.argmin(usable))
    rows = slice(0, first)
    return replace(
        traj,
        t_ns=traj.t_ns[rows],
        q=traj.q[rows],
        q_measured=traj.q_measured[rows],
        qd=traj.qd[rows],
        effort_applied=traj.effort_applied[rows],
        command=traj.command[rows],
        q_ref=traj.q_ref[rows],
        qd_ref=traj.qd_ref[rows],
        u_ff=traj.u_ff[rows],
        diverged_ns=int(traj.t_ns[first]),
    )


def _gain_table(law: object, rows: int, nq: int) -> FloatArray:
    """The law's feedback as a gain on ``[q - q0, qd - qd0]`` at every step."""
    if isinstance(law, GainScheduledLqr):
        return np.asarray(law.gain_table[:rows])
    if isinstance(law, PdLaw):
        gain = np.concatenate((np.diag(law.kp), np.diag(law.kd)), axis=1)
        return np.broadcast_to(gain, (rows, nq, 2 * nq))
    raise EngineError(f"no batched form of {type(law).__name__}")


def _noise(plant: PlantCore, rows: int) -> FloatArray:
    """The sensor noise ``plant`` would draw at each step (the same stream, drawn up front)."""
    return np.array([plant.draw_noise() for _ in range(rows)])
