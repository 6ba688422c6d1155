"""Contini's segment parameters (Hasan & Dhingra eqs 1-21) against the paper's Table 4."""

from __future__ import annotations

import dataclasses
import itertools
import math

import pytest

from exo_core.errors import ParameterError
from exo_plant.models.anthropometry import LegSegments, Segment, contini, table4

LB = 0.45359237  # kg
IN = 0.0254  # m
G_CM2 = 1e-7  # kg m^2
SUBJECT = contini(67 * IN, 163 * LB)  # Table 4's subject: 67 in, 163 lb


def _names(leg: LegSegments) -> tuple[Segment, Segment, Segment]:
    return leg.thigh, leg.shank, leg.foot


def test_masses_reproduce_table4_in_lb_and_kg() -> None:
    for segment, lb, kg in zip(
        _names(SUBJECT), (12.45, 7.67, 2.05), (5.65, 3.48, 0.93), strict=True
    ):
        assert abs(segment.mass_kg / LB - lb) <= 0.005
        assert abs(segment.mass_kg - kg) <= 0.005


def test_thigh_and_foot_inertias_reproduce_table4() -> None:
    # Checked against the g cm^2 column, which prints one more digit for the thigh (700 x 10^3)
    # than the kg m^2 column (0.070).
    for segment, printed in ((SUBJECT.thigh, (151, 700, 700)), (SUBJECT.foot, (10, 37, 41))):
        for value, p in zip(segment.inertia_kg_m2, printed, strict=True):
            assert abs(value / G_CM2 / 1e3 - p) <= 0.5


def test_shank_inertias_follow_eq20_one_unit_below_table4() -> None:
    # Not reproducible together with the printed shank mass: see the next test. The module keeps
    # the mass (7.67 lb) and evaluates eq. 20 with it. The result is one unit low in the last
    # printed digit of each entry.
    s = SUBJECT.shank
    for value, k, printed in zip(
        s.inertia_kg_m2, (0.281, 0.114, 0.275), (0.0648, 0.0107, 0.0620), strict=True
    ):
        assert value == pytest.approx(s.mass_kg * (k * 0.285 * 67 * IN) ** 2, rel=1e-12)
        assert round(value, 4) == pytest.approx(printed - 0.0001)


def test_printed_shank_mass_and_inertias_are_mutually_inconsistent() -> None:
    # Eq. 20 with S_l = 0.285 H: each printed inertia (+- half a unit) bounds the shank mass.
    # Their common range excludes 7.67 +- 0.005 lb, whatever the densities are.
    sl = 0.285 * 67 * IN
    bounds = [
        ((i - 5e-5) / (k * sl) ** 2 / LB, (i + 5e-5) / (k * sl) ** 2 / LB)
        for i, k in ((0.0648, 0.281), (0.0107, 0.114), (0.0620, 0.275))
    ]
    low, high = max(b[0] for b in bounds), min(b[1] for b in bounds)
    assert 7.685 < low < high < 7.690
    assert low > 7.67 + 0.005


def test_contini_with_pounds_in_c_matches_shank_inertias_but_not_masses() -> None:
    # Contini's own unit for W in C. The trade-off it makes is the reason kg is the default.
    leg = contini(67 * IN, 163 * LB, c_mass_unit="lb")
    assert [round(s.mass_kg / LB, 2) for s in _names(leg)] == [12.47, 7.69, 2.05]
    assert [round(i, 4) for i in leg.shank.inertia_kg_m2] == [0.0648, 0.0107, 0.0620]
    assert round(leg.thigh.inertia_kg_m2[1] / G_CM2 / 1e3) == 701  # Table 4: 700 x 10^3


def test_foot_com_reproduces_table4() -> None:
    assert abs(SUBJECT.foot.com_m / IN - 4.5) <= 0.05
    assert abs(SUBJECT.foot.com_m * 100 - 11.5) <= 0.05


