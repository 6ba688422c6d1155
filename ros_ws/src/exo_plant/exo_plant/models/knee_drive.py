"""The semi-active knee joint mechanism and its ultracapacitor (Khademi et al. 2018, eqs 3-6, 19).

A DC machine behind a gear of ratio ``n`` is wired to the ultracapacitor through an ideal
four-quadrant variable transformer of ratio ``r`` (Fig. 1; ``R_s`` bypassed, ``s = 0``, as in
the paper). With the machine's torque constant ``alpha``, ``a = alpha n`` and ``R = R_a``:

    i     = (r V - a qd3) / R        motor current, A (the transformer sets r V at the machine)
    tau_m = a i = u3 - (a^2 / R) qd3 the torque on the knee, with u3 = a r V / R  (eqs 3-4)
    dy/dt = -r i                     the capacitor's charge, C (V = y / C)

so ``V dy/dt = -(tau_m qd3 + R i^2)``: the stored energy changes by minus the work the drive does
on the link minus the resistive loss, eq. 19 with ``tau_m = tau_e + T_e`` (the virtual control).
A controller commands ``u3`` (eq. 5: its virtual control plus the back-emf ``a^2/R qd3``); the
drive realises it through ``r = u3 R / (a V)`` (eq. 6), limited to ``|r| <= 1`` (Section VII-A:
an amplifier's output cannot exceed its supply), so the realised ``u3`` may be smaller.

Backup mode (Section II-B: "If the capacitor completely discharges, a backup power supply would
power the JM in active mode while the capacitor would be bypassed"): below
``backup_threshold_v`` the drive runs from a backup supply of ``backup_supply_v`` and the
capacitor is disconnected (its charge is frozen). Nothing recharges a bypassed capacitor in this
model, so once entered the mode lasts to the end of the run; the plant reports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from exo_core.errors import ParameterError


@dataclass(frozen=True)
class KneeDriveParams:
    """The semi-active JM of Table I, plus the backup mode's two voltages."""

    gear_ratio: float = 50.0  # n3
    motor_constant_n_m_a: float = 0.06  # alpha3
    armature_resistance_ohm: float = 0.1  # R_a3
    b_motor_n_m_s: float = 0.0  # b3, motor side
    rotor_inertia_kg_m2: float = 1.0e-5  # m3, motor side
    capacitance_f: float = 500.0  # C3
    initial_voltage_v: float = 20.0  # V_C3 at t = 0
    backup_threshold_v: float = 0.5  # below this the capacitor counts as discharged
    backup_supply_v: float = 20.0  # the backup supply

    def __post_init__(self) -> None:
        for name in (
            "gear_ratio",
            "motor_constant_n_m_a",
            "armature_resistance_ohm",
            "capacitance_f",
            "initial_voltage_v",
            "backup_supply_v",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, value, "must be finite and > 0")
        for name in ("b_motor_n_m_s", "rotor_inertia_kg_m2", "backup_threshold_v"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, value, "must be finite and >= 0")


class KneeDrive:
    """Electrical relations of the drive; no state (the charge is the plant's)."""

    def __init__(self, params: KneeDriveParams) -> None:
        self.params = p = params
        self.torque_constant = p.motor_constant_n_m_a * p.gear_ratio  # a = alpha n, N m/A
        self.resistance_ohm = p.armature_resistance_ohm
        self.back_emf_damping = self.torque_constant**2 / self.resistance_ohm  # a^2/R, N m s
        self.reflected_inertia_kg_m2 = p.rotor_inertia_kg_m2 * p.gear_ratio**2
        self.initial_charge_c = p.capacitance_f * p.initial_voltage_v

    def energy_j(self, charge_c: float) -> float:
        """Stored energy ``y^2 / (2 C)``, J."""
        return 0.5 * charge_c * charge_c / self.params.capacitance_f

    def modulation(self, u3_n_m: float, charge_c: float) -> tuple[float, float, float]:
        """``(r3, supply_v, u3_realised)`` for a commanded ``u3`` at the charge ``y``.

        ``supply_v`` is 0 when the capacitor powers the drive, else the backup's voltage.
        """
        r3, supply_v = self.ratio(u3_n_m, charge_c)
        r3 = min(1.0, max(-1.0, r3))
        volts = supply_v or charge_c / self.params.capacitance_f
        return r3, supply_v, self.torque_constant * r3 * volts / self.resistance_ohm

    def ratio(self, u3_n_m: float, charge_c: float) -> tuple[float, float]:
        """``(r3, supply_v)`` of eq. 6 before the ``|r3| <= 1`` limit."""
        volts = charge_c / self.params.capacitance_f
        supply_v = 0.0
        if volts < self.params.backup_threshold_v:
            supply_v = volts = self.params.backup_supply_v
        return u3_n_m * self.resistance_ohm / (self.torque_constant * volts), supply_v

    def link_torque(self, u3_n_m: Any, knee_rate_rad_s: Any) -> Any:
        """Torque the drive puts on the link, ``u3 - (a^2/R) qd3`` (eq. 4), N m (floats or arrays).

        ``u3`` is the realised drive input (eq. 5's virtual control, back-emf cancellation
        included).
        """
        return u3_n_m - self.back_emf_damping * knee_rate_rad_s

    def current(self, r3: float, volts: float, knee_rate_rad_s: float) -> float:
        """Motor current ``(r V - a qd3) / R``, A."""
        return (r3 * volts - self.torque_constant * knee_rate_rad_s) / self.resistance_ohm
