"""AIAA S-119 units-of-measure strings (``ft_s``, ``slugft2``, ``lbf_ft2``, ``nmi_h``...) to pint.

The encoding: unit symbols concatenated for a product, an integer suffix for a power, and the
first ``_`` separating numerator from denominator (``ft_s2`` = ft/s^2, ``_rad`` = 1/rad,
``s_rad`` = s/rad). ``nd`` (non-dimensional), ``frac`` and ``pct`` are dimensionless.

Only used when a check case states its signal in units other than the variable's own; every
NESC model's check data use the variable's units, so this is a guard for other files.
"""

from __future__ import annotations

import functools
import re

import pint

from highalpha.daveml.errors import DaveMLError

__all__ = ["conversion", "to_pint"]

#: S-119 unit symbols and their pint spelling; longest symbols are matched first.
_SYMBOLS = {
    "slug": "slug",
    "lbf": "lbf",
    "lbm": "lb",
    "lb": "lbf",  # S-119 files write pounds of force as lb (e.g. thrust tables)
    "ft": "ft",
    "in": "inch",
    "nmi": "nautical_mile",
    "mi": "mile",
    "kts": "knot",
    "kt": "knot",
    "deg": "degree",
    "rad": "radian",
    "sr": "steradian",
    "dgR": "degR",
    "dgC": "degC",
    "dgF": "degF",
    "dgK": "kelvin",
    "K": "kelvin",
    "sec": "second",
    "min": "minute",
    "hr": "hour",
    "h": "hour",
    "s": "second",
    "d": "day",
    "kg": "kilogram",
    "km": "kilometer",
    "cm": "centimeter",
    "mm": "millimeter",
    "m": "meter",
    "g": "gram",
    "N": "newton",
    "Pa": "pascal",
    "psf": "lbf/ft**2",
    "psi": "lbf/inch**2",
    "J": "joule",
    "W": "watt",
    "Hz": "hertz",
    "rpm": "revolution/minute",
    "rev": "revolution",
    "nd": "dimensionless",
    "frac": "dimensionless",
    "pct": "percent",
}
_PATTERN = re.compile("|".join(sorted(map(re.escape, _SYMBOLS), key=len, reverse=True)))


def _side(text: str, whole: str) -> str:
    factors = []
    position = 0
    while position < len(text):
        match = _PATTERN.match(text, position)
        if match is None:
            raise DaveMLError(f"cannot read unit {whole!r} (at {text[position:]!r})")
        position = match.end()
        power = re.match(r"\d+", text[position:])
        unit = _SYMBOLS[match.group()]
        if power:
            position += power.end()
            factors.append(f"({unit})**{power.group()}")
        else:
            factors.append(f"({unit})")
    return "*".join(factors) or "dimensionless"


def to_pint(units: str) -> str:
    """pint expression for an S-119 units string (``"ft_s2"`` -> ``"(ft)/((second)**2)"``)."""
    text = units.strip()
    if not text:
        return "dimensionless"
    numerator, _, denominator = text.partition("_")
    expression = _side(numerator, units)
    if denominator:
        expression = f"({expression})/({_side(denominator.replace('_', ''), units)})"
    return expression


@functools.lru_cache(maxsize=256)
def conversion(from_units: str, to_units: str) -> tuple[float, float]:
    """``(scale, offset)`` such that ``value_to = scale * value_from + offset``.

    Raises
    ------
    DaveMLError
        If either string cannot be read or the units are not compatible.
    """
    if from_units.strip() == to_units.strip():
        return 1.0, 0.0

    registry = _registry()
    try:
        source = registry.Quantity(1.0, to_pint(from_units))
        zero = registry.Quantity(0.0, to_pint(from_units))
        one = source.to(to_pint(to_units)).magnitude
        offset = zero.to(to_pint(to_units)).magnitude
    except (pint.errors.PintError, pint.errors.DimensionalityError) as error:
        raise DaveMLError(f"cannot convert {from_units!r} to {to_units!r} ({error})") from None
    return float(one - offset), float(offset)


@functools.lru_cache(maxsize=1)
def _registry():  # -> pint.UnitRegistry

    return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
