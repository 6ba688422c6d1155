"""Many prosthesis walks at once: the tuner's evaluation of a population of impedance settings.

Every candidate walks the same scenario, so what they share is made once per process (the
reference at every control step, the constants of the model, belt, drive and law), and each
candidate's walk runs in the compiled loop of ``prosthesis_kernel`` with the formulas of the
single-walk path (``ClosedForm``, ``Treadmill``, ``KneeDrive``, ``ImpedanceLaw``). Only the
scores are kept (accumulated step by step), not the trajectories.

Scope: exact sensors and a start on the reference (the prosthesis default), no hip force, no
ground-reaction filter, constant or spline impedance per candidate, the Table II gains and ``A``
shared. ``exo_sim/test/test_prosthesis_batch.py`` checks the scores against ``simulate`` + the
scoring.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline

from exo_controllers.laws.impedance import ImpedanceParams
from exo_core.errors import EngineError
from exo_core.units import NS_PER_S, FloatArray
from exo_plant.config import PlantConfig
from exo_plant.models.prosthesis3 import Prosthesis3Model
from exo_plant.models.prosthesis3_kernel import plant_constants
from exo_plant.plant_core import PlantCore
from exo_scoring.penalty import RHO_KNEE_RAD, static_penalty, voltage_penalty
from exo_scoring.prosthesis import DEFAULT_V_THRESHOLD_V, ProsthesisScores
from exo_sim import prosthesis_kernel as kern

IntArray = npt.NDArray[np.int64]
PROFILES = ("inertia", "damping", "stiffness")  # the impedance's profiles over the stride


def _profile_pieces(
    values: Sequence[tuple[float, ...]], stride_s: float, t_s: FloatArray
) -> tuple[FloatArray, IntArray, FloatArray]:
    """One impedance parameter of every candidate as cubic pieces, and where each step falls.

    Returns ``(c, i, dx)``: ``c`` ``(4, pieces, N)`` polynomial coefficients (highest power
    first, as ``CubicSpline.c``), and per step the piece ``i`` and the offset ``dx`` into it. A
    constant is one piece ``[0, 0, 0, value]``; knots make the periodic cubic spline of
    ``ImpedanceLaw`` through them over the stride.
    """
    n = len(values[0])  # the same for every candidate (``refusal``)
    if n == 1:
        c = np.zeros((4, 1, len(values)))
        c[3, 0] = [v[0] for v in values]
        return c, np.zeros(len(t_s), dtype=np.int64), np.zeros(len(t_s))
    knots = np.arange(n + 1) * (stride_s / n)
    y = np.array([[*v, v[0]] for v in values]).T  # (knots + 1, N)
    spline = CubicSpline(knots, y, bc_type="periodic", axis=0)
    tm = t_s % stride_s
    i = np.clip(np.searchsorted(spline.x, tm, side="right") - 1, 0, n - 1)
    return np.asarray(spline.c), i.astype(np.int64), tm - spline.x[i]


def _stack_pieces(
    parts: list[tuple[FloatArray, IntArray, FloatArray]],
) -> tuple[FloatArray, IntArray, FloatArray]:
    """The three parameters' pieces in one array, a constant repeated to the spline's pieces."""
    pieces = max(c.shape[1] for c, _, _ in parts)
    coeffs = np.stack([np.repeat(c, pieces // c.shape[1], axis=1) for c, _, _ in parts])
    return coeffs, np.stack([i for _, i, _ in parts]), np.stack([d for _, _, d in parts])


class _Walk(NamedTuple):
    core: PlantCore  # read only: the initial state, limits, steps and the model
    stride_s: float
    t_s: FloatArray  # every control step's time, and the end
    reference: tuple[FloatArray, FloatArray, FloatArray]  # q0, qd0, qdd0 at t_s
    capacitance_f: float


@lru_cache(maxsize=4)
def _walk(plant_config: PlantConfig) -> _Walk:
    """What every batch of the same walk shares, made once per process.

    The tuner's generations all walk the same 10 s, and making the reference alone takes
    longer than the kernel's batch of short walks.
    """
    core = PlantCore(plant_config)
    robot = core.model
    assert isinstance(robot, Prosthesis3Model)
    # The plant's reference is the law's: the same model parameters, phases and period.
    reference = core.reference
    t_s = np.arange(core.n_steps + 1) * core.dt_ns / NS_PER_S
    ref = reference.sample_many(t_s)
    return _Walk(
        core,
        float(reference.stride_s),  # type: ignore[attr-defined]
        t_s,
        tuple(np.ascontiguousarray(a, dtype=float) for a in (ref.q, ref.qd, ref.qdd)),  # type: ignore[arg-type]
        robot.drive.params.capacitance_f,
    )


def kernel_constants(core: PlantCore, gains: ImpedanceParams) -> FloatArray:
    """The model, belt, drive, limits and shared law gains as ``prosthesis_kernel``'s ``p``."""
    robot = core.model
    assert isinstance(robot, Prosthesis3Model)
    p = np.empty(kern.N_CONSTANTS)
    plant_constants(robot, p)  # the plant's, as its compiled step has them
    p[kern.LIM1], p[kern.LIM2], p[kern.LIM3] = (float(v) for v in core._limit)
    p[kern.A_C] = gains.compensator_a
    p[kern.LAM1], p[kern.LAM2] = gains.lam_mc
    p[kern.K1], p[kern.K2] = gains.k_mc
    p[kern.DT] = core.config.control_period_s
    return p


