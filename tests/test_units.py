"""The one vocabulary of units: constants, conversions, S-119 strings, every table's units.

References: the exact definitions (1 ft = 0.3048 m, 1 lb = 0.45359237 kg, g0 = 9.80665 m/s^2,
1 nmi = 1852 m; NIST SP 811: 1 lbf = 4.448 221 615 260 5 N exactly) and the printed sea-level
values of the U.S. Standard Atmosphere, 1976 (Table I: 1.2250 kg/m^3, 340.294 m/s; its US
customary table: 2116.2 lbf/ft^2, 2.3769e-3 slug/ft^3, 1116.45 ft/s), within their printed digits.
"""

from __future__ import annotations

import math

import pytest

from highalpha import units
from highalpha.aircraft import MassProperties, ReferenceGeometry, field_units
from highalpha.flight import QUANTITIES
from highalpha.identification import EXTRACTION_UNITS
from highalpha.sim import layout as sim_layout
from highalpha.state import UNITS as STATE_UNITS


def test_exact_constants() -> None:
    assert units.M_PER_FT == 0.3048
    assert units.FT_S_PER_KT == pytest.approx(1852.0 / 3600.0 / 0.3048, rel=1e-15)
    assert units.FT_PER_NMI == pytest.approx(6076.115485564304, rel=1e-15)
    assert units.STANDARD_GRAVITY_FT_S2 == pytest.approx(32.17404855643045, rel=1e-15)
    assert units.N_PER_LBF == pytest.approx(4.4482216152605, rel=1e-15)
    assert units.KG_PER_SLUG == pytest.approx(14.593902937206364, rel=1e-14)
    assert units.DEG_PER_RAD * units.RAD_PER_DEG == pytest.approx(1.0, rel=1e-15)


def test_sea_level_values_of_the_1976_standard() -> None:
    assert units.SEA_LEVEL_DENSITY_KG_M3 == pytest.approx(1.2250, abs=5e-5)
    assert units.SEA_LEVEL_SPEED_OF_SOUND_M_S == pytest.approx(340.294, abs=5e-4)
    assert units.SEA_LEVEL_PRESSURE_PSF == pytest.approx(2116.2, abs=0.05)
    assert units.SEA_LEVEL_DENSITY_SLUG_FT3 == pytest.approx(2.3769e-3, abs=5e-8)
    assert units.SEA_LEVEL_SPEED_OF_SOUND_FT_S == pytest.approx(1116.45, abs=5e-3)


@pytest.mark.parametrize(
    ("unit", "target", "factor"),
    [
        ("kt", "ft/s", 1852.0 / 3600.0 / 0.3048),
        ("kts", "ft/s", 1852.0 / 3600.0 / 0.3048),
        ("g", "ft/s^2", 9.80665 / 0.3048),
        ("deg/s", "rad/s", math.pi / 180.0),
        ("psf", "Pa", 0.45359237 * 9.80665 / 0.3048**2),
        ("%MAC", "cbar", 0.01),
        ("%", "1", 0.01),
        ("slug*ft^2", "kg*m^2", 0.45359237 * 9.80665 / 0.3048 * 0.3048**2),
        ("ft/min", "ft/s", 1.0 / 60.0),
    ],
)
def test_conversions_use_the_flight_test_spellings(unit, target, factor) -> None:
    linear = units.conversion(unit, target)
    assert linear.factor == pytest.approx(factor, rel=1e-12) and linear.offset == 0.0


def test_angles_are_not_pure_numbers_and_errors_are_one_line() -> None:
    with pytest.raises(units.UnitError, match="unit 'deg' is an angle, but mach needs a pure"):
        units.conversion("deg", "1", "mach")
    with pytest.raises(units.UnitError, match="unit '1/s' is a frequency, but p needs an angular"):
        units.conversion("1/s", "rad/s", "p")
    assert units.conversion("deg", "1", angles=False).factor == pytest.approx(math.pi / 180)
    with pytest.raises(units.UnitError, match="unknown unit 'furlongs per'") as error:
        units.parse("furlongs per")
    assert "\n" not in str(error.value) and isinstance(error.value, ValueError)
    assert units.kind("slug*ft^2/s") == "an angular momentum"


@pytest.mark.parametrize(
    ("s119", "ours"),
    [
        ("ft_s2", "ft/s^2"),
        ("slugft2", "slug*ft^2"),
        ("lbf_ft2", "lbf/ft^2"),
        ("_rad", "1/rad"),
        ("deg_s", "deg/s"),
        ("nd", "1"),
        ("nmi_h", "nmi/hour"),
        ("ftlbf", "ft*lbf"),
        ("slug_ft3", "slug/ft^3"),
        ("lbm", "lb"),
        ("g", "gram"),  # S-119's g is the gram
    ],
)
def test_s119_strings(s119, ours) -> None:
    assert units.from_s119(s119) == ours


def test_s119_conversions() -> None:
    assert units.s119_conversion("ft_s", "kts").factor == pytest.approx(0.3048 * 3600 / 1852)
    assert units.s119_conversion("_deg", "_rad").factor == pytest.approx(180.0 / math.pi)
    assert units.s119_conversion("dgC", "dgK").offset == pytest.approx(273.15)
    with pytest.raises(units.UnitError, match="cannot read S-119 unit 'furlong_fortnight'"):
        units.from_s119("furlong_fortnight")


def test_every_table_speaks_the_vocabulary() -> None:
    for unit in units.UNITS.values():
        units.parse(unit)
    for table in (STATE_UNITS, EXTRACTION_UNITS, {q.name: q.unit for q in QUANTITIES.values()}):
        for name, unit in table.items():
            base = name.removeprefix("sigma_")
            assert unit == units.UNITS[base], name
    # the simulation's channels parse, and share the project unit where they share a name
    for name, unit in sim_layout.CHANNELS:
        units.parse(unit)
        if name in units.UNITS:
            assert units.conversion(unit, units.UNITS[name]).factor == 1.0, name
    for owner in (ReferenceGeometry, MassProperties):
        for unit in field_units(owner).values():
            units.parse(unit)
