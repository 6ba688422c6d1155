"""The impedance law in floats gives the vector form's commands to the bit (``ImpedanceLaw``)."""

from __future__ import annotations

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig, build_law
from exo_controllers.laws.impedance import ImpedanceLaw, compensator_gains
from exo_core.units import NS_PER_S, FloatArray


def _vector_command(law: ImpedanceLaw, t_ns: int, q: FloatArray, qd: FloatArray) -> FloatArray:
    """Eqs 9-13 and 17 on numpy 3-vectors: the law as it was written before its float form."""
    grf = law._filtered_grf(law._advance_z(t_ns))
    q0, qd0, _ = law.reference_at(t_ns)
    qdd0 = law.reference_acc_at(t_ns)
    e, ed = q - q0, qd - qd0
    t_s = t_ns / NS_PER_S
    inertia, b, k = law.inertia(t_s), law.damping(t_s), law.stiffness(t_s)
    a_c, lam = law._a, np.array(law._lam)
    robot = law.robot
    t_e = robot.treadmill.external_torques(q, *grf)
    f_r, kd, kp, kf = compensator_gains(inertia, b, k, lam[2], a_c)
    w = kp * e[2] + kd * ed[2] + kf * t_e[2]
    zd = a_c * law.z + w
    v = qd0 - lam * e
    acc = qdd0 - lam * ed
    v[2] -= f_r * law.z
    acc[2] -= f_r * zd
    r = qd - v
    model_part = robot.closed_form.passivity_terms(float(q[1]), float(q[2]), qd, v, acc)
    vc = np.asarray(model_part) + robot.friction(qd) - np.array(law._k) * r + t_e
    vc[2] += law._back_emf * qd[2]
    law._z_input = w
    return np.asarray(vc)


SPLINE = {"inertia": [0.5, 2.0, 1.0], "damping": [40.0, 400.0, 90.0, 200.0]}


@pytest.mark.parametrize(
    "extra",
    [{}, SPLINE, {"grf_cutoff_hz": 30.0}],
    ids=["constant", "spline", "filtered"],
)
def test_the_float_form_gives_the_vector_forms_bits(extra: dict[str, object]) -> None:
    """Two laws fed the same states and forces, 400 steps on and off the grid, stamps repeated."""
    config = ControllerConfig.of("impedance", model="prosthesis3", control_period_s=0.0005, **extra)
    floats, vector = build_law(config), build_law(config)
    assert isinstance(floats, ImpedanceLaw) and isinstance(vector, ImpedanceLaw)
    rng = np.random.default_rng(3)
    t_ns = 0
    for step in range(400):
        q0, qd0, _ = floats.reference_at(t_ns)
        q = q0 + rng.normal(0.0, 0.05, 3)
        qd = qd0 + rng.normal(0.0, 0.5, 3)
        force = (0.0, 0.0) if step % 7 == 0 else (rng.normal(0.0, 50.0), rng.normal(400.0, 200.0))
        floats.set_ground_reaction(*force)
        vector.set_ground_reaction(*force)
        got = floats.command(t_ns, q, qd)
        want = _vector_command(vector, t_ns, q, qd)
        assert got.tobytes() == want.tobytes(), step
        assert floats.z == vector.z
        if step % 11 != 5:  # now and then the same stamp again; now and then off the grid
            t_ns += 500_000 + (1234 if step % 13 == 0 else 0)
