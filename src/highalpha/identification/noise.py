"""Noise figures and sensor lags of a flight record, as the extraction uses them.

Noise figures are 1-sigma white noise per input quantity (project units): the record's, replaced
by figures given to the extraction. Declared first-order sensor lags are removed from the air data
with the local-polynomial value and slope of the rates' smoothing, and their noise scaled by the
window's gains (see :func:`lag_compensated`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from highalpha.flight.channels import QUANTITIES, conversion
from highalpha.flight.derivations import Sigma
from highalpha.flight.errors import FlightRecordError
from highalpha.flight.record import FlightRecord
from highalpha.identification.differentiation import (
    FLAG_DROPOUT,
    FLAG_GAP,
    Smoothing,
    differentiate,
)
from highalpha.identification.result import ExtractionError

__all__ = ["NOISE_INPUTS", "lag_compensated", "noise_figures"]

#: Quantities whose noise enters an extraction's uncertainty.
NOISE_INPUTS = ("ax", "ay", "az", "p", "q", "r", "qbar", "thrust", "alpha_vane", "beta_vane")


def noise_figures(
    record: FlightRecord, override: Mapping[str, float | str | ArrayLike] | None
) -> dict[str, Sigma]:
    """1-sigma per noise input (project units): record figures, replaced by ``override``.

    An override is a number (project units), an array (n,) or a string with its unit
    (``"0.01 g"``, ``"0.05 deg/s"``).
    """
    figures: dict[str, Sigma] = {
        name: record.noise[name] for name in NOISE_INPUTS if name in record.noise
    }
    for name, value in (override or {}).items():
        if name not in NOISE_INPUTS:
            raise ExtractionError(
                f"noise figure for {name!r}: use one of {', '.join(NOISE_INPUTS)}"
            )
        if isinstance(value, str):
            # "0.01 g": the number, then the unit read the flight-test way (g = gravity).
            number, _, unit = value.strip().partition(" ")
            try:
                magnitude = float(number)
                factor = conversion(unit.strip() or QUANTITIES[name].unit, name).factor
            except (ValueError, FlightRecordError) as error:
                raise ExtractionError(f"noise figure {name}={value!r}: {error}") from None
            value = abs(factor) * magnitude
        array = np.asarray(value, dtype=float)
        if np.any(~np.isfinite(array)) or np.any(array < 0):
            raise ExtractionError(f"noise figure for {name!r} must be finite and >= 0")
        figures[name] = array if array.ndim else float(array)
    return figures


#: Air-data quantities whose declared sensor lag is removed.
_LAGGED_AIR_DATA = ("alpha_vane", "beta_vane", "V", "qbar", "mach", "altitude")


def lag_compensated(
    record: FlightRecord, smoothing: Smoothing, interval: float
) -> tuple[
    dict[str, NDArray[np.float64]], dict[str, Sigma | None], NDArray[np.int64], dict[str, str]
]:
    """Air data with the declared first-order sensor lags removed, their noise, flags, notes.

    A sensor of time constant ``tau`` reads ``y`` with ``tau y' = x - y``, so ``x = y + tau y'``
    exactly; ``y`` and ``y'`` are the local-polynomial value and slope of the record (the rates'
    smoothing), whose noise gains are orthogonal: the 1-sigma becomes ``sigma sqrt(g0^2 +
    (tau g1)^2)``. Where no centred window exists (record ends) the recorded value is kept (those
    slices are invalid anyway); a drop-out in a lagged channel invalidates its window. Derived air
    data (e.g. qbar from V and altitude) are derived again from the compensated channels, their
    noise propagated again.
    """

    n = len(record)
    air = {name: record.get(name) for name in _LAGGED_AIR_DATA if record.has(name)}
    sigma: dict[str, Sigma | None] = {name: record.noise.get(name) for name in air}
    flags = np.zeros(n, dtype=np.int64)
    notes: dict[str, str] = {}
    changed: set[str] = set()
    for name in air:
        tau = float(record.lag.get(name, 0.0))
        if tau <= 0.0 or name not in record.recorded:
            continue
        fit = differentiate(air[name], record.time, smoothing, interval)
        compensated = fit.value[0] + tau * fit.derivative[0]
        air[name] = np.where(np.isfinite(compensated), compensated, air[name])
        flags |= fit.flags & (FLAG_DROPOUT | FLAG_GAP)
        factor = math.hypot(fit.value_gain, tau * fit.derivative_gain)
        if sigma[name] is not None:
            sigma[name] = sigma[name] * factor
        notes[name] = f"sensor lag {tau:g} s removed (y + tau y'); noise x {factor:.3g}"
        changed.add(name)
    for name in record.derived:
        rule = record.derivation(name)
        if name not in air or rule is None or not changed & set(rule.inputs):
            continue
        inputs = [air[i] if i in air else record.get(i) for i in rule.inputs]
        with np.errstate(invalid="ignore", divide="ignore"):
            air[name] = rule.function(*inputs)
            sigma[name] = rule.propagate_noise(
                inputs, [sigma.get(i, record.noise.get(i)) for i in rule.inputs]
            )
        notes[name] = "derived again from the lag-compensated " + ", ".join(
            i for i in rule.inputs if i in changed
        )
        changed.add(name)
    return air, sigma, flags, notes