def refusal(plant_config: PlantConfig, params: Sequence[ImpedanceParams]) -> str | None:
    """Why ``simulate_many`` cannot walk ``params`` on ``plant_config``, or None when it can."""
    if plant_config.model != "prosthesis3":
        return f"runs prosthesis3, not {plant_config.model}"
    if plant_config.initial_offset_std_rad or plant_config.sensor_noise_std_rad:
        return "needs exact sensors and a start on the reference"
    if not params:
        return None
    first = params[0]
    for p in params:
        same = (p.lam_mc, p.k_mc, p.compensator_a) == (
            first.lam_mc,
            first.k_mc,
            first.compensator_a,
        )
        if not same or p.grf_cutoff_hz:
            return "a batch shares Table II's gains and A, and filters no force"
    for name in PROFILES:
        if len({len(getattr(p, name)) for p in params}) != 1:
            return "a batch needs the same number of spline knots for every candidate"
    return None


def simulate_many(
    plant_config: PlantConfig,
    params: Sequence[ImpedanceParams],
    v_threshold_v: float = DEFAULT_V_THRESHOLD_V,
) -> list[ProsthesisScores]:
    """The scores of one walk per impedance setting, as ``score_prosthesis`` would give them.

    Raises:
        EngineError: ``refusal`` says why the batch cannot walk them.
    """
    why = refusal(plant_config, params)
    if why is not None:
        raise EngineError(f"simulate_many {why}")
    if not params:
        return []
    first = params[0]
    walk = _walk(plant_config)
    core, stride, t_s, ref = walk.core, walk.stride_s, walk.t_s, walk.reference
    n = len(params)
    steps = core.n_steps
    coeffs, piece, offset = _stack_pieces(
        [_profile_pieces([getattr(p, name) for p in params], stride, t_s[:-1]) for name in PROFILES]
    )
    cap = walk.capacitance_f
    acc = kern.walk_many(
        kernel_constants(core, first),
        np.asarray(core._x, dtype=float),
        core.substeps,
        *ref,
        np.ascontiguousarray(coeffs),
        np.ascontiguousarray(piece),
        np.ascontiguousarray(offset),
        np.array([p.lam_ic for p in params], dtype=float),
        np.array([p.k_ic for p in params], dtype=float),
    )
    dt = plant_config.control_period_s
    e_start = 0.5 * float(core._x[6]) ** 2 / cap
    e_end = 0.5 * acc[:, kern.CHARGE_END] ** 2 / cap
    sq_err, knee_min, v_min = acc[:, kern.SQ_ERR], acc[:, kern.KNEE_MIN], acc[:, kern.V_MIN]
    r3_max, r3_over, work, loss = (
        acc[:, j] for j in (kern.R3_MAX, kern.R3_OVER, kern.WORK, kern.LOSS)
    )
    rows = steps + 1
    strides = steps * dt / stride
    out = []
    for i in range(n):
        change = float(e_end[i] - e_start)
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
