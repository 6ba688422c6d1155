"""``exo bench --mujoco``: walker9's segments in MuJoCo, timed beside the compiled engine.

MuJoCo is not a dependency of the project: install it into a scratch folder and put that on
``PYTHONPATH`` (``pip install --target /tmp/mjsite mujoco``; see docs/models/walker9.md). The
model is walker9's seven segments (``Walker9Params``: masses, inertias, centres of mass,
lengths) as a planar chain in MuJoCo's x-z plane: slide x, slide z and a hinge for the trunk at
the hip, three hinges per leg, six motors, the passive law's stiffness and damping on the
joints, and ten small spheres at walker9's ten contact points that touch only the floor. The
step is the issue's: 1 ms, ``implicitfast``. It stands from upright under a PD law on the
joints (hips and knees held straight, each ankle's torque leaning the body back upright): what
is timed is the simulator's step with four loaded contacts (it stands for the 10 s), in two
forms:

* ``mujoco_loop_rtf``: ``mj_step`` in a Python loop with the PD law computed per step (what a
  researcher's Python controller costs there);
* ``mujoco_rollout_rtf``: ``mujoco.rollout`` of the same number of steps with the loop's
  controls given ahead (MuJoCo's C loop, no Python per step, no feedback).

Both are simulated seconds per wall second, the best of ``repeats``; the bench prints them
beside ``headless_compiled_rtf``, measured in the same run.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from exo_core.errors import ExoError
from exo_plant.models.walker9 import CONTACT_POINT_NAMES, Segment, Walker9Params

KP_N_M_RAD = 800.0  # the joints held straight
KD_N_M_S_RAD = 60.0
LEAN_N_M_RAD = 1000.0  # each ankle: the body's absolute lean (trunk + hip + knee angles)
LEAN_N_M_S_RAD = 100.0
STEP_S = 0.001


def _standing_law(q: np.ndarray, qd: np.ndarray, out: np.ndarray) -> None:
    """The six torques that keep the walker standing (``out``, walker9's joint order)."""
    out[:] = KP_N_M_RAD * -q[3:] - KD_N_M_S_RAD * qd[3:]
    for ankle, (hip, knee) in ((2, (3, 4)), (5, (6, 7))):
        out[ankle] = LEAN_N_M_RAD * (q[2] + q[hip] + q[knee]) + LEAN_N_M_S_RAD * (
            qd[2] + qd[hip] + qd[knee]
        )


def _body(name: str, pos: tuple[float, float], seg: Segment) -> str:
    """An opening body tag at ``pos`` (x, z) with the segment's mass, inertia, centre of mass."""
    (cx, cy), inertia = seg.com_m, seg.inertia_kg_m2
    return (
        f'<body name="{name}" pos="{pos[0]} 0 {pos[1]}">'
        f'<inertial pos="{cx} 0 {cy}" mass="{seg.mass_kg}" '
        f'diaginertia="{inertia} {inertia} {inertia}"/>'
    )


def _sphere(name: str, pos: tuple[float, float]) -> str:
    return (
        f'<geom name="{name}" type="sphere" size="0.005" pos="{pos[0]} 0 {pos[1]}" '
        'contype="1" conaffinity="0"/>'
    )


def walker9_mjcf(params: Walker9Params | None = None) -> str:
    """walker9's segments as MJCF (the module's model); angles counter-clockwise as walker9's."""
    p = params if params is not None else Walker9Params.from_yaml()
    pp = p.passive
    joint = f'type="hinge" axis="0 -1 0" stiffness="{pp.k1_n_m_rad}" damping="{pp.b_n_m_s_rad}"'
    legs = []
    for side in ("r", "l"):
        legs.append(
            _body(f"thigh_{side}", (0.0, 0.0), p.thigh)
            + f'<joint name="hip_{side}" {joint}/>'
            + _body(f"shank_{side}", (0.0, -p.thigh.length_m), p.shank)
            + f'<joint name="knee_{side}" {joint}/>'
            + _sphere(f"knee_{side}", (0.0, 0.0))
            + _body(f"foot_{side}", (0.0, -p.shank.length_m), p.foot)
            + f'<joint name="ankle_{side}" {joint}/>'
            + _sphere(f"ankle_{side}", (0.0, 0.0))
            + _sphere(f"heel_{side}", p.heel_m)
            + _sphere(f"toe_{side}", p.toe_m)
            + "</body></body></body>"
        )
    hip_y = p.thigh.length_m + p.shank.length_m - p.heel_m[1] + 0.001
    motors = "".join(
        f'<motor name="{j}" joint="{j}"/>'
        for j in ("hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")
    )
    return (
        '<mujoco model="walker9">'
        f'<option timestep="{STEP_S}" integrator="implicitfast" gravity="0 0 {-p.gravity_m_s2}"/>'
        '<worldbody><geom name="floor" type="plane" size="100 1 0.1" contype="0" '
        'conaffinity="1"/>'
        + _body("trunk", (0.0, hip_y), p.trunk)
        + '<joint name="hip_x" type="slide" axis="1 0 0"/>'
        '<joint name="hip_y" type="slide" axis="0 0 1"/>'
        '<joint name="trunk" type="hinge" axis="0 -1 0"/>'
        + _sphere("trunk_com", p.trunk.com_m)
        + _sphere("hip", (0.0, 0.0))
        + "".join(legs)
        + "</body></worldbody>"
        f"<actuator>{motors}</actuator></mujoco>"
    )


def require_mujoco() -> Any:
    """The ``mujoco`` module, or ``ExoError`` with one line saying how to get it."""
    try:
        import mujoco  # type: ignore[import-not-found]
    except ImportError:
        raise ExoError(
            "--mujoco: mujoco is not importable; it is not a dependency of the project: "
            "pip install --target DIR mujoco, then PYTHONPATH=DIR ./exo bench --mujoco"
        ) from None
    return mujoco


def time_mujoco(seconds: float, repeats: int) -> dict[str, float]:
    """``mujoco_loop_rtf``, ``mujoco_rollout_rtf`` and ``mujoco_contacts`` (see the module)."""
    mujoco = require_mujoco()
    model = mujoco.MjModel.from_xml_string(walker9_mjcf())
    assert model.ngeom == 1 + len(CONTACT_POINT_NAMES)
    data = mujoco.MjData(model)
    steps = round(seconds / STEP_S)
    u = np.zeros(model.nu)
    controls = np.zeros((1, steps, model.nu))  # the loop's, given ahead to the rollout

    def loop() -> None:
        mujoco.mj_resetData(model, data)
        for k in range(steps):
            _standing_law(data.qpos, data.qvel, u)
            data.ctrl[:] = u
            controls[0, k] = u
            mujoco.mj_step(model, data)

    best_loop = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        loop()
        best_loop = min(best_loop, time.perf_counter() - t0)
    contacts = int(data.ncon)
    standing = float(data.qpos[1]) + float(model.body_pos[1, 2])
    from mujoco import rollout

    state_size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    mujoco.mj_resetData(model, data)
    start = np.empty(state_size)
    mujoco.mj_getState(model, data, start, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    rollout.rollout(model, data, start[None], controls)  # warm-up
    best_rollout = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        states, _ = rollout.rollout(model, data, start[None], controls)
        best_rollout = min(best_rollout, time.perf_counter() - t0)
    # FULLPHYSICS state: time, then qpos; hip_y is qpos[1].
    rollout_height = float(states[0, -1, 2]) + float(model.body_pos[1, 2])
    return {
        "mujoco_loop_rtf": seconds / best_loop,
        "mujoco_rollout_rtf": seconds / best_rollout,
        "mujoco_contacts": contacts,
        "mujoco_hip_height_m": standing,
        "mujoco_rollout_hip_height_m": rollout_height,
    }
