"""The project's one vocabulary of units: quantities, unit strings, conversions and constants.

Quantities
----------
:data:`UNITS` gives the project unit of every named quantity the flow passes between rooms:
flight-record channels, the aerodynamic state, extractions (US customary: ft, ft/s, lbf, slug;
angles and surfaces in deg, rates in rad/s, the c.g. in fractions of the mean aerodynamic chord).
Every time history states its channels' units in this vocabulary.

Unit strings
------------
Unit strings are pint expressions with a few flight-test spellings read first
(:func:`pint_spelling`): ``g`` (or ``G``, ``g0``) is standard gravity, not the gram; ``cbar`` is
a fraction and ``%cbar`` / ``%MAC`` a percentage of the mean aerodynamic chord; ``1`` and the
empty string are pure numbers, ``bits`` a bit-flag integer; ``psf`` is lbf/ft^2, ``kts`` knots.
There is one pint registry (:func:`registry`). :func:`conversion` tells an angle from a pure
number (pint alone treats the radian as dimensionless, so ``1/s`` would pass for a roll rate).

AIAA S-119 (DAVE-ML) unit strings (``ft_s2``, ``slugft2``, ``_rad``: symbols concatenated for a
product, an integer suffix for a power, the first ``_`` before the denominator; ``nd`` and
``frac`` pure numbers, ``pct`` percent) read with :func:`from_s119`.

Constants
---------
Exact by definition unless said otherwise: the international foot (1959) ``1 ft = 0.3048 m``, the
international pound ``1 lb = 0.45359237 kg``, standard gravity (3rd CGPM, 1901) ``g0 = 9.80665
m/s^2``, hence ``1 lbf = 0.45359237 g0 N`` and ``1 slug = 1 lbf s^2/ft``; the international
nautical mile (1929) ``1 nmi = 1852 m`` and the knot ``1 kt = 1 nmi/h``. The sea-level values are
those of the U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562), computed from its defining
constants: ``rho0 = P0 M0 / (R* T0)``, ``a0 = sqrt(gamma R* T0 / M0)``.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass

import numpy as np
import pint
from numpy.typing import ArrayLike

__all__ = [
    "DEG_PER_RAD",
    "FT_PER_IN",
    "FT_PER_M",
    "FT_PER_NMI",
    "FT_S_PER_KT",
    "GAMMA_AIR",
    "KG_PER_LB",
    "KG_PER_SLUG",
    "KT_PER_FT_S",
    "M0_KG_KMOL",
    "M_PER_FT",
    "M_PER_NMI",
    "N_PER_LBF",
    "PA_PER_PSF",
    "RAD_PER_DEG",
    "R_STAR_J_KMOL_K",
    "S119_SYMBOL",
    "SEA_LEVEL_DENSITY_KG_M3",
    "SEA_LEVEL_DENSITY_SLUG_FT3",
    "SEA_LEVEL_PRESSURE_PA",
    "SEA_LEVEL_PRESSURE_PSF",
    "SEA_LEVEL_SPEED_OF_SOUND_FT_S",
    "SEA_LEVEL_SPEED_OF_SOUND_M_S",
    "SEA_LEVEL_TEMPERATURE_K",
    "STANDARD_GRAVITY_FT_S2",
    "STANDARD_GRAVITY_M_S2",
    "S_PER_H",
    "S_PER_MIN",
    "UNITS",
    "Conversion",
    "UnitError",
    "conversion",
    "convert",
    "from_s119",
    "kind",
    "parse",
    "pint_spelling",
    "registry",
    "s119_conversion",
]

# -- constants -----------------------------------------------------------------------------------
#: Metres per international foot (exact).
M_PER_FT = 0.3048
#: Feet per metre.
FT_PER_M = 1.0 / M_PER_FT
#: Metres per international nautical mile (exact).
M_PER_NMI = 1852.0
#: Feet per nautical mile (6076.115...).
FT_PER_NMI = M_PER_NMI / M_PER_FT
#: Feet per inch (exact: 1 ft = 12 in).
FT_PER_IN = 1.0 / 12.0
#: Seconds per minute and per hour.
S_PER_MIN = 60.0
S_PER_H = 3600.0
#: ft/s per knot (1 kt = 1 nmi/h = 1852/3600 m/s).
FT_S_PER_KT = FT_PER_NMI / S_PER_H
#: Knots per ft/s.
KT_PER_FT_S = 1.0 / FT_S_PER_KT
#: Kilograms per international pound (exact).
KG_PER_LB = 0.45359237
#: Standard gravity g0, m/s^2 (exact), and in ft/s^2 (32.17404855...).
STANDARD_GRAVITY_M_S2 = 9.80665
STANDARD_GRAVITY_FT_S2 = STANDARD_GRAVITY_M_S2 / M_PER_FT
#: Newtons per pound-force (lbf = lb g0: 4.4482216152605).
N_PER_LBF = KG_PER_LB * STANDARD_GRAVITY_M_S2
#: Kilograms per slug (slug = lbf s^2 / ft).
KG_PER_SLUG = N_PER_LBF / M_PER_FT
#: Pascals per lbf/ft^2.
PA_PER_PSF = N_PER_LBF / M_PER_FT**2
#: Degrees per radian and radians per degree.
DEG_PER_RAD = 180.0 / math.pi
RAD_PER_DEG = math.pi / 180.0

#: U.S. Standard Atmosphere 1976 defining constants: universal gas constant R* (J/(kmol K)),
#: sea-level mean molecular weight M0 (kg/kmol), ratio of specific heats of air.
R_STAR_J_KMOL_K = 8314.32
M0_KG_KMOL = 28.9644
GAMMA_AIR = 1.4
#: Sea level of the 1976 standard: pressure (Pa), temperature (K).
SEA_LEVEL_PRESSURE_PA = 101_325.0
SEA_LEVEL_TEMPERATURE_K = 288.15
#: Sea-level density (kg/m^3; the standard prints 1.2250) and speed of sound (m/s; 340.294).
SEA_LEVEL_DENSITY_KG_M3 = (
    SEA_LEVEL_PRESSURE_PA * M0_KG_KMOL / (R_STAR_J_KMOL_K * SEA_LEVEL_TEMPERATURE_K)
)
SEA_LEVEL_SPEED_OF_SOUND_M_S = math.sqrt(
    GAMMA_AIR * R_STAR_J_KMOL_K * SEA_LEVEL_TEMPERATURE_K / M0_KG_KMOL
)
#: The same in US customary units: lbf/ft^2 (2116.2166...), slug/ft^3 (0.00237689...), ft/s.
SEA_LEVEL_PRESSURE_PSF = SEA_LEVEL_PRESSURE_PA / PA_PER_PSF
SEA_LEVEL_DENSITY_SLUG_FT3 = SEA_LEVEL_DENSITY_KG_M3 * M_PER_FT**3 / KG_PER_SLUG
SEA_LEVEL_SPEED_OF_SOUND_FT_S = SEA_LEVEL_SPEED_OF_SOUND_M_S / M_PER_FT

# -- quantities ----------------------------------------------------------------------------------
#: Project unit of every named quantity (one table for records, states and extractions).
UNITS: dict[str, str] = {
    "time": "s",
    # air data and flow angles (at the c.g.; *_vane at the sensors)
    "alpha": "deg",
    "beta": "deg",
    "alpha_vane": "deg",
    "beta_vane": "deg",
    "V": "ft/s",
    "mach": "1",
    "qbar": "lbf/ft^2",
    "altitude": "ft",
    # body rates and their derivatives
    "p": "rad/s",
    "q": "rad/s",
    "r": "rad/s",
    "pdot": "rad/s^2",
    "qdot": "rad/s^2",
    "rdot": "rad/s^2",
    # specific force at the accelerometer and at the c.g.
    "ax": "ft/s^2",
    "ay": "ft/s^2",
    "az": "ft/s^2",
    "ax_cg": "ft/s^2",
    "ay_cg": "ft/s^2",
    "az_cg": "ft/s^2",
    # attitude
    "phi": "deg",
    "theta": "deg",
    "psi": "deg",
    # surfaces and nozzle
    "dh": "deg",
    "da": "deg",
    "dr": "deg",
    "dlef": "deg",
    "dsb": "deg",
    "nozzle_pitch": "deg",
    "nozzle_yaw": "deg",
    # pilot and cockpit inputs
    "pitch_force": "lbf",
    "roll_force": "lbf",
    "pedal_force": "lbf",
    "pitch_stick": "in",
    "roll_stick": "in",
    "pedal_position": "in",
    "nozzle_pitch_command": "deg",
    "nozzle_yaw_command": "deg",
    "speed_brake_command": "deg",
    "tv_switch": "1",
    # propulsion
    "throttle": "1",
    "power": "%",
    "thrust": "lbf",
    "ram_drag": "lbf",
    "engine_momentum": "slug*ft^2/s",
    "FTx": "lbf",
    "FTy": "lbf",
    "FTz": "lbf",
    "LT": "ft*lbf",
    "MT": "ft*lbf",
    "NT": "ft*lbf",
    "thrust_fx": "lbf",
    "thrust_fy": "lbf",
    "thrust_fz": "lbf",
    "thrust_l": "ft*lbf",
    "thrust_m": "ft*lbf",
    "thrust_n": "ft*lbf",
    # mass properties
    "weight": "lbf",
    "xcg": "cbar",
    "ycg": "ft",
    "zcg": "ft",
    "Ixx": "slug*ft^2",
    "Iyy": "slug*ft^2",
    "Izz": "slug*ft^2",
    "Ixz": "slug*ft^2",
    # aerodynamic coefficients (body axes)
    "CX": "1",
    "CY": "1",
    "CZ": "1",
    "Cl": "1",
    "Cm": "1",
    "Cn": "1",
    # per-sample validity and flag bits
    "valid": "1",
    "flags": "bits",
}


# -- unit strings --------------------------------------------------------------------------------
class UnitError(ValueError):
    """A unit string is unknown, or of the wrong kind for its quantity (a length for an angle)."""


_SPELLINGS = {
    "": "dimensionless",
    "1": "dimensionless",
    "cbar": "dimensionless",
    "bits": "dimensionless",
    "%": "percent",
    "g": "standard_gravity",
    "G": "standard_gravity",
    "gee": "standard_gravity",
    "g0": "standard_gravity",
    "g_0": "standard_gravity",
    "kts": "knot",
}
_PERCENT_OF_CHORD = {"%cbar", "%mac", "percent_cbar"}


def pint_spelling(unit: str) -> str:
    """The pint expression of a project unit string (the flight-test spellings read first)."""
    text = str(unit).strip()
    if text in _SPELLINGS:
        return _SPELLINGS[text]
    if text.lower() in _PERCENT_OF_CHORD:
        return "percent"
    return text


@functools.lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The one pint registry (built on first use: that takes a fraction of a second)."""
    units = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    units.define("psf = lbf / foot ** 2")
    return units


