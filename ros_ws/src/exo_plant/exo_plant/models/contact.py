"""The smooth point-contact law of the gait2d family of models (walker9's feet, joints, trunk).

Source: ``data/gait2d_parameters.yaml`` (copied from ``shared/data/gait2d_parameters.yaml``),
section ``contact``; the same law as Ackermann & van den Bogert (2010) and the gait2de/gait2dem
Autolev models that Nataraj & van den Bogert (2017) simulate. For a point at height ``y`` (m,
ground at ``y = 0``) moving with world velocity ``(xd, yd)``:

* penetration ``d = (|y| - y) / 2``, i.e. ``max(-y, 0)``;
* normal force ``Fy = (k d^3 - y)(1 - b yd)``: a cubic spring in the ground, a very weak
  (1 N/m) linear term everywhere, so the force and its derivatives are continuous at ``y = 0``
  (the paper: "a very weak linear elastic term for vertical forces when the foot was above the
  ground"), and damping proportional to the force;
* friction ``Fx = -mu Fy (2 / (1 + exp(-xd / v0)) - 1)``, a logistic smoothing of Coulomb's law.
  That bracket equals ``tanh(xd / (2 v0))`` exactly; the tanh form is evaluated here because
  ``exp(-xd / v0)`` overflows for ``xd < -7`` m/s at ``v0 = 0.01`` m/s.

The functions are vectorized over any number of points and have no state, so the law can be
tested on its own (``exo_plant/test/test_model_walker9.py``); ``contact_partials`` gives the
analytic derivatives the model's linearization needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from exo_core.errors import ParameterError
from exo_core.units import FloatArray


@dataclass(frozen=True)
class ContactLaw:
    """Constants of the contact law, SI units.

    They are the YAML's ``contact`` entries ``stiffness_k`` (N/m^3), ``damping_b`` (s/m),
    ``friction_mu`` and ``velocity_v0`` (m/s); there are no defaults here, so the YAML stays the
    one source of the values (``Walker9Params.from_yaml``).
    """

    stiffness_n_m3: float
    damping_s_m: float
    friction_mu: float
    velocity_v0_m_s: float

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not math.isfinite(value):
                raise ParameterError(f.name, value, "must be finite")
            if f.name == "velocity_v0_m_s":
                if value <= 0.0:
                    raise ParameterError(f.name, value, "must be > 0 (friction smoothing)")
            elif value < 0.0:
                raise ParameterError(f.name, value, "must be >= 0")


class ContactPartials(NamedTuple):
    """The contact forces and their partial derivatives at each point (arrays of equal shape)."""

    fx: FloatArray
    fy: FloatArray
    dfx_dy: FloatArray
    dfx_dxd: FloatArray
    dfx_dyd: FloatArray
    dfy_dy: FloatArray
    dfy_dyd: FloatArray


def contact_force(
    y: FloatArray, xd: FloatArray, yd: FloatArray, law: ContactLaw
) -> tuple[FloatArray, FloatArray]:
    """World-frame ``(Fx, Fy)`` on points at heights ``y`` with velocities ``(xd, yd)``.

    Args:
        y: Heights above the ground, m (negative in the ground).
        xd: Horizontal velocities, m/s.
        yd: Vertical velocities, m/s.
        law: The law's constants.

    Returns:
        ``(Fx, Fy)``, N, same shape as ``y``.
    """
    d = 0.5 * (np.abs(y) - y)
    fy = (law.stiffness_n_m3 * d**3 - y) * (1.0 - law.damping_s_m * yd)
    fx = -law.friction_mu * fy * np.tanh(xd / (2.0 * law.velocity_v0_m_s))
    return fx, fy


def contact_partials(
    y: FloatArray, xd: FloatArray, yd: FloatArray, law: ContactLaw
) -> ContactPartials:
    """Forces and their analytic partials (``Fx`` does not depend on ``yd`` except via ``Fy``).

    With ``s = tanh(xd / 2 v0)`` and ``dd/dy = -1`` in the ground (0 above it; ``d^2 = 0`` at
    ``y = 0`` so the kink of ``d`` never shows): ``dFy/dy = -(3 k d^2 + 1)(1 - b yd)``,
    ``dFy/dyd = -b (k d^3 - y)``, ``dFx/d(y, yd) = -mu s dFy/d(y, yd)``,
    ``dFx/dxd = -mu Fy (1 - s^2) / (2 v0)``.
    """
    k, b, mu, v0 = law.stiffness_n_m3, law.damping_s_m, law.friction_mu, law.velocity_v0_m_s
    d = 0.5 * (np.abs(y) - y)
    spring = k * d**3 - y
    damping = 1.0 - b * yd
    fy = spring * damping
    s = np.tanh(xd / (2.0 * v0))
    dfy_dy = -(3.0 * k * d**2 + 1.0) * damping
    dfy_dyd = -b * spring
    return ContactPartials(
        fx=-mu * fy * s,
        fy=fy,
        dfx_dy=-mu * s * dfy_dy,
        dfx_dxd=-mu * fy * (1.0 - s**2) / (2.0 * v0),
        dfx_dyd=-mu * s * dfy_dyd,
        dfy_dy=dfy_dy,
        dfy_dyd=dfy_dyd,
    )
