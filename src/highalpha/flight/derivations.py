"""Air data a flight record derives from what it records (standard-day US 1976 atmosphere).

Applied until nothing more can be derived, at the recorded geometric altitude::

    V    = mach a(h)                 mach = V / a(h)
    V    = sqrt(2 qbar / rho(h))     qbar = rho(h) V^2 / 2

Noise figures propagate to a derived channel to first order (:meth:`Derivation.propagate_noise`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from highalpha.dynamics.atmosphere import ALTITUDE_MAX_M, ALTITUDE_MIN_M, us1976
from highalpha.units import M_PER_FT

__all__ = ["DERIVATIONS", "Derivation", "Sigma", "derivation_for"]

#: A 1-sigma noise figure: one value for every sample, or one per sample (n,).
Sigma = float | NDArray[np.float64]


def _atmosphere(altitude_ft: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Density (slug/ft^3) and speed of sound (ft/s); NaN where the altitude is NaN or outside."""
    altitude_ft = np.asarray(altitude_ft, dtype=float)
    density = np.full(altitude_ft.shape, np.nan)
    sound = np.full(altitude_ft.shape, np.nan)
    z = altitude_ft * M_PER_FT
    inside = np.isfinite(z) & (z >= ALTITUDE_MIN_M) & (z <= ALTITUDE_MAX_M)
    if inside.any():
        state = us1976(altitude_ft[inside], units="US")
        density[inside] = state.density
        sound[inside] = state.speed_of_sound
    return density, sound


def _v_from_mach(mach: NDArray, altitude: NDArray) -> NDArray:
    return mach * _atmosphere(altitude)[1]


def _v_from_qbar(qbar: NDArray, altitude: NDArray) -> NDArray:
    with np.errstate(invalid="ignore"):
        return np.sqrt(2.0 * qbar / _atmosphere(altitude)[0])


def _mach_from_v(speed: NDArray, altitude: NDArray) -> NDArray:
    return speed / _atmosphere(altitude)[1]


def _qbar_from_v(speed: NDArray, altitude: NDArray) -> NDArray:
    return 0.5 * _atmosphere(altitude)[0] * speed**2


@dataclass(frozen=True)
class Derivation:
    """How a missing quantity is computed from others (arrays in project units)."""

    target: str
    inputs: tuple[str, ...]
    how: str
    function: Callable[..., NDArray[np.float64]]

    def propagate_noise(
        self, values: Sequence[NDArray[np.float64]], sigmas: Sequence[Sigma | None]
    ) -> NDArray[np.float64] | None:
        """First-order 1-sigma of the derived channel from its inputs' (independent) noise.

        The slopes are central differences; an input with no figure (None) adds nothing, and
        None comes back when no input has one.
        """
        if all(s is None for s in sigmas):
            return None
        variance = np.zeros_like(values[0])
        for k, sigma in enumerate(sigmas):
            if sigma is None:
                continue
            step = 1e-6 * np.maximum(np.abs(values[k]), 1.0)
            up = list(values)
            down = list(values)
            up[k] = values[k] + step
            down[k] = values[k] - step
            slope = (self.function(*up) - self.function(*down)) / (2.0 * step)
            variance = variance + (slope * sigma) ** 2
        return np.sqrt(variance)


#: Derivation rules, tried in order for each missing quantity.
DERIVATIONS = (
    Derivation(
        "V", ("mach", "altitude"), "V = mach * a(altitude), US 1976 standard day", _v_from_mach
    ),
    Derivation(
        "V",
        ("qbar", "altitude"),
        "V = sqrt(2 qbar / rho(altitude)), US 1976 standard day",
        _v_from_qbar,
    ),
    Derivation(
        "mach", ("V", "altitude"), "mach = V / a(altitude), US 1976 standard day", _mach_from_v
    ),
    Derivation(
        "qbar",
        ("V", "altitude"),
        "qbar = rho(altitude) V^2 / 2, US 1976 standard day",
        _qbar_from_v,
    ),
)


def derivation_for(target: str, how: str) -> Derivation | None:
    """The rule that derives ``target`` and says ``how`` (as a record's ``derived`` notes it)."""
    return next((r for r in DERIVATIONS if r.target == target and r.how == how), None)