@functools.lru_cache(maxsize=1024)
def parse(unit: str) -> pint.Quantity:
    """One ``unit`` as a pint quantity of :func:`registry`.

    Raises
    ------
    UnitError
        The string is not a unit.
    """
    try:
        quantity = registry().Quantity(1.0, pint_spelling(unit))
    except Exception as error:  # pint raises many types (even AssertionError) for bad strings
        raise UnitError(f"unknown unit {unit!r} ({type(error).__name__})") from None
    if not isinstance(quantity, pint.Quantity):
        raise UnitError(f"unknown unit {unit!r}")
    return quantity


_Signature = tuple[object, tuple[tuple[str, float], ...]]


def _signature(quantity: pint.Quantity) -> _Signature:
    """Dimensionality plus the power of the radian, so angles and pure numbers are told apart."""
    base = quantity.to_base_units()
    radians = tuple(
        sorted((name, float(power)) for name, power in base.unit_items() if name == "radian")
    )
    return quantity.dimensionality, radians


_KIND_EXAMPLES = {
    "ft": "a length",
    "ft/s": "a speed",
    "ft/s^2": "an acceleration",
    "lb": "a mass",
    "s": "a time",
    "lbf": "a force",
    "lbf/ft^2": "a pressure",
    "slug*ft^2": "an inertia",
    "slug*ft^2/s": "an angular momentum",
    "ft*lbf": "a moment (or energy)",
    "1/s": "a frequency",
    "K": "a temperature",
    "1": "a pure number",
}


