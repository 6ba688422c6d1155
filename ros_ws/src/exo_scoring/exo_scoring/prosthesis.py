"""Scores of a prosthesis run: knee tracking against energy regeneration (Khademi et al. 2018).

* ``f1`` (eq. 21): RMS knee tracking error over the samples, rad;
* ``f2`` (eq. 22): final capacitor energy ``C V_f^2 / 2``, J, and its change from the start;
* ``phi`` (eq. 23): ``1000 |min(V_th, min_t V) - V_th|``; the paper gives no ``V_th``. We take
  15 V by default, the initial voltage of the paper's experimental capacitor bank (a parameter);
* ``f3`` (eqs 25-27, 33): the hyperextension constraint ``q3 >= rho = -2.3 deg`` as a static
  penalty, ``gamma(G) G`` with ``G = max(0, rho - min q3)^1.5``, angles in rad;
* energy regenerated per stride (the change divided by the strides walked), max ``|r3|`` and the
  share of steps whose commanded knee torque needed ``|r3| > 1`` (realised smaller) or ran on the
  backup supply;
* eq. 19's two terms: the work the knee drive does on the link and its resistive loss (their
  sum is minus the energy change).

``r3`` is recomputed from the commanded knee torque and the capacitor voltage at each step with
the drive's own relation (eq. 6, ``KneeDrive.ratio``), so a bag and a headless run of the same
scenario give the same figures, but for precision: ``sensor_msgs/BatteryState`` carries float32,
so energies read from a bag are good to about 0.02 J of the capacitor's 100 kJ.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import asdict, dataclass, replace

import numpy as np

from exo_bag.reader import read_messages
from exo_core.errors import BagError, ScoringError
from exo_core.joint_state_cdr import CdrError, decode_joint_state
from exo_core.records import RunData, Trajectory
from exo_core.stamped_cdr import decode_battery
from exo_core.units import FloatArray
from exo_plant.models.knee_drive import KneeDrive, KneeDriveParams
from exo_plant.references.prosthesis3 import DEFAULT_STRIDE_S
from exo_scoring.penalty import RHO_KNEE_RAD, static_penalty, voltage_penalty

DEFAULT_V_THRESHOLD_V = 15.0
KNEE = 2  # the knee's column in prosthesis3's coordinates


@dataclass(frozen=True)
class ProsthesisSeries:
    """Aligned samples of one run (one row per control step)."""

    t_s: FloatArray
    knee_rad: FloatArray
    knee_ref_rad: FloatArray
    capacitor_v: FloatArray
    capacitor_j: FloatArray
    knee_command_n_m: FloatArray  # NaN where the step has no command (the last)
    knee_rate_rad_s: FloatArray
    knee_effort_n_m: FloatArray  # the realised u3, held over the period ending at each row


@dataclass(frozen=True)
class ProsthesisScores:
    """The paper's objectives and the drive's figures."""

    f1_knee_rms_rad: float
    f2_final_energy_j: float
    energy_change_j: float
    phi_voltage_penalty: float
    v_threshold_v: float
    f3_hyperextension: float
    knee_min_deg: float
    strides: float
    energy_per_stride_j: float
    r3_max: float
    r3_saturated_share: float
    capacitor_min_v: float
    knee_drive_work_j: float
    resistive_loss_j: float

    def to_dict(self) -> dict[str, float]:
        """Plain numbers, for JSON."""
        return {k: float(v) for k, v in asdict(self).items()}

    def format_table(self) -> str:
        """A two-column text table."""
        rows = [
            ("f1 knee RMS error (rad, eq. 21)", f"{self.f1_knee_rms_rad:.5f}"),
            ("f2 final capacitor energy (J, eq. 22)", f"{self.f2_final_energy_j:.2f}"),
            ("capacitor energy change (J)", f"{self.energy_change_j:+.2f}"),
            ("energy per stride (J)", f"{self.energy_per_stride_j:+.3f}"),
            (
                f"phi voltage penalty (V_th = {self.v_threshold_v:g} V, eq. 23)",
                f"{self.phi_voltage_penalty:.3f}",
            ),
            ("f3 hyperextension (eqs 25-27)", f"{self.f3_hyperextension:.3e}"),
            ("knee minimum (deg)", f"{self.knee_min_deg:.2f}"),
            ("capacitor minimum (V)", f"{self.capacitor_min_v:.4f}"),
            ("work of the knee drive on the link (J)", f"{self.knee_drive_work_j:+.2f}"),
            ("resistive loss R i^2 (J)", f"{self.resistive_loss_j:.2f}"),
            ("max |r3|", f"{self.r3_max:.3f}"),
            ("steps with |r3| limited", f"{100 * self.r3_saturated_share:.2f} %"),
        ]
        width = max(len(k) for k, _ in rows)
        return "\n".join(f"{k.ljust(width)}  {v}" for k, v in rows)


def score_prosthesis(
    series: ProsthesisSeries,
    v_threshold_v: float = DEFAULT_V_THRESHOLD_V,
    rho_rad: float = RHO_KNEE_RAD,
    stride_s: float = DEFAULT_STRIDE_S,
    drive: KneeDrive | None = None,
) -> ProsthesisScores:
    """Score a run (``drive``: the knee drive that realised it; Table I's by default)."""
    if len(series.t_s) < 2:
        raise ScoringError("a prosthesis run needs at least two samples")
    if not (math.isfinite(v_threshold_v) and v_threshold_v >= 0.0):
        raise ScoringError(f"v_threshold_v = {v_threshold_v}: must be finite and >= 0")
    drive = drive if drive is not None else KneeDrive(KneeDriveParams())
    err = series.knee_rad - series.knee_ref_rad
    f1 = float(np.sqrt(np.mean(err**2)))
    change = float(series.capacitor_j[-1] - series.capacitor_j[0])
    duration = float(series.t_s[-1] - series.t_s[0])
    strides = duration / stride_s
    charge = series.capacitor_v * drive.params.capacitance_f
    ratios = np.array(
        [
            abs(drive.ratio(u, y)[0])
            for u, y in zip(series.knee_command_n_m, charge, strict=True)
            if math.isfinite(u)
        ]
    )
    q_min = float(series.knee_rad.min())
    work, loss = _drive_energy(series, drive)
    return ProsthesisScores(
        f1_knee_rms_rad=f1,
        f2_final_energy_j=float(series.capacitor_j[-1]),
        energy_change_j=change,
        phi_voltage_penalty=voltage_penalty(float(series.capacitor_v.min()), v_threshold_v),
        v_threshold_v=v_threshold_v,
        f3_hyperextension=static_penalty(q_min, rho_rad),
        knee_min_deg=math.degrees(q_min),
        strides=strides,
        energy_per_stride_j=change / strides if strides > 0.0 else math.nan,
        r3_max=float(min(1.0, ratios.max())) if ratios.size else math.nan,
        r3_saturated_share=float(np.mean(ratios > 1.0)) if ratios.size else math.nan,
        capacitor_min_v=float(series.capacitor_v.min()),
        knee_drive_work_j=work,
        resistive_loss_j=loss,
    )


def link_efforts(run: RunData, drive: KneeDrive | None = None) -> RunData:
    """The run with the knee's effort turned into the torque its drive puts on the link.

    The plant reports the knee's realised drive input ``u3`` as its effort (eq. 5: the virtual
    control, back-emf cancellation included), which is what the controller commands. The link
    feels ``tau_m = u3 - (a^2/R) qd3`` (eq. 4); at 6 rad/s the two differ by about 560 N m. The
    per-joint table (peak torque, power, work) is about the mechanics, so for the knee it takes
    ``tau_m`` at each sample after the first (the period's ``u3`` held, ``qd3`` at its end, as
    ``_drive_energy`` does). The other joints are driven directly and are left as they are.

    Raises:
        ScoringError: The run has no ``knee`` joint.
    """
    if "knee" not in run.joint_names:
        raise ScoringError(f"a prosthesis run has a knee joint, got {list(run.joint_names)}")
    drive = drive if drive is not None else KneeDrive(KneeDriveParams())
    j = run.joint_names.index("knee")
    effort = np.array(run.effort, dtype=float, copy=True)
    # Row 0 ends no period: nothing was applied before it (its effort is 0), back-emf neither.
    effort[1:, j] = drive.link_torque(effort[1:, j], run.qd[1:, j])
    return replace(run, effort=effort)


def _drive_energy(series: ProsthesisSeries, drive: KneeDrive) -> tuple[float, float]:
    """Eq. 19's two terms from the samples: ``int tau_m qd3 dt`` and ``int R tau_m^2/a^2 dt``.

    Over each period the realised ``u3`` is held and ``tau_m = u3 - (a^2/R) qd3`` (eq. 4), so
    both integrands are known at its two ends; the trapezoid rule integrates them. Their sum is
    minus the change of the capacitor energy to the sampling error (tested).
    """
    u = series.knee_effort_n_m[1:]
    rate0, rate1 = series.knee_rate_rad_s[:-1], series.knee_rate_rad_s[1:]
    tau0, tau1 = drive.link_torque(u, rate0), drive.link_torque(u, rate1)
    dt = np.diff(series.t_s)
    work = 0.5 * np.sum((tau0 * rate0 + tau1 * rate1) * dt)
    scale = drive.resistance_ohm / drive.torque_constant**2
    loss = 0.5 * scale * np.sum((tau0**2 + tau1**2) * dt)
    return float(work), float(loss)


def series_from_trajectory(traj: Trajectory) -> ProsthesisSeries:
    """The series of a headless prosthesis run."""
    channels = traj.prosthesis
    if channels is None:
        raise ScoringError("the run has no capacitor: prosthesis scores need model prosthesis3")
    return ProsthesisSeries(
        t_s=traj.t_ns * 1e-9,
        knee_rad=traj.q[:, KNEE],
        knee_ref_rad=traj.q_ref[:, KNEE],
        capacitor_v=channels.capacitor_v,
        capacitor_j=channels.capacitor_j,
        knee_command_n_m=traj.command[:, KNEE],
        knee_rate_rad_s=traj.qd[:, KNEE],
        knee_effort_n_m=traj.effort_applied[:, KNEE],
    )


def series_from_bag(path: pathlib.Path | str) -> ProsthesisSeries:
    """The series of a recorded prosthesis run, matched by stamp.

    From ``/capacitor``, ``/joint_commands`` and the knee of ``/ground_truth/joint_states`` and
    ``/reference``.
    """
    truth: dict[int, float] = {}
    ref: dict[int, float] = {}
    volts: dict[int, float] = {}
    energy: dict[int, float] = {}
    command: dict[int, float] = {}
    rate: dict[int, float] = {}
    effort: dict[int, float] = {}
    wanted = (
        "/capacitor",
        "/ground_truth/joint_states",
        "/reference",
        "/joint_commands",
        "/joint_states",
    )
    for message in read_messages(path, wanted):
        topic = message.topic
        try:
            if topic == "/capacitor":
                t, voltage, _current, charge_ah = decode_battery(message.data)
                volts[t] = voltage
                energy[t] = 0.5 * charge_ah * 3600.0 * voltage  # y V / 2
            elif topic in wanted:
                js = decode_joint_state(message.data)
                if "knee" not in js.names:
                    raise BagError(f"{topic} has no joint 'knee': not a prosthesis3 bag")
                i = js.names.index("knee")
                if topic == "/joint_commands":
                    command[js.t_ns] = float(js.effort[i])
                elif topic == "/reference":
                    ref[js.t_ns] = float(js.position[i])
                elif topic == "/joint_states":
                    effort[js.t_ns] = float(js.effort[i])
                else:
                    truth[js.t_ns] = float(js.position[i])
                    rate[js.t_ns] = float(js.velocity[i])
        except CdrError as err:
            raise BagError(f"bag {path}: a {topic} message does not decode: {err}") from None
    stamps = sorted(set(truth) & set(volts) & set(ref) & set(effort))
    if not stamps:
        raise BagError(f"bag {path} has no /capacitor samples matching its joint states")
    return ProsthesisSeries(
        t_s=np.array(stamps, dtype=float) * 1e-9,
        knee_rad=np.array([truth[t] for t in stamps]),
        knee_ref_rad=np.array([ref[t] for t in stamps]),
        capacitor_v=np.array([volts[t] for t in stamps]),
        capacitor_j=np.array([energy[t] for t in stamps]),
        # The answer to the final state is never applied (the run ends there).
        knee_command_n_m=np.array([command.get(t, math.nan) for t in stamps[:-1]] + [math.nan]),
        knee_rate_rad_s=np.array([rate[t] for t in stamps]),
        knee_effort_n_m=np.array([effort[t] for t in stamps]),
    )