def test_lengths_and_other_coms_follow_eqs_12_to_18() -> None:
    # Table 4 prints 16.14 in (41 cm), 18.89 in (48.79 cm) and 10.23 in (25.88 cm), and COMs of
    # 6.69 in and 7.48 in (18.92 cm). None of these follows from eqs 12-18, and several disagree
    # with their own cm values. The module follows the equations.
    h = 67.0
    expected_in = {
        "thigh": (0.245 * h, 0.41 * 0.245 * h),
        "shank": (0.285 * h, 0.393 * 0.285 * h),
        "foot": (0.152 * h, 0.445 * 0.152 * h),
    }
    for name, (length, com) in expected_in.items():
        segment = getattr(SUBJECT, name)
        assert segment.length_m / IN == pytest.approx(length, rel=1e-12)
        assert segment.com_m / IN == pytest.approx(com, rel=1e-12)
    assert SUBJECT.ankle_height_m / IN == pytest.approx(0.043 * h, rel=1e-12)  # eq. 15
    assert SUBJECT.height_m == pytest.approx(67 * IN)
    assert SUBJECT.mass_kg == pytest.approx(163 * LB)


def test_printed_thigh_inertia_implies_eq12_length_not_printed_length() -> None:
    # The printed thigh 16.14 in has digits swapped: its printed inertias need 16.41 in.
    t = table4().thigh
    implied_in = math.sqrt(t.inertia_kg_m2[1] / (t.mass_kg * 0.267**2)) / IN
    assert implied_in == pytest.approx(16.415, abs=0.01)
    assert abs(implied_in - 16.14) > 0.25


def test_table4_is_the_printed_si_values() -> None:
    t4 = table4()
    assert (t4.thigh.mass_kg, t4.shank.mass_kg, t4.foot.mass_kg) == (5.65, 3.48, 0.93)
    assert (t4.thigh.length_m, t4.shank.length_m, t4.foot.length_m) == (0.41, 0.4879, 0.2588)
    assert (t4.thigh.com_m, t4.shank.com_m, t4.foot.com_m) == (0.170, 0.1892, 0.115)
    assert t4.thigh.inertia_kg_m2 == (0.0151, 0.070, 0.070)
    assert t4.shank.inertia_kg_m2 == (0.0648, 0.0107, 0.0620)
    assert t4.foot.inertia_kg_m2 == (0.0010, 0.0037, 0.0041)
    assert (t4.height_m, t4.mass_kg) == (1.7018, 73.95)
    assert t4.ankle_height_m == pytest.approx(SUBJECT.ankle_height_m)  # eq. 15, not in Table 4


def test_smallest_moment_is_first_for_thigh_and_foot_second_for_shank() -> None:
    for leg in (SUBJECT, table4()):
        for segment, smallest in zip(_names(leg), (0, 1, 0), strict=True):
            moments = segment.inertia_kg_m2
            assert moments.index(min(moments)) == smallest


@pytest.mark.parametrize("height_m", [1.2, 1.5, 1.7018, 1.9, 2.2])
def test_heavier_subject_has_heavier_segments_same_lengths(height_m: float) -> None:
    masses = [30.0, 50.0, 73.94, 100.0, 200.0]
    legs = [contini(height_m, m) for m in masses]
    for light, heavy in itertools.pairwise(legs):
        for a, b in zip(_names(light), _names(heavy), strict=True):
            assert b.mass_kg > a.mass_kg
            assert all(ib > ia for ia, ib in zip(a.inertia_kg_m2, b.inertia_kg_m2, strict=True))
            assert (b.length_m, b.com_m) == (a.length_m, a.com_m)


@pytest.mark.parametrize("mass_kg", [30.0, 73.94, 150.0])
def test_taller_subject_has_longer_segments(mass_kg: float) -> None:
    heights = [1.0, 1.4, 1.7018, 2.0, 2.3]
    legs = [contini(h, mass_kg) for h in heights]
    for short, tall in itertools.pairwise(legs):
        assert tall.ankle_height_m > short.ankle_height_m
        for a, b in zip(_names(short), _names(tall), strict=True):
            assert b.length_m > a.length_m
            assert b.com_m > a.com_m