def _kind_of(signature: _Signature) -> str:
    dimensionality, radians = signature
    if radians:
        power = radians[0][1]
        if power == 1 and dimensionality == parse("1").dimensionality:
            return "an angle"
        if power == 1 and dimensionality == parse("1/s").dimensionality:
            return "an angular rate"
        return f"radian^{power:g} times {dimensionality}"
    for example, name in _KIND_EXAMPLES.items():
        if parse(example).dimensionality == dimensionality:
            return name
    return str(dimensionality)


def kind(unit: str) -> str:
    """What a unit measures, in words: ``"a length"``, ``"an angular rate"``, ..."""
    return _kind_of(_signature(parse(unit)))


@dataclass(frozen=True)
class Conversion:
    """Linear map ``value_in_target = factor * value + offset``."""

    factor: float
    offset: float

    def __call__(self, values: ArrayLike) -> ArrayLike:
        if self.factor == 1.0 and self.offset == 0.0:
            return values
        return self.factor * np.asarray(values) + self.offset


@functools.lru_cache(maxsize=1024)
def conversion(
    unit: str, target: str, name: str | None = None, *, angles: bool = True
) -> Conversion:
    """The linear map from ``unit`` to ``target``.

    Parameters
    ----------
    unit, target
        Unit strings of the vocabulary.
    name
        What is converted, for the error message (default: the target unit).
    angles
        Tell angles from pure numbers (``deg`` does not convert to ``1``, nor ``1/s`` to
        ``rad/s``); False converts as pint does.

    Raises
    ------
    UnitError
        Unknown unit, or units of different kinds.
    """
    source, wanted = parse(unit), parse(target)
    if angles:
        given_kind, wanted_kind = _signature(source), _signature(wanted)
        compatible = given_kind == wanted_kind
    else:
        given_kind, wanted_kind = (source.dimensionality, ()), (wanted.dimensionality, ())
        compatible = given_kind == wanted_kind
    if not compatible:
        raise UnitError(
            f"unit {unit!r} is {_kind_of(given_kind)}, but {name or target} needs "
            f"{_kind_of(wanted_kind)} (e.g. {target})"
        )
    to = pint_spelling(target)
    one = source.to(to).magnitude
    zero = registry().Quantity(0.0, pint_spelling(unit)).to(to).magnitude
    return Conversion(float(one - zero), float(zero))


