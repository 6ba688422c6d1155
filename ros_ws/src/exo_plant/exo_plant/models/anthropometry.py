"""Lower-extremity segment parameters from height and mass (Hasan & Dhingra 2022, eqs 1-21).

The paper takes Contini's (1972) regressions for thigh, shank and foot. They work in inches,
pounds and lb/ft^3; :func:`contini` takes and returns SI and converts at the edges
(1 lb = 0.45359237 kg, 1 in = 0.0254 m, water = 1000 kg/m^3 = 62.428 lb/ft^3). Read as below,
the equations are (``H`` height in inches, ``W`` body weight in pounds)::

    C   = H / W_C^(1/3)                                         (1)
    B_d = (0.6905 + 0.0297 C) * 62.428        lb/ft^3           (1)
    T_d = 1.035 + 0.814 B_d,  S_d = 1.065 + B_d,  F_d = 1.071 + B_d   lb/ft^3   (2)-(4)
    B_v = W / B_d                             ft^3              (5)
    T_v, S_v, F_v = 0.0922, 0.0464, 0.0124 times B_v            (6)-(8)
    T_m = T_v T_d,  S_m = S_v S_d,  F_m = F_v F_d  lb           (9)-(11)
    T_l, S_l, F_l, A_g = 0.245, 0.285, 0.152, 0.043 times H     (12)-(15)
    T_cm, S_cm, F_cm = 0.41 T_l, 0.393 S_l, 0.445 F_l           (16)-(18)
    I = m (k l)^2 for the radius-of-gyration ratios k of        (19)-(21)
        thigh (0.124, 0.267, 0.267), shank (0.281, 0.114, 0.275), foot (0.124, 0.245, 0.257)

How the garbled text was read, and why (checked against Table 4: 163 lb, 67 in):

* ``0.6905 + 0.0297 C`` is a specific gravity (g/cm^3). The paper labels ``B_d`` in lb/ft^3, and
  eqs 2-4 only reproduce Table 4 when applied LITERALLY to ``B_d`` in lb/ft^3 (specific gravity
  times 62.428). Table 4's thigh is 12.45 / (0.0922 * 163) = 0.828 times the body's density,
  which the literal reading gives (1.035 / B_d + 0.814). Read as specific gravities, eq. 2
  makes the thigh denser than the body (1.035 + 0.814 * 1.055 = 1.89, a 27 lb thigh). Even
  1.035 alone is 0.98 of the body's 1.055 (a 14.7 lb thigh). The resulting
  segment "densities" are not physical. They are simply what the paper computed.
* The weight ``W_C`` in ``C`` must be in KILOGRAMS (73.94 kg) to give Table 4's masses
  (default ``c_mass_unit="kg"``). Contini, and the paper's own text, define it in pounds. With
  pounds (``c_mass_unit="lb"``) the masses come out 12.47 / 7.69 / 2.05 lb instead of
  12.45 / 7.67 / 2.05 lb, and Table 4 prints both the lb and the kg values of all three masses.
  Pounds give a body specific gravity of 1.055, kilograms an unphysical 1.165. ``W`` in eq. 5 is
  in pounds either way.
* Lengths, centres of mass and inertias (eqs 12-21) are the printed formulas. Inertias are
  evaluated in lb in^2 and converted to kg m^2.

What reproduces, to the printed digits (kg m^2 values also checked against the g cm^2 column,
which has three digits for the thigh: 700 x 10^3):

==================  =========================  ===========================  =================
quantity            Table 4                    :func:`contini`              reproduced
==================  =========================  ===========================  =================
masses              12.45 / 7.67 / 2.05 lb     12.447 / 7.674 / 2.051 lb    yes (lb and kg)
thigh inertia       0.0151 / 0.070 / 0.070     0.01509 / 0.06997 / 0.06997  yes
foot inertia        0.001 / 0.0037 / 0.0041    0.00096 / 0.00374 / 0.00411  yes
shank inertia       0.0648 / 0.0107 / 0.0620   0.06466 / 0.01064 / 0.06192  no, -0.15 %
foot COM            4.5 in (11.5 cm)           4.532 in (11.51 cm)          yes
thigh length        16.14 in (41 cm)           16.415 in (41.69 cm)         no
shank length        18.89 in (48.79 cm)        19.095 in (48.50 cm)         no
foot length         10.23 in (25.88 cm)        10.184 in (25.87 cm)         no
thigh COM           6.69 in ("170 cm")         6.730 in (17.09 cm)          no
shank COM           7.48 in (18.92 cm)         7.504 in (19.06 cm)          no
==================  =========================  ===========================  =================

Where the table is not reproduced, :func:`contini` follows the equations:

* The shank cannot match both its printed mass and its printed inertias under any density
  reading. Eq. 20 with ``S_l = 0.285 H`` needs ``S_m`` between 7.685 and 7.690 lb for all three
  printed inertias, and the printed mass is 7.67 lb. Pound-valued ``C`` matches the shank
  inertias but misses the thigh and shank masses and the thigh's 700 x 10^3 g cm^2. That
  reproduces 8 of the 12 mass and inertia entries, against 9 with kilograms. This module keeps
  the masses and computes the shank inertias from them, one unit low in the last printed digit.
* The thigh inertias need ``T_l`` = 16.41-16.42 in, which is eq. 12's 16.415 in. The printed
  16.14 in therefore has two digits swapped, and its 41 cm is the swapped value converted. The
  foot inertias rule out 10.23 in: they need 10.15-10.20 in, and eq. 14 gives 10.184 in.
* The shank length and the thigh and shank COM entries do not agree with their own cm values
  (18.89 in = 47.98 cm, not 48.79; 7.48 in = 19.00 cm, not 18.92) or with eqs 13, 16 and 17.
  "170 cm" is 17.0 cm with the decimal point lost (6.69 in = 16.99 cm).

:func:`table4` returns the table's own SI numbers, for comparison and as the default subject of
the 7-DOF model.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Final, Literal

from exo_core.errors import ParameterError

LB_KG: Final = 0.45359237
"""One pound (avoirdupois) in kilograms, exact."""
IN_M: Final = 0.0254
"""One inch in metres, exact."""
WATER_LB_FT3: Final = 1000.0 * (12.0 * IN_M) ** 3 / LB_KG
"""Water, 1000 kg/m^3, in lb/ft^3 (62.428): turns a specific gravity into a density."""

HEIGHT_RANGE_M: Final = (1.0, 2.3)
"""Heights accepted by :func:`contini`: regressions from adults, not valid far outside."""
MASS_RANGE_KG: Final = (20.0, 250.0)
"""Masses accepted by :func:`contini`."""

# Eqs 6-8: segment volume as a fraction of body volume (thigh, shank, foot).
_VOLUME_FRACTION: Final = (0.0922, 0.0464, 0.0124)
# Eqs 2-4: segment density = offset + slope * body density, both in lb/ft^3 (read literally).
_DENSITY_OFFSET_LB_FT3: Final = (1.035, 1.065, 1.071)
_DENSITY_SLOPE: Final = (0.814, 1.0, 1.0)
# Eqs 12-14 (segment length / height) and 15 (ankle-to-sole height / height).
_LENGTH_FRACTION: Final = (0.245, 0.285, 0.152)
_ANKLE_HEIGHT_FRACTION: Final = 0.043
# Eqs 16-18: centre-of-mass distance from the proximal joint / segment length.
_COM_FRACTION: Final = (0.41, 0.393, 0.445)
# Eqs 19-21: radius of gyration / segment length, in the order the paper prints the diagonal.
_GYRATION_FRACTION: Final = (
    (0.124, 0.267, 0.267),
    (0.281, 0.114, 0.275),
    (0.124, 0.245, 0.257),
)


def _positive_finite(name: str, value: object) -> float:
    """``value`` as a float, or a :class:`ParameterError` naming ``name`` if not finite and > 0."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(name, value, "must be a real number")
    number = float(value)
    if not (math.isfinite(number) and number > 0.0):
        raise ParameterError(name, value, "must be finite and > 0")
    return number


