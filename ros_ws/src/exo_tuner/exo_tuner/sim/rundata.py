"""Turn a headless trajectory into the scoring input, exactly as a bag of the same run would."""

from __future__ import annotations

from exo_tuner.scoring.metrics import RunData
from exo_tuner.sim.headless import Trajectory


def run_data_from_trajectory(traj: Trajectory) -> RunData:
    """The scoring input of a headless run.

    Same fields and conventions as ``run_data_from_bag``: effort held over the period ending at
    each state, reference at each state's stamp.
    """
    return RunData(
        t_s=traj.t_ns * 1e-9,
        joint_names=traj.joint_names,
        q=traj.q,
        qd=traj.qd,
        effort=traj.effort_applied,
        q_ref=traj.q_ref,
        qd_ref=traj.qd_ref,
        steps_total=len(traj.t_ns),
        steps_late=0,
        steps_unanswered=traj.unanswered,
        time_to_fall_s=None if traj.fallen_ns is None else traj.fallen_ns * 1e-9,
    )
