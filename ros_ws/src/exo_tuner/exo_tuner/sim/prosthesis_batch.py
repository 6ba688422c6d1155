"""Many prosthesis walks at once: the plant and the impedance law vectorized over candidates.

The tuner evaluates a population of impedance settings on the same walk. Here the state of every
candidate is a row of one array, and each control step runs the plant (RK4 of
``Prosthesis3Model.rhs``), the knee drive and the law (``ImpedanceLaw.command``) once for all
rows, with the same component formulas as the single-walk path (``ClosedForm.solve``,
``ClosedForm.passivity_parts``, ``Treadmill.generalized_parts`` with ``lib=numpy``). Only the
scores are kept (accumulated step by step), not the trajectories.

Scope: exact sensors and a start on the reference (the prosthesis default), no hip force, no
ground-reaction filter, constant or spline impedance per candidate, the Table II gains and ``A``
shared. ``tests/test_prosthesis_batch.py`` checks the scores against ``simulate`` + the scoring.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.interpolate import CubicSpline

from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.impedance import ImpedanceLaw, ImpedanceParams
from exo_plant.models.prosthesis3 import V_COULOMB_M_S, Prosthesis3Model
from exo_plant.plant_core import PlantCore
from exo_plant.scenario import NS_PER_S, PlantConfig
from exo_tuner.errors import ExoTunerError
from exo_tuner.optim.penalty import RHO_KNEE_RAD, static_penalty, voltage_penalty
from exo_tuner.scoring.metrics import FloatArray
from exo_tuner.scoring.prosthesis import DEFAULT_V_THRESHOLD_V, ProsthesisScores


def _profiles(values: Sequence[tuple[float, ...]], stride_s: float) -> CubicSpline | FloatArray:
    """Per-candidate constants ``(N,)``, or one periodic spline with ``N`` columns."""
    lengths = {len(v) for v in values}
    if lengths == {1}:
        return np.array([v[0] for v in values])
    if len(lengths) != 1:
        raise ExoTunerError("a batch needs the same number of spline knots for every candidate")
    n = lengths.pop()
    t = np.arange(n + 1) * (stride_s / n)
    y = np.array([[*v, v[0]] for v in values]).T  # (knots + 1, N)
    return CubicSpline(t, y, bc_type="periodic", axis=0)


def _at(profile: CubicSpline | FloatArray, t_s: float, stride_s: float) -> FloatArray:
    if isinstance(profile, np.ndarray):
        return profile
    return np.asarray(profile(t_s % stride_s))


def simulate_many(
    plant_config: PlantConfig,
    params: Sequence[ImpedanceParams],
    v_threshold_v: float = DEFAULT_V_THRESHOLD_V,
) -> list[ProsthesisScores]:
    """The scores of one walk per impedance setting, as ``score_prosthesis`` would give them."""
    if plant_config.model != "prosthesis3":
        raise ExoTunerError(f"simulate_many runs prosthesis3, not {plant_config.model}")
    if plant_config.initial_offset_std_rad or plant_config.sensor_noise_std_rad:
        raise ExoTunerError("simulate_many needs exact sensors and a start on the reference")
    if not params:
        return []
    first = params[0]
    for p in params:
        same = (p.lam_mc, p.k_mc, p.compensator_a) == (
            first.lam_mc,
            first.k_mc,
            first.compensator_a,
        )
        if not same or p.grf_cutoff_hz:
            raise ExoTunerError("a batch shares Table II's gains and A, and filters no force")
    core = PlantCore(plant_config)  # the initial state, limits, steps and the model
    robot = core.model
    assert isinstance(robot, Prosthesis3Model)
    law = build_law(
        ControllerConfig(
            controller="impedance",
            model="prosthesis3",
            control_period_s=plant_config.control_period_s,
            reference_period_s=plant_config.reference_period_s,
            phases=plant_config.phases,
        )
    )
    assert isinstance(law, ImpedanceLaw)
    stride = float(law.reference.stride_s)  # type: ignore[attr-defined]
    n = len(params)
    cf, tm, drive = robot.closed_form, robot.treadmill, robot.drive
    inertia = _profiles([p.inertia for p in params], stride)
    damping = _profiles([p.damping for p in params], stride)
    stiffness = _profiles([p.stiffness for p in params], stride)
    lam = np.column_stack(
        (np.full(n, first.lam_mc[0]), np.full(n, first.lam_mc[1]), [p.lam_ic for p in params])
    )
    gain_k = np.column_stack(
        (np.full(n, first.k_mc[0]), np.full(n, first.k_mc[1]), [p.k_ic for p in params])
    )
    a_c = first.compensator_a
    dt = plant_config.control_period_s
    h = dt / core.substeps
    decay = math.exp(a_c * dt)
    limit = core._limit  # per input
    back_emf, res, a_t = drive.back_emf_damping, drive.resistance_ohm, drive.torque_constant
    cap, threshold, backup_v = (
        drive.params.capacitance_f,
        drive.params.backup_threshold_v,
        drive.params.backup_supply_v,
    )
    coulomb = robot.params.coulomb1_n
    b2, b3 = float(robot._damping[1]), float(robot._damping[2])
    x = np.tile(core._x, (n, 1))
    z = np.zeros(n)
    w_prev = np.zeros(n)
    # Score accumulators.
    sq_err = np.zeros(n)
    knee_min = np.full(n, np.inf)
    v_min = np.full(n, np.inf)
    r3_max = np.zeros(n)
    r3_over = np.zeros(n)
    work = np.zeros(n)
    loss = np.zeros(n)
    scale = res / a_t**2
    e_start = 0.5 * x[:, 6] ** 2 / cap
    backup = np.zeros(n, dtype=bool)

    def rhs(
        xs: FloatArray, f_hip: FloatArray, tau2: FloatArray, r3: FloatArray, supply: FloatArray
    ) -> FloatArray:
        q1, q2, q3, d1, d2, d3, charge = (xs[:, i] for i in range(7))
        volts = np.where(supply > 0.0, supply, charge / cap)
        current = (r3 * volts - a_t * d3) / res
        tau_m = a_t * current
        t1, t2, t3, _, _ = tm.generalized_parts(q1, q2, q3, d2, d3, np)
        acc = cf.solve(
            q2,
            q3,
            d2,
            d3,
            f_hip - coulomb * np.tanh(d1 / V_COULOMB_M_S) - t1,
            tau2 - b2 * d2 - t2,
            tau_m - b3 * d3 - t3,
            np,
        )
        out = np.empty_like(xs)
        out[:, 0], out[:, 1], out[:, 2] = d1, d2, d3
        out[:, 3], out[:, 4], out[:, 5] = acc
        out[:, 6] = np.where(supply > 0.0, 0.0, -r3 * current)
        out[:, 7] = tau_m * d3
        out[:, 8] = res * current * current
        out[:, 9] = np.where(supply > 0.0, r3 * supply * current, 0.0)
        return out

    steps = core.n_steps
    for k in range(steps + 1):
        t_ns = k * core.dt_ns
        q, qd = x[:, :3], x[:, 3:6]
        q0, qd0, _ = law.reference_at(t_ns)
        volts_now = x[:, 6] / cap
        sq_err += (q[:, 2] - q0[2]) ** 2
        knee_min = np.minimum(knee_min, q[:, 2])
        v_min = np.minimum(v_min, volts_now)
        if k == steps:
            break
        # The law (eqs 5, 7-17) on the measured state and belt force.
        qdd0 = law.reference_acc_at(t_ns)
        t_s = t_ns / NS_PER_S
        i_t = _at(inertia, t_s, stride)
        b_t = _at(damping, t_s, stride)
        k_t = _at(stiffness, t_s, stride)
        if k:
            z = decay * z + (decay - 1.0) / a_c * w_prev
        q2, q3 = q[:, 1], q[:, 2]
        t_e1, t_e2, t_e3, _, _ = tm.generalized_parts(q[:, 0], q2, q3, qd[:, 1], qd[:, 2], np)
        f_r = 1.0 / i_t
        kd = b_t - i_t * lam[:, 2] + a_c * i_t
        kp = k_t + a_c * i_t * lam[:, 2]
        e, ed = q - q0, qd - qd0
        w = kp * e[:, 2] + kd * ed[:, 2] + t_e3
        zd = a_c * z + w
        v = qd0 - lam * e
        acc = qdd0 - lam * ed
        v[:, 2] -= f_r * z
        acc[:, 2] -= f_r * zd
        r = qd - v
        m1, m2, m3 = cf.passivity_parts(
            q2, q3, qd[:, 1], qd[:, 2], v[:, 1], v[:, 2], acc[:, 0], acc[:, 1], acc[:, 2], np
        )
        u1 = m1 + coulomb * np.tanh(qd[:, 0] / V_COULOMB_M_S) - gain_k[:, 0] * r[:, 0] + t_e1
        u2 = m2 + b2 * qd[:, 1] - gain_k[:, 1] * r[:, 1] + t_e2
        u3 = m3 + b3 * qd[:, 2] - gain_k[:, 2] * r[:, 2] + t_e3 + back_emf * qd[:, 2]
        w_prev = w
        # The plant: saturation, then the knee drive (eq. 6) at this step's voltage.
        u1 = np.clip(u1, -limit[0], limit[0])
        u2 = np.clip(u2, -limit[1], limit[1])
        u3 = np.clip(u3, -limit[2], limit[2])
        backup |= volts_now < threshold
        supply = np.where(backup, backup_v, 0.0)
        drive_v = np.where(backup, backup_v, volts_now)
        ratio = u3 * res / (a_t * drive_v)
        r3_max = np.maximum(r3_max, np.minimum(np.abs(ratio), 1.0))
        r3_over += np.abs(ratio) > 1.0
        r3 = np.clip(ratio, -1.0, 1.0)
        u3_real = a_t * r3 * drive_v / res
        tau0 = u3_real - back_emf * qd[:, 2]
        rate0 = qd[:, 2].copy()
        for _ in range(core.substeps):
            k1 = rhs(x, u1, u2, r3, supply)
            k2 = rhs(x + 0.5 * h * k1, u1, u2, r3, supply)
            k3 = rhs(x + 0.5 * h * k2, u1, u2, r3, supply)
            k4 = rhs(x + h * k3, u1, u2, r3, supply)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        rate1 = x[:, 5]
        tau1 = u3_real - back_emf * rate1
        work += 0.5 * (tau0 * rate0 + tau1 * rate1) * dt
        loss += 0.5 * scale * (tau0**2 + tau1**2) * dt
    rows = steps + 1
    e_end = 0.5 * x[:, 6] ** 2 / cap
    strides = steps * dt / stride
    out = []
    for i in range(n):
        change = float(e_end[i] - e_start[i])
        out.append(
            ProsthesisScores(
                f1_knee_rms_rad=float(np.sqrt(sq_err[i] / rows)),
                f2_final_energy_j=float(e_end[i]),
                energy_change_j=change,
                phi_voltage_penalty=voltage_penalty(float(v_min[i]), v_threshold_v),
                v_threshold_v=v_threshold_v,
                f3_hyperextension=static_penalty(float(knee_min[i]), RHO_KNEE_RAD),
                knee_min_deg=math.degrees(float(knee_min[i])),
                strides=strides,
                energy_per_stride_j=change / strides,
                r3_max=float(r3_max[i]),
                r3_saturated_share=float(r3_over[i] / steps),
                capacitor_min_v=float(v_min[i]),
                knee_drive_work_j=float(work[i]),
                resistive_loss_j=float(loss[i]),
            )
        )
    return out
