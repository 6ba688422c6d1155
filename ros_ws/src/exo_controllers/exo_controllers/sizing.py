"""The stated rule that sizes a joint PID from the reference it tracks (no feedforward).

Per joint ``j``, from frictionless inverse dynamics along one period of the reference (the peak
``|u0_j|``) and the smallest diagonal inertia ``M_jj`` along it:

* ``kp_j = peak |u0_j| / e_max``: the proportional term alone supplies the peak torque at an
  error of ``e_max`` (0.02 rad);
* ``kd_j = 2 sqrt(kp_j M_jj)``: damping ratio 1 on the joint alone;
* ``ki_j = kp_j w_n / 5`` with ``w_n = sqrt(kp_j / M_jj)``: the integral five times slower than
  the PD corner.

``settings.PID_DEFAULTS['leg7']`` (the out-and-back movement) and ``PID_LEG7_PAPER_LOAD`` are its
values to two significant digits. At 1 kHz the hold allows them: ``kd dt / M_jj <= 0.27``.
"""

from __future__ import annotations

import numpy as np

from exo_core.units import FloatArray
from exo_plant.models.base import Model
from exo_plant.references.base import Reference

ERROR_AT_PEAK_RAD = 0.02
SAMPLES = 400


def pid_gains_by_rule(
    model: Model, reference: Reference, error_rad: float = ERROR_AT_PEAK_RAD
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(kp, ki, kd)`` of the module's rule for ``model`` tracking ``reference``."""
    t = np.linspace(0.0, reference.phase_duration_s, SAMPLES, endpoint=False)
    s = reference.sample_many(t)
    u0 = np.array([model.inverse_dynamics(s.q[i], s.qd[i], s.qdd[i]) for i in range(SAMPLES)])
    inertia = np.array([np.diag(model.mass_matrix(s.q[i])) for i in range(SAMPLES)]).min(axis=0)
    kp = np.abs(u0).max(axis=0) / error_rad
    wn = np.sqrt(kp / inertia)
    return kp, kp * wn / 5.0, 2.0 * np.sqrt(kp * inertia)


def two_digits(values: FloatArray) -> tuple[float, ...]:
    """Each value to two significant digits, as the gain tables hold them."""
    return tuple(float(f"{v:.2g}") for v in values)