def convert(values: ArrayLike, unit: str, target: str) -> ArrayLike:
    """``values`` in ``unit`` converted to ``target`` (numpy in, numpy out)."""
    return conversion(str(unit), str(target))(values)


# -- AIAA S-119 unit strings ---------------------------------------------------------------------
#: S-119 unit symbols and their spelling here; the longest symbols are matched first.
_S119_SYMBOLS = {
    "slug": "slug",
    "lbf": "lbf",
    "lbm": "lb",
    "lb": "lbf",  # S-119 files write pounds of force as lb (e.g. thrust tables)
    "ft": "ft",
    "in": "inch",
    "nmi": "nmi",
    "mi": "mile",
    "kts": "kt",
    "kt": "kt",
    "deg": "deg",
    "rad": "rad",
    "sr": "sr",
    "dgR": "degR",
    "dgC": "degC",
    "dgF": "degF",
    "dgK": "K",
    "K": "K",
    "sec": "s",
    "min": "min",
    "hr": "hour",
    "h": "hour",
    "s": "s",
    "d": "day",
    "kg": "kg",
    "km": "km",
    "cm": "cm",
    "mm": "mm",
    "m": "m",
    "g": "gram",  # S-119's g is the gram (here g alone is standard gravity)
    "N": "N",
    "Pa": "Pa",
    "psf": "psf",
    "psi": "psi",
    "J": "J",
    "W": "W",
    "Hz": "Hz",
    "rpm": "rpm",
    "rev": "revolution",
    "nd": "1",
    "frac": "1",
    "pct": "%",
}
#: One S-119 unit symbol (longest first).
S119_SYMBOL = re.compile("|".join(sorted(map(re.escape, _S119_SYMBOLS), key=len, reverse=True)))


def _s119_side(text: str, whole: str) -> list[str]:
    factors = []
    position = 0
    while position < len(text):
        match = S119_SYMBOL.match(text, position)
        if match is None:
            raise UnitError(f"cannot read S-119 unit {whole!r} (at {text[position:]!r})")
        position = match.end()
        power = re.match(r"\d+", text[position:])
        unit = _S119_SYMBOLS[match.group()]
        if power:
            position += power.end()
            unit = f"{unit}^{power.group()}"
        if unit != "1":
            factors.append(unit)
    return factors


@functools.lru_cache(maxsize=512)
def from_s119(units: str) -> str:
    """The unit string here of an S-119 one: ``"ft_s2"`` -> ``"ft/s^2"``, ``"nd"`` -> ``"1"``.

    Raises
    ------
    UnitError
        The string does not read as S-119 units.
    """
    text = units.strip()
    numerator, _, denominator = text.partition("_")
    top = _s119_side(numerator, units)
    bottom = _s119_side(denominator.replace("_", ""), units)
    result = "*".join(top) or "1"
    if bottom:
        below = bottom[0] if len(bottom) == 1 else "(" + "*".join(bottom) + ")"
        result = f"{result}/{below}"
    return result


def s119_conversion(from_units: str, to_units: str) -> Conversion:
    """The linear map between two S-119 unit strings (converted as pint converts them)."""
    if from_units.strip() == to_units.strip():
        return Conversion(1.0, 0.0)
    return conversion(from_s119(from_units), from_s119(to_units), angles=False)
