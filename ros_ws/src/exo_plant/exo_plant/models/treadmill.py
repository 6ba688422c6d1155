"""The treadmill under the prosthesis test robot's point foot (Khademi et al. 2018, eqs 29-32).

The belt is a spring in the vertical (eq. 31) and a smoothed Coulomb friction along it:

    L_z = q1 + l2 sin q2 + l3 sin(q2 + q3)           foot depth below the hip origin (eq. 30)
    fz  = delta (L_z - S_z)  if L_z > S_z, else 0     N, belt on foot, up
    fx  = -gamma fz tanh(v_r / (2 v0))               N, belt on foot, forward
    v_r = v_w - v_belt                                foot velocity relative to the belt surface

``(1 - exp(-x)) / (1 + exp(-x))`` of eq. 31 is ``tanh(x / 2)``. The generalized force on the
robot is ``J^T [fx, -fz]`` in the paper's z-down frame, and ``T_e`` of eqs 1 and 29, which sits
on the left-hand side of the dynamics, is its negative:

    T_e = [fz, fz (l2 c2 + l3 c23) + fx (l2 s2 + l3 s23), fz l3 c23 + fx l3 s23]

i.e. eq. 29 with the paper's ``F_z = fz`` and ``F_x = -fx`` (the forces the foot exerts on the
belt).

The belt's direction is a choice the extracted text does not settle (tested both ways). x points
forward, the walking direction: the knee's flexion ``q3 > 0`` moves the foot to smaller
``L_x = l2 c2 + l3 c23``. Eq. 32 writes the slip as ``v_r = v_w - v_t``, i.e. a belt surface
moving at ``+v_t`` along x, and that is the default (``belt_direction = +1``): it makes eq. 31 a
Coulomb friction opposing the slip. With it, and the reference's Winter-shaped ground reaction,
a stiff knee drains the capacitor and a compliant one drains less (Table V P1: -84.3 J over
10 s; the ``compliant`` preset: -30.1 J); of the settings we found, only a time-varying
impedance (the ``low`` preset: +41.5 J at 0.037 rad) charges it while it tracks (see the
README's prosthesis section). A belt under a subject walking forward moves backward
(``belt_direction = -1``, ``v_belt = -v_t``); the reference's stance foot moves back at
0.55-1.83 m/s (mean 1.0), so the belt drags it back for part of stance and the knee must hold
more: along the reference a tracking knee then costs -617 J over 10 s at the capacitor, against
-76 J with the default direction (inverse dynamics; ``tests/test_model_prosthesis3.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from exo_core.errors import ParameterError
from exo_core.units import FloatArray


@dataclass(frozen=True)
class TreadmillParams:
    """Point-foot model of Table I."""

    stiffness_n_m: float = 37000.0  # delta, belt stiffness
    friction: float = 0.25  # gamma
    v0_m_s: float = 0.01  # velocity scaling of the friction
    belt_speed_m_s: float = 1.25  # v_t
    standoff_m: float = 0.918  # S_z, hip origin to belt surface
    belt_direction: float = 1.0  # +1: belt surface along +x as eq. 32 reads; -1: backward

    def __post_init__(self) -> None:
        for name in ("stiffness_n_m", "v0_m_s", "standoff_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, value, "must be finite and > 0")
        if self.belt_direction not in (1.0, -1.0):
            raise ParameterError("belt_direction", self.belt_direction, "must be +1 or -1")
        for name in ("friction", "belt_speed_m_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, value, "must be finite and >= 0")


class Treadmill:
    """Ground reaction on the foot of a thigh of ``l2_m`` and a shank of ``l3_m``."""

    def __init__(self, params: TreadmillParams, l2_m: float, l3_m: float) -> None:
        self.params = params
        self.l2, self.l3 = l2_m, l3_m
        self._belt_v = params.belt_direction * params.belt_speed_m_s  # belt surface along x

    def foot(self, q: FloatArray, qd: FloatArray) -> tuple[float, float, float, float]:
        """``(L_x, L_z, v_w, dL_z/dt)``: foot ahead of and below the hip origin, and rates."""
        q1, q2, q3 = float(q[0]), float(q[1]), float(q[2])
        d1, d2, d3 = float(qd[0]), float(qd[1]), float(qd[2])
        s2, c2 = math.sin(q2), math.cos(q2)
        s23, c23 = math.sin(q2 + q3), math.cos(q2 + q3)
        l2, l3 = self.l2, self.l3
        lx = l2 * c2 + l3 * c23
        lz = q1 + l2 * s2 + l3 * s23
        vw = -d2 * (l2 * s2 + l3 * s23) - d3 * l3 * s23
        vz = d1 + d2 * (l2 * c2 + l3 * c23) + d3 * l3 * c23
        return lx, lz, vw, vz

    def ground_reaction(self, q: FloatArray, qd: FloatArray) -> tuple[float, float]:
        """``(fx, fz)``: the belt's force on the foot, N (x forward, z up)."""
        p = self.params
        _, lz, vw, _ = self.foot(q, qd)
        depth = lz - p.standoff_m
        if depth <= 0.0:
            return 0.0, 0.0
        fz = p.stiffness_n_m * depth
        fx = -p.friction * fz * math.tanh((vw - self._belt_v) / (2.0 * p.v0_m_s))
        return fx, fz

    def generalized_force(self, q: FloatArray, qd: FloatArray) -> tuple[FloatArray, float, float]:
        """``(T_e, fx, fz)``: eq. 29's ``T_e`` (left-hand side of eq. 1) and the force."""
        fx, fz = self.ground_reaction(q, qd)
        return self.external_torques(q, fx, fz), fx, fz

    def generalized_scalar(
        self, q1: float, q2: float, q3: float, d2: float, d3: float
    ) -> tuple[float, float, float]:
        """``T_e`` of the state in floats (the integrator's hot path; same as above)."""
        l2, l3 = self.l2, self.l3
        s2, s23 = math.sin(q2), math.sin(q2 + q3)
        if q1 + l2 * s2 + l3 * s23 <= self.params.standoff_m:
            return 0.0, 0.0, 0.0
        t1, t2, t3, _, _ = self.generalized_parts(q1, q2, q3, d2, d3, math)
        return t1, t2, t3

    def generalized_parts(
        self, q1: Any, q2: Any, q3: Any, d2: Any, d3: Any, lib: Any
    ) -> tuple[Any, Any, Any, Any, Any]:
        """``(T_e1, T_e2, T_e3, fx, fz)`` by components: floats (``lib=math``) or arrays."""
        p = self.params
        l2, l3 = self.l2, self.l3
        s2, s23 = lib.sin(q2), lib.sin(q2 + q3)
        c2, c23 = lib.cos(q2), lib.cos(q2 + q3)
        depth = q1 + l2 * s2 + l3 * s23 - p.standoff_m
        fz = p.stiffness_n_m * depth * (depth > 0.0)
        vw = -d2 * (l2 * s2 + l3 * s23) - d3 * l3 * s23
        fx = -p.friction * fz * lib.tanh((vw - self._belt_v) / (2.0 * p.v0_m_s))
        return (
            fz,
            fz * (l2 * c2 + l3 * c23) + fx * (l2 * s2 + l3 * s23),
            fz * l3 * c23 + fx * l3 * s23,
            fx,
            fz,
        )

    def external_torques(self, q: FloatArray, fx: float, fz: float) -> FloatArray:
        """Eq. 29's ``T_e`` for a measured belt force ``(fx, fz)`` on the foot."""
        return np.array(self.external_torque_parts(float(q[1]), float(q[2]), fx, fz))

    def external_torque_parts(
        self, q2: float, q3: float, fx: float, fz: float
    ) -> tuple[float, float, float]:
        """``external_torques`` at thigh and knee angles ``q2``, ``q3``, in floats."""
        if fx == 0.0 and fz == 0.0:
            return 0.0, 0.0, 0.0
        s2, c2 = math.sin(q2), math.cos(q2)
        s23, c23 = math.sin(q2 + q3), math.cos(q2 + q3)
        l2, l3 = self.l2, self.l3
        return (
            fz,
            fz * (l2 * c2 + l3 * c23) + fx * (l2 * s2 + l3 * s23),
            fz * l3 * c23 + fx * l3 * s23,
        )