@dataclass(frozen=True)
class Segment:
    """Mass properties of one rigid segment (thigh, shank or foot), SI units.

    Attributes:
        mass_kg: Segment mass (eqs 9-11).
        length_m: Segment length (eqs 12-14). For the foot this is its length, not the
            ankle-to-sole height.
        com_m: Distance of the centre of mass from the proximal joint (hip, knee or ankle) along
            the segment (eqs 16-18). Must not exceed ``length_m``.
        inertia_kg_m2: Principal moments about the centre of mass, in the order eqs 19-21
            print the diagonal. The paper does not say which axis each belongs to. The smallest
            one (radius of gyration about 0.12 of the length) is presumably the moment about the
            segment's long axis, and the other two are about transverse axes. The smallest is the
            FIRST entry for thigh and foot but the SECOND for the shank, so look for it rather
            than assume a position. The moments must satisfy the triangle inequality
            (each <= the sum of the other two), or no rigid body has them.
    """

    mass_kg: float
    length_m: float
    com_m: float
    inertia_kg_m2: tuple[float, float, float]

    def __post_init__(self) -> None:
        for name in ("mass_kg", "length_m", "com_m"):
            object.__setattr__(self, name, _positive_finite(name, getattr(self, name)))
        if self.com_m > self.length_m:
            raise ParameterError("com_m", self.com_m, f"must be <= length_m = {self.length_m}")
        moments = self.inertia_kg_m2
        if not isinstance(moments, tuple) or len(moments) != 3:
            raise ParameterError("inertia_kg_m2", moments, "must be a tuple of 3 values")
        values = tuple(_positive_finite("inertia_kg_m2", m) for m in moments)
        if 2.0 * max(values) > sum(values) * (1.0 + 1e-12):
            raise ParameterError(
                "inertia_kg_m2", moments, "principal moments must satisfy the triangle inequality"
            )
        object.__setattr__(self, "inertia_kg_m2", values)

    def scaled(self, mass_scale: float) -> Segment:
        """This segment with its mass and inertia times ``mass_scale`` and the same geometry."""
        s = _positive_finite("mass_scale", mass_scale)
        i1, i2, i3 = self.inertia_kg_m2
        return Segment(self.mass_kg * s, self.length_m, self.com_m, (i1 * s, i2 * s, i3 * s))


