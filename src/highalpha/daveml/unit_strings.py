"""Project unit strings in the AIAA S-119 encoding (``rad/s`` -> ``rad_s``), for the export."""

from __future__ import annotations

import re

__all__ = ["unit_to_s119"]

#: Unit strings with no S-119 symbol of their own.
_SPECIAL_UNITS = {"": "nd", "1": "nd", "-": "nd", "nd": "nd", "cbar": "frac"}
_UNIT_FACTOR = re.compile(r"^([A-Za-z]+)(?:(?:\^|\*\*)(\d+))?$")


def unit_to_s119(unit: str) -> str:
    """The S-119 units string of a project unit string (``"rad/s"`` -> ``"rad_s"``).

    Products are concatenated, powers are suffixed and the denominator follows the first ``_``
    (``"lbf/ft^2"`` -> ``"lbf_ft2"``, ``"1/rad"`` -> ``"_rad"``). Strings this cannot read are
    returned with spaces replaced, so the unit is at least recorded.
    """
    text = unit.strip()
    if text in _SPECIAL_UNITS:
        return _SPECIAL_UNITS[text]
    numerator, slash, denominator = text.partition("/")
    if "/" in denominator:
        return text.replace(" ", "")

    def side(part: str) -> str | None:
        factors = [f for f in re.split(r"[*\s]+", part.strip()) if f]
        if factors == ["1"]:
            return ""
        encoded = []
        for factor in factors:
            match = _UNIT_FACTOR.match(factor)
            if match is None:
                return None
            encoded.append(match.group(1) + (match.group(2) or ""))
        return "".join(encoded)

    top = side(numerator)
    bottom = side(denominator) if slash else ""
    if top is None or bottom is None or (slash and not bottom):
        return text.replace(" ", "")
    return f"{top}_{bottom}" if bottom else top
