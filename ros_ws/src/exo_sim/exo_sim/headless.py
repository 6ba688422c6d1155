"""The headless loop: the same plant core and control law as the graph, without ROS.

It reproduces the graph's lockstep exactly: at each step the law sees the plant's measurement
(float64 values pass through CDR unchanged) and the step's integer sim time, so a headless run and
a graph run of the same scenario give the same trajectory.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.base import GroundReactionLaw
from exo_core.errors import CommandError, EngineError
from exo_core.records import ProsthesisChannels, Trajectory
from exo_core.units import FloatArray
from exo_plant.config import PlantConfig
from exo_plant.plant_core import Measurement, PlantCore
from exo_plant.sensors import NO_DRIVE_INPUT


def simulate(
    plant_config: PlantConfig,
    controller_config: ControllerConfig,
    hip_forces: Sequence[tuple[int, float]] = (),
) -> Trajectory:
    """Run one scenario to the end and return every step.

    ``hip_forces`` are ``(stamp_ns, force_x_n)`` pairs, applied as the plant applies
    ``/hip_force`` messages: each from its stamp on (zero-order hold).
    """
    plant = PlantCore(plant_config)
    for stamp_ns, force_x_n in hip_forces:
        plant.set_hip_force(stamp_ns, force_x_n)
    law = build_law(controller_config)
    n, nq = plant.n_steps, plant.model.nq
    rows = n + 1
    t_ns = np.zeros(rows, dtype=np.int64)
    nu = len(plant.command_names)
    q, qm, qd, eff = (np.zeros((rows, nq)) for _ in range(4))
    cmd, uff = np.zeros((rows, nu)), np.zeros((rows, nu))
    qr, qdr = np.zeros((rows, nq)), np.zeros((rows, nq))
    names = list(plant.command_names)
    sensed: list[tuple[float, ...]] = []
    ground = law if isinstance(law, GroundReactionLaw) else None
    for k in range(rows):
        m = plant.measure()
        if m.ground_reaction is not None:
            sensed.append(prosthesis_row(m))
            if ground is not None:
                ground.set_ground_reaction(m.ground_reaction.fx_n, m.ground_reaction.fz_n)
        t_ns[k], q[k], qm[k], qd[k], eff[k] = m.t_ns, m.q_true, m.q_measured, m.qd, m.effort_applied
        qr[k], qdr[k], uff[k] = plant.reference_at(m.t_ns)  # what /reference says
        if plant.done:
            cmd[k] = np.nan
            rows = k + 1  # a fall ends the run early
            break
        u = law.command(m.t_ns, m.q_measured, m.qd)
        cmd[k] = u
        try:
            effort: FloatArray | None = plant.check_command(names, u.tolist())
        except CommandError:
            effort = None
        plant.advance(effort)
        if plant.diverged_ns is not None:  # the run ends at this row, the last usable state
            rows = k + 1
            break
    cut = slice(0, rows)
    return Trajectory(
        plant.joint_names,
        t_ns[cut],
        q[cut],
        qm[cut],
        qd[cut],
        eff[cut],
        cmd[cut],
        qr[cut],
        qdr[cut],
        uff[cut],
        plant.stats["unanswered"],
        plant.fallen_ns,
        ProsthesisChannels.from_rows(sensed) if sensed else None,
        dict(plant.stats),
        plant.diverged_ns,
    )


def prosthesis_row(m: Measurement) -> tuple[float, ...]:
    """One row of ``ProsthesisChannels`` from a measurement of prosthesis3, in field order."""
    ground, knee, drive = m.ground_reaction, m.knee_energy, m.drive or NO_DRIVE_INPUT
    if ground is None or knee is None:
        raise EngineError("a prosthesis row needs the belt's force and the knee's energy")
    return (
        ground.fx_n,
        ground.fz_n,
        knee.capacitor_v,
        knee.capacitor_c,
        knee.capacitor_j,
        knee.e_mech_j,
        knee.e_loss_j,
        knee.e_backup_j,
        drive.r3,
        float(drive.r3_limited),
        float(drive.backup),
    )