@dataclass(frozen=True)
class LegSegments:
    """One leg of a subject: three segments plus the ankle height, SI units.

    Attributes:
        thigh: Hip to knee.
        shank: Knee to ankle.
        foot: Ankle to toe (length and centre of mass along the foot).
        ankle_height_m: Ankle joint to the sole (``A_g``, eq. 15).
        height_m: Height of the subject the segments were computed for.
        mass_kg: Body mass of that subject.
    """

    thigh: Segment
    shank: Segment
    foot: Segment
    ankle_height_m: float
    height_m: float
    mass_kg: float

    def __post_init__(self) -> None:
        for name in ("thigh", "shank", "foot"):
            if not isinstance(getattr(self, name), Segment):
                raise ParameterError(name, getattr(self, name), "must be a Segment")
        for name in ("ankle_height_m", "height_m", "mass_kg"):
            object.__setattr__(self, name, _positive_finite(name, getattr(self, name)))

    def scaled(self, mass_scale: float) -> LegSegments:
        """A copy whose segment masses and inertias are all times ``mass_scale``.

        A controller's model built from this copy gets a mass mismatch with the plant while
        every length stays the same. The body mass is scaled too, so the segments stay the same
        fractions of it.

        Raises:
            ParameterError: ``mass_scale`` not finite and > 0.
        """
        s = _positive_finite("mass_scale", mass_scale)
        return LegSegments(
            thigh=self.thigh.scaled(s),
            shank=self.shank.scaled(s),
            foot=self.foot.scaled(s),
            ankle_height_m=self.ankle_height_m,
            height_m=self.height_m,
            mass_kg=self.mass_kg * s,
        )


