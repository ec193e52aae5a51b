"""US Standard Atmosphere 1976, 0..86 km geometric altitude (and down to -5 km).

The lower atmosphere of the 1976 standard (NOAA/NASA/USAF, "U.S. Standard Atmosphere, 1976",
section 1.2) is defined by a molecular-scale temperature ``T_M`` that is piecewise linear in
geopotential altitude ``H`` (seven layers, Table 4 of the standard), hydrostatic equilibrium and
the perfect-gas law with a constant sea-level molecular weight ``M0``.  Within a layer with
gradient ``L_b`` the pressure has the closed forms (the standard's equations 33a and 33b)::

    L_b != 0:  P = P_b * [T_Mb / (T_Mb + L_b (H - H_b))] ** (g0' M0 / (R* L_b))
    L_b == 0:  P = P_b * exp(-g0' M0 (H - H_b) / (R* T_Mb))

so no numerical integration is needed.  Geometric altitude ``Z`` maps to geopotential altitude by
``H = r0 Z / (r0 + Z)`` with the standard's effective Earth radius ``r0 = 6,356,766 m``.

Derived quantities:

- density ``rho = P M0 / (R* T_M)`` (eq. 42),
- speed of sound ``a = sqrt(gamma R* T_M / M0)`` (eq. 50, it uses T_M, not T),
- kinetic temperature ``T = T_M M / M0`` (eq. 21); ``M / M0`` is 1 below 80 km and follows the
  standard's Table 8 (0.5 km steps, interpolated linearly in Z) between 80 and 86 km,
- dynamic viscosity by Sutherland's law ``mu = beta T^1.5 / (T + S)`` (eq. 51), with the kinetic
  temperature.

The constants are the 1976 values (R* = 8.31432 J/(mol K), not the later CODATA value) so that the
printed tables are reproduced to their last digit.

Two ways in:

- :func:`us1976` -- vectorised numpy API returning an :class:`AtmosphereState` of arrays, in SI or
  US customary units; raises :class:`AltitudeOutOfRange` outside -5..86 km geometric.
- :func:`us1976_si_kernel` / :func:`us1976_us_kernel` -- ``@njit`` scalar kernels for use inside
  other compiled code (one simulation step). They return NaNs outside the range instead of raising,
  because an exception inside a ``prange`` batch would abort all vehicles for one bad one; the
  caller checks ``density != density`` when it needs to.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from highalpha.units import M_PER_FT, N_PER_LBF, STANDARD_GRAVITY_M_S2

__all__ = [
    "ALTITUDE_MAX_M",
    "ALTITUDE_MIN_M",
    "AltitudeOutOfRange",
    "AtmosphereState",
    "UnknownUnitSystem",
    "geometric_from_geopotential_m",
    "geopotential_from_geometric_m",
    "us1976",
    "us1976_si_kernel",
    "us1976_us_kernel",
]

# --- Constants of the 1976 standard (Table 2 and section 1.2) ---------------------------------
G0_M_S2 = STANDARD_GRAVITY_M_S2  # g0, also g0' in m'/s^2 (geopotential metre convention)
R_STAR_J_KMOL_K = 8314.32  # universal gas constant R*, J/(kmol K) (1976 value)
M0_KG_KMOL = 28.9644  # sea-level mean molecular weight
GAMMA_AIR = 1.4  # ratio of specific heats
EARTH_RADIUS_R0_M = 6_356_766.0  # effective Earth radius for the H <-> Z conversion
SUTHERLAND_BETA = 1.458e-6  # kg/(s m K^0.5)
SUTHERLAND_S_K = 110.4  # Sutherland's constant, K
SEA_LEVEL_PRESSURE_PA = 101_325.0
SEA_LEVEL_TEMPERATURE_K = 288.15

ALTITUDE_MIN_M = -5_000.0  # geometric; the standard's tables start here
ALTITUDE_MAX_M = 86_000.0  # geometric; above it the composition is no longer well mixed

# Layer bases in geopotential metres and gradients in K per geopotential metre (Table 4).
LAYER_BASE_H_M = np.array([0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0])
LAYER_GRADIENT_K_M = np.array([-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3])

# Hydrostatic constant g0' M0 / R*, in K per geopotential metre.
_GMR_K_M = G0_M_S2 * M0_KG_KMOL / R_STAR_J_KMOL_K

# Table 8 of the standard: M/M0 from Z = 80 km to 86 km in 0.5 km steps (geometric).
MOLECULAR_WEIGHT_RATIO_Z_M = np.arange(80_000.0, 86_000.0 + 1.0, 500.0)
MOLECULAR_WEIGHT_RATIO = np.array(
    [
        1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
        0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579,
    ]
)  # fmt: skip


def _layer_base_values() -> tuple[np.ndarray, np.ndarray]:
    """Temperature and pressure at each layer base, chained from sea level by the exact formulas.

    Returns
    -------
    temperature_k, pressure_pa : numpy.ndarray
        Molecular-scale temperature (K) and pressure (Pa) at ``LAYER_BASE_H_M``.  The standard's
        printed Table 4 pressures (22632.06, 5474.889, ... Pa) are this computation rounded.
    """
    n_layers = LAYER_BASE_H_M.size
    temperature = np.empty(n_layers)
    pressure = np.empty(n_layers)
    temperature[0] = SEA_LEVEL_TEMPERATURE_K
    pressure[0] = SEA_LEVEL_PRESSURE_PA
    for i in range(1, n_layers):
        dh = LAYER_BASE_H_M[i] - LAYER_BASE_H_M[i - 1]
        gradient = LAYER_GRADIENT_K_M[i - 1]
        temperature[i] = temperature[i - 1] + gradient * dh
        if gradient == 0.0:
            pressure[i] = pressure[i - 1] * np.exp(-_GMR_K_M * dh / temperature[i - 1])
        else:
            pressure[i] = pressure[i - 1] * (temperature[i - 1] / temperature[i]) ** (
                _GMR_K_M / gradient
            )
    return temperature, pressure


LAYER_BASE_TEMPERATURE_K, LAYER_BASE_PRESSURE_PA = _layer_base_values()

# --- US customary conversions (exact definitions: 1 ft = 0.3048 m, 1 lbf = 4.4482216152605 N) ---
FT_TO_M = M_PER_FT
LBF_TO_N = N_PER_LBF
SLUG_TO_KG = LBF_TO_N / FT_TO_M  # 1 slug = 1 lbf s^2 / ft
PA_TO_LBF_FT2 = FT_TO_M**2 / LBF_TO_N
KG_M3_TO_SLUG_FT3 = FT_TO_M**3 / SLUG_TO_KG
K_TO_DEGR = 1.8
PA_S_TO_SLUG_FT_S = FT_TO_M / SLUG_TO_KG  # kg/(m s) -> slug/(ft s), which is also lbf s/ft^2


class AltitudeOutOfRange(ValueError):
    """Altitude outside the -5 km .. 86 km geometric range of the lower 1976 atmosphere."""


class UnknownUnitSystem(ValueError):
    """``units`` is neither "SI" nor "US"."""


class AtmosphereState(NamedTuple):
    """Ambient air properties; every field has the shape of the altitude input.

    Units depend on the system requested from :func:`us1976`:

    ============  ===============  ==================
    field         SI               US
    ============  ===============  ==================
    temperature   K                degR
    pressure      Pa               lbf/ft^2
    density       kg/m^3           slug/ft^3
    speed_of_sound m/s             ft/s
    viscosity     kg/(m s) = Pa s  slug/(ft s)
    ============  ===============  ==================

    ``temperature`` is the kinetic temperature; it differs from the molecular-scale temperature
    by at most 4.2e-4 relative, only above 80 km.
    """

    temperature: np.ndarray
    pressure: np.ndarray
    density: np.ndarray
    speed_of_sound: np.ndarray
    viscosity: np.ndarray


@numba.njit(cache=True, error_model="numpy")
def geopotential_from_geometric_m(z_m: float) -> float:
    """Geopotential altitude (m') from geometric altitude (m), ``H = r0 Z / (r0 + Z)``."""
    return EARTH_RADIUS_R0_M * z_m / (EARTH_RADIUS_R0_M + z_m)


@numba.njit(cache=True, error_model="numpy")
def geometric_from_geopotential_m(h_m: float) -> float:
    """Geometric altitude (m) from geopotential altitude (m'), ``Z = r0 H / (r0 - H)``."""
    return EARTH_RADIUS_R0_M * h_m / (EARTH_RADIUS_R0_M - h_m)


@numba.njit(cache=True, error_model="numpy")
def _molecular_weight_ratio(z_m: float) -> float:
    """M/M0 of Table 8, linear in geometric altitude between its 0.5 km rows; 1 below 80 km."""
    if z_m <= MOLECULAR_WEIGHT_RATIO_Z_M[0]:
        return 1.0
    step = MOLECULAR_WEIGHT_RATIO_Z_M[1] - MOLECULAR_WEIGHT_RATIO_Z_M[0]
    position = (z_m - MOLECULAR_WEIGHT_RATIO_Z_M[0]) / step
    i = min(int(position), MOLECULAR_WEIGHT_RATIO.size - 2)
    fraction = position - i
    return MOLECULAR_WEIGHT_RATIO[i] * (1.0 - fraction) + MOLECULAR_WEIGHT_RATIO[i + 1] * fraction


@numba.njit(cache=True, inline="always", error_model="numpy")
def us1976_si_kernel(z_m: float) -> tuple[float, float, float, float, float]:
    """US 1976 atmosphere at one geometric altitude, SI units (compiled scalar kernel).

    Parameters
    ----------
    z_m : float
        Geometric altitude above mean sea level, m, within -5,000 .. 86,000.

    Returns
    -------
    temperature_k, pressure_pa, density_kg_m3, speed_of_sound_m_s, viscosity_pa_s : float
        Kinetic temperature, pressure, density, speed of sound, dynamic viscosity.  All NaN when
        ``z_m`` is out of range (or NaN).

    Notes
    -----
    Inlined into its callers (``inline="always"``), so that one that discards the viscosity, as
    the simulation step does at every RK stage, does not compute it (a power function a call).
    """
    if not (ALTITUDE_MIN_M <= z_m <= ALTITUDE_MAX_M):
        nan = np.nan
        return nan, nan, nan, nan, nan
    h = EARTH_RADIUS_R0_M * z_m / (EARTH_RADIUS_R0_M + z_m)
    # Seven layers: a short linear scan from the top is cheaper than a bisection.
    layer = LAYER_BASE_H_M.size - 1
    while layer > 0 and h < LAYER_BASE_H_M[layer]:
        layer -= 1
    dh = h - LAYER_BASE_H_M[layer]
    gradient = LAYER_GRADIENT_K_M[layer]
    base_temperature = LAYER_BASE_TEMPERATURE_K[layer]
    molecular_temperature = base_temperature + gradient * dh
    if gradient == 0.0:
        pressure = LAYER_BASE_PRESSURE_PA[layer] * np.exp(-_GMR_K_M * dh / base_temperature)
    else:
        pressure = LAYER_BASE_PRESSURE_PA[layer] * (base_temperature / molecular_temperature) ** (
            _GMR_K_M / gradient
        )
    density = pressure * M0_KG_KMOL / (R_STAR_J_KMOL_K * molecular_temperature)
    speed_of_sound = np.sqrt(GAMMA_AIR * R_STAR_J_KMOL_K * molecular_temperature / M0_KG_KMOL)
    temperature = molecular_temperature
    if z_m > MOLECULAR_WEIGHT_RATIO_Z_M[0]:
        temperature = molecular_temperature * _molecular_weight_ratio(z_m)
    viscosity = SUTHERLAND_BETA * temperature**1.5 / (temperature + SUTHERLAND_S_K)
    return temperature, pressure, density, speed_of_sound, viscosity


@numba.njit(cache=True, inline="always", error_model="numpy")
def us1976_us_kernel(altitude_ft: float) -> tuple[float, float, float, float, float]:
    """US 1976 atmosphere at one geometric altitude, US customary units (compiled scalar kernel).

    Parameters
    ----------
    altitude_ft : float
        Geometric altitude above mean sea level, ft, within -16,404 .. 282,152.

    Returns
    -------
    temperature_degr, pressure_lbf_ft2, density_slug_ft3, speed_of_sound_ft_s,
    viscosity_slug_ft_s : float
        As :func:`us1976_si_kernel`, converted.  All NaN out of range.
    """
    t, p, rho, a, mu = us1976_si_kernel(altitude_ft * FT_TO_M)
    return (
        t * K_TO_DEGR,
        p * PA_TO_LBF_FT2,
        rho * KG_M3_TO_SLUG_FT3,
        a / FT_TO_M,
        mu * PA_S_TO_SLUG_FT_S,
    )


@numba.njit(cache=True, error_model="numpy")
def _us1976_si_array(z_m: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out[5, n]`` with the SI kernel evaluated at each of the ``n`` altitudes."""
    for i in range(z_m.size):
        t, p, rho, a, mu = us1976_si_kernel(z_m[i])
        out[0, i] = t
        out[1, i] = p
        out[2, i] = rho
        out[3, i] = a
        out[4, i] = mu


def us1976(altitude: float | np.ndarray, units: str = "SI") -> AtmosphereState:
    """US Standard Atmosphere 1976 at geometric altitude(s), vectorised.

    Parameters
    ----------
    altitude : float or array_like
        Geometric altitude above mean sea level: m when ``units="SI"``, ft when ``units="US"``.
        Range -5 km .. 86 km (-16,404 ft .. 282,152 ft).
    units : {"SI", "US"}
        Unit system of both the input altitude and the outputs (see :class:`AtmosphereState`).

    Returns
    -------
    AtmosphereState
        Arrays of the input's shape (0-d arrays for a scalar input).

    Raises
    ------
    UnknownUnitSystem
        If ``units`` is not "SI" or "US".
    AltitudeOutOfRange
        If any altitude is outside the range or not finite.
    """
    if units not in ("SI", "US"):
        raise UnknownUnitSystem(f"units must be 'SI' or 'US', got {units!r}")
    altitude_array = np.asarray(altitude, dtype=np.float64)
    z_m = altitude_array * FT_TO_M if units == "US" else altitude_array
    flat = np.ascontiguousarray(z_m).ravel()
    # Small tolerance so that 282,152 ft (= 86,000.0 m to 0.01 ft) is accepted as the top.
    tolerance = 1e-9 * ALTITUDE_MAX_M
    bad = ~((flat >= ALTITUDE_MIN_M - tolerance) & (flat <= ALTITUDE_MAX_M + tolerance))
    if np.any(bad):
        first = altitude_array.ravel()[np.flatnonzero(bad)[0]]
        unit_name = "ft" if units == "US" else "m"
        raise AltitudeOutOfRange(
            f"altitude {first!r} {unit_name} is outside the US 1976 lower atmosphere "
            f"(-5 km .. 86 km geometric)"
        )
    flat = np.clip(flat, ALTITUDE_MIN_M, ALTITUDE_MAX_M)
    values = np.empty((5, flat.size))
    _us1976_si_array(flat, values)
    if units == "US":
        values[0] *= K_TO_DEGR
        values[1] *= PA_TO_LBF_FT2
        values[2] *= KG_M3_TO_SLUG_FT3
        values[3] /= FT_TO_M
        values[4] *= PA_S_TO_SLUG_FT_S
    shape = altitude_array.shape
    return AtmosphereState(*(row.reshape(shape) for row in values))