@pytest.mark.parametrize("leg", [SUBJECT, table4()], ids=["contini", "table4"])
def test_scaled_multiplies_masses_and_inertias_only(leg: LegSegments) -> None:
    scaled = leg.scaled(1.3)
    for a, b in zip(_names(leg), _names(scaled), strict=True):
        assert b.mass_kg == pytest.approx(1.3 * a.mass_kg, rel=1e-15)
        assert b.inertia_kg_m2 == pytest.approx(tuple(1.3 * i for i in a.inertia_kg_m2))
        assert (b.length_m, b.com_m) == (a.length_m, a.com_m)
    assert scaled.mass_kg == pytest.approx(1.3 * leg.mass_kg)
    assert (scaled.ankle_height_m, scaled.height_m) == (leg.ankle_height_m, leg.height_m)
    assert leg.scaled(1.0) == leg
    assert leg.scaled(0.5).scaled(2.0).thigh.mass_kg == pytest.approx(leg.thigh.mass_kg)


@pytest.mark.parametrize("scale", [0.0, -1.0, math.nan, math.inf])
def test_bad_mass_scale_is_named(scale: float) -> None:
    with pytest.raises(ParameterError) as err:
        SUBJECT.scaled(scale)
    assert err.value.name == "mass_scale"


@pytest.mark.parametrize(
    ("height_m", "mass_kg", "name"),
    [
        (0.0, 70.0, "height_m"),
        (-1.7, 70.0, "height_m"),
        (math.nan, 70.0, "height_m"),
        (math.inf, 70.0, "height_m"),
        (0.99, 70.0, "height_m"),
        (2.31, 70.0, "height_m"),
        (170.0, 70.0, "height_m"),  # centimetres by mistake
        (1.7, 0.0, "mass_kg"),
        (1.7, -70.0, "mass_kg"),
        (1.7, math.nan, "mass_kg"),
        (1.7, -math.inf, "mass_kg"),
        (1.7, 19.9, "mass_kg"),
        (1.7, 251.0, "mass_kg"),
    ],
)
def test_bad_subject_is_named(height_m: float, mass_kg: float, name: str) -> None:
    with pytest.raises(ParameterError) as err:
        contini(height_m, mass_kg)
    assert err.value.name == name
    assert name in str(err.value)


def test_non_number_and_unknown_unit_are_named() -> None:
    with pytest.raises(ParameterError) as err:
        contini("1.7", 70.0)  # type: ignore[arg-type]
    assert err.value.name == "height_m"
    with pytest.raises(ParameterError) as err:
        contini(1.7, 70.0, c_mass_unit="g")  # type: ignore[arg-type]
    assert err.value.name == "c_mass_unit"


def test_range_limits_are_accepted() -> None:
    for h, m in ((1.0, 20.0), (2.3, 250.0), (1.0, 250.0), (2.3, 20.0)):
        leg = contini(h, m)
        assert all(s.mass_kg > 0.0 for s in _names(leg))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"mass_kg": 0.0}, "mass_kg"),
        ({"length_m": math.nan}, "length_m"),
        ({"com_m": -0.1}, "com_m"),
        ({"com_m": 0.5}, "com_m"),  # beyond the segment's 0.4 m length
        ({"inertia_kg_m2": (0.01, 0.02, math.inf)}, "inertia_kg_m2"),
        ({"inertia_kg_m2": (0.01, 0.0, 0.02)}, "inertia_kg_m2"),
        ({"inertia_kg_m2": (0.01, 0.02)}, "inertia_kg_m2"),
        ({"inertia_kg_m2": (0.001, 0.002, 0.01)}, "inertia_kg_m2"),  # no rigid body has these
    ],
)
def test_bad_segment_is_named(kwargs: dict[str, object], name: str) -> None:
    fields: dict[str, object] = {
        "mass_kg": 5.0,
        "length_m": 0.4,
        "com_m": 0.16,
        "inertia_kg_m2": (0.015, 0.07, 0.07),
    }
    fields.update(kwargs)
    with pytest.raises(ParameterError) as err:
        Segment(**fields)  # type: ignore[arg-type]
    assert err.value.name == name


@pytest.mark.parametrize("name", ["ankle_height_m", "height_m", "mass_kg"])
def test_bad_leg_field_is_named(name: str) -> None:
    with pytest.raises(ParameterError) as err:
        dataclasses.replace(SUBJECT, **{name: 0.0})  # type: ignore[arg-type]
    assert err.value.name == name


def test_values_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        SUBJECT.thigh.mass_kg = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        SUBJECT.ankle_height_m = 1.0  # type: ignore[misc]