def contini(
    height_m: float, mass_kg: float, *, c_mass_unit: Literal["kg", "lb"] = "kg"
) -> LegSegments:
    """Segment parameters of a subject from Contini's regressions as the paper applies them.

    Uses eqs 1-21 as read in the module docstring. The default reproduces Table 4's masses.

    Args:
        height_m: Standing height, within :data:`HEIGHT_RANGE_M`.
        mass_kg: Body mass, within :data:`MASS_RANGE_KG`.
        c_mass_unit: Unit of the weight in eq. 1's ``C = H W^(-1/3)``. ``"kg"`` is what
            reproduces the paper's Table 4. ``"lb"`` is Contini's definition, which matches the
            shank inertias but not the masses (see the module docstring).

    Returns:
        The thigh, shank and foot of that subject, SI.

    Raises:
        ParameterError: A non-finite, non-positive or implausible height or mass (named
            ``height_m`` / ``mass_kg``), or an unknown ``c_mass_unit``.
    """
    h_m = _positive_finite("height_m", height_m)
    m_kg = _positive_finite("mass_kg", mass_kg)
    lo, hi = HEIGHT_RANGE_M
    if not lo <= h_m <= hi:
        raise ParameterError("height_m", height_m, f"must be within {lo}-{hi} m for an adult")
    lo, hi = MASS_RANGE_KG
    if not lo <= m_kg <= hi:
        raise ParameterError("mass_kg", mass_kg, f"must be within {lo}-{hi} kg for an adult")
    if c_mass_unit not in ("kg", "lb"):
        raise ParameterError("c_mass_unit", c_mass_unit, "must be 'kg' or 'lb'")

    h_in = h_m / IN_M
    w_lb = m_kg / LB_KG
    c = h_in / (m_kg if c_mass_unit == "kg" else w_lb) ** (1.0 / 3.0)  # eq. 1
    body_density = (0.6905 + 0.0297 * c) * WATER_LB_FT3  # eq. 1, lb/ft^3
    body_volume = w_lb / body_density  # eq. 5, ft^3
    segments = []
    for i in range(3):
        density = _DENSITY_OFFSET_LB_FT3[i] + _DENSITY_SLOPE[i] * body_density  # eqs 2-4
        mass_lb = _VOLUME_FRACTION[i] * body_volume * density  # eqs 6-11
        length_in = _LENGTH_FRACTION[i] * h_in  # eqs 12-14
        k1, k2, k3 = (k * length_in for k in _GYRATION_FRACTION[i])  # eqs 19-21, in
        to_si = LB_KG * IN_M**2  # lb in^2 -> kg m^2
        segments.append(
            Segment(
                mass_kg=mass_lb * LB_KG,
                length_m=length_in * IN_M,
                com_m=_COM_FRACTION[i] * length_in * IN_M,  # eqs 16-18
                inertia_kg_m2=(
                    mass_lb * k1 * k1 * to_si,
                    mass_lb * k2 * k2 * to_si,
                    mass_lb * k3 * k3 * to_si,
                ),
            )
        )
    thigh, shank, foot = segments
    return LegSegments(
        thigh=thigh,
        shank=shank,
        foot=foot,
        ankle_height_m=_ANKLE_HEIGHT_FRACTION * h_in * IN_M,  # eq. 15
        height_m=h_m,
        mass_kg=m_kg,
    )


def table4() -> LegSegments:
    """The paper's Table 4 as printed, using its SI (parenthesised) numbers.

    Garbled cells are read as follows. The thigh COM "170 cm" is 17.0 cm (6.69 in). The foot
    inertia "10 x 10^3 g cm^2" is 0.0010 kg m^2. Table 4 gives no ankle height, so it comes from
    eq. 15 for the 67 in subject (2.881 in). Mass and height are the table's 73.95 kg and
    170.18 cm (163 lb is 73.94 kg). Where these values disagree with eqs 1-21, see the module
    docstring.
    """
    return LegSegments(
        thigh=Segment(5.65, 0.41, 0.170, (0.0151, 0.070, 0.070)),
        shank=Segment(3.48, 0.4879, 0.1892, (0.0648, 0.0107, 0.0620)),
        foot=Segment(0.93, 0.2588, 0.115, (0.0010, 0.0037, 0.0041)),
        ankle_height_m=_ANKLE_HEIGHT_FRACTION * 67.0 * IN_M,
        height_m=1.7018,
        mass_kg=73.95,
    )
