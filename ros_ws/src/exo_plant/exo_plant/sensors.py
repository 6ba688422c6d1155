"""What a plant measures besides its joints, as typed records (prosthesis3's belt and knee).

A model with sensors of its own (``Prosthesis3Model.sensors``) reports them per state, and the
plant core adds what its knee drive realised over the last period; ``Measurement`` carries each
as an optional field (None for the models without them), so a reader asks for a field by name
and the type checker knows it is there, instead of a dict keyed by strings.

Named tuples, not frozen dataclasses: prosthesis3's plant makes three of them every step (up to
40 000 a second of sim time), and a frozen dataclass sets each field through
``object.__setattr__`` (``KneeEnergy``'s six: 1.6 us against 0.5, ``timeit``, 2026-12-24).
"""

from __future__ import annotations

from typing import NamedTuple


class GroundReaction(NamedTuple):
    """The ground's force on the foot (prosthesis3: the belt's), N, x forward, z up."""

    fx_n: float
    fz_n: float


class KneeEnergy(NamedTuple):
    """The regenerative knee's ultracapacitor and the energy integrals of the state.

    Attributes:
        capacitor_v: Its voltage, V.
        capacitor_c: Its charge, C.
        capacitor_j: Its stored energy ``y^2 / 2C``, J.
        e_mech_j: ``int tau_m qd3 dt``, the drive's work on the knee link since the start, J.
        e_loss_j: ``int R i^2 dt``, the copper loss since the start, J.
        e_backup_j: The energy drawn from the backup supply since the start, J.
    """

    capacitor_v: float
    capacitor_c: float
    capacitor_j: float
    e_mech_j: float
    e_loss_j: float
    e_backup_j: float


class DriveInput(NamedTuple):
    """What the knee drive realised over the last period (all zero before the first).

    Attributes:
        r3: The modulation ratio held, in [-1, 1].
        r3_limited: The command asked for more than the supply gives (realised smaller).
        backup: The capacitor was discharged and the backup supply drove the knee.
    """

    r3: float = 0.0
    r3_limited: bool = False
    backup: bool = False


NO_DRIVE_INPUT = DriveInput()
