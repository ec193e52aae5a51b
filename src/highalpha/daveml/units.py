"""AIAA S-119 units-of-measure strings in DAVE-ML (``ft_s``, ``slugft2``, ``lbf_ft2``, ``nmi_h``).

The strings are read by :func:`highalpha.units.from_s119` (the encoding: unit symbols concatenated
for a product, an integer suffix for a power, the first ``_`` separating numerator from
denominator; ``nd``, ``frac`` and ``pct`` dimensionless) and converted with the project's one unit
registry. Errors are :class:`~highalpha.daveml.errors.DaveMLError`.

Only used when a check case states its signal in units other than the variable's own; every
NESC model's check data use the variable's units, so this is a guard for other files.
"""

from __future__ import annotations

import functools

from highalpha import units
from highalpha.daveml.errors import DaveMLError

__all__ = ["conversion"]

#: One S-119 unit symbol (the DAVE-ML importer reads unit strings with it).
_PATTERN = units.S119_SYMBOL


@functools.lru_cache(maxsize=256)
def conversion(from_units: str, to_units: str) -> tuple[float, float]:
    """``(scale, offset)`` such that ``value_to = scale * value_from + offset``.

    Raises
    ------
    DaveMLError
        If either string cannot be read or the units are not compatible.
    """
    try:
        linear = units.s119_conversion(from_units, to_units)
    except units.UnitError as error:
        raise DaveMLError(f"cannot convert {from_units!r} to {to_units!r} ({error})") from None
    return linear.factor, linear.offset
