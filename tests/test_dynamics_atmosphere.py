"""US Standard Atmosphere 1976: against the standard's printed tables and the NESC check cases."""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np
import pytest

from highalpha.dynamics.atmosphere import (
    LAYER_BASE_H_M,
    AltitudeOutOfRange,
    UnknownUnitSystem,
    geometric_from_geopotential_m,
    geopotential_from_geometric_m,
    us1976,
    us1976_si_kernel,
    us1976_us_kernel,
)


def _half_unit_of_last_digit(printed: str) -> float:
    """Rounding tolerance of a printed number such as '2.2700E+4' or '216.774'."""
    mantissa, _, exponent = printed.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 0.5 * 10.0 ** (-decimals) * 10.0 ** (int(exponent) if exponent else 0)


# Table 4 of the standard: layer bases at geopotential altitude H (m'), T_M (K), P (Pa).
TABLE_4_LAYER_BASES = [
    (0.0, "288.150", "101325.0"),
    (11_000.0, "216.650", "22632.06"),
    (20_000.0, "216.650", "5474.889"),
    (32_000.0, "228.650", "868.0187"),
    (47_000.0, "270.650", "110.9063"),
    (51_000.0, "270.650", "66.93887"),
    (71_000.0, "214.650", "3.956420"),
    (84_852.0, "186.946", "0.3733836"),
]


@pytest.mark.parametrize(("h_m", "temperature", "pressure"), TABLE_4_LAYER_BASES)
def test_layer_bases_match_table_4(h_m: float, temperature: str, pressure: str) -> None:
    z_m = geometric_from_geopotential_m(h_m)
    state = us1976(z_m)
    molecular_temperature = float(state.temperature)
    if h_m > 80_000.0:
        # Table 4 lists the molecular-scale temperature; kinetic T = T_M * M/M0 above 80 km.
        molecular_temperature /= 0.999579
    assert abs(molecular_temperature - float(temperature)) <= _half_unit_of_last_digit(temperature)
    assert abs(float(state.pressure) - float(pressure)) <= _half_unit_of_last_digit(pressure)


# Table I of the standard (geometric altitude, SI), values as printed.
# Columns: Z (m), T (K), P (Pa), rho (kg/m^3), a (m/s) or None, mu (Pa s) or None.
TABLE_I_ROWS = [
    (0.0, "288.150", "1.01325E+5", "1.2250E+0", "340.29", "1.7894E-5"),
    (11_000.0, "216.774", "2.2700E+4", "3.6480E-1", None, None),
    (20_000.0, "216.650", "5.5293E+3", "8.8910E-2", "295.07", None),
    (32_000.0, "228.490", "8.8906E+2", "1.3555E-2", None, None),
    (51_000.0, "270.650", "7.0458E+1", "9.0690E-4", None, None),
    (86_000.0, "186.87", "3.7338E-1", "6.958E-6", None, None),
]


@pytest.mark.parametrize(("z_m", "temperature", "pressure", "density", "sound", "mu"), TABLE_I_ROWS)
def test_geometric_rows_match_table_i(
    z_m: float,
    temperature: str,
    pressure: str,
    density: str,
    sound: str | None,
    mu: str | None,
) -> None:
    state = us1976(z_m)
    checks = [
        (state.temperature, temperature),
        (state.pressure, pressure),
        (state.density, density),
    ]
    if sound is not None:
        checks.append((state.speed_of_sound, sound))
    if mu is not None:
        checks.append((state.viscosity, mu))
    for value, printed in checks:
        assert abs(float(value) - float(printed)) <= _half_unit_of_last_digit(printed), printed


def test_us_customary_sea_level_values() -> None:
    # US customary sea-level constants of the 1976 standard (Table 1 / Table I in ft units).
    state = us1976(0.0, units="US")
    assert float(state.temperature) == pytest.approx(518.67, abs=0.005)
    assert float(state.pressure) == pytest.approx(2116.22, abs=0.005)
    assert float(state.density) == pytest.approx(2.3769e-3, abs=0.00005e-3)
    assert float(state.speed_of_sound) == pytest.approx(1116.45, abs=0.005)
    # Viscosity: the printed SI sea-level value 1.7894E-5 Pa s, converted (1 slug/(ft s) =
    # 47.880259 Pa s), to its printed precision.
    assert float(state.viscosity) == pytest.approx(1.7894e-5 / 47.880259, abs=0.00005e-5 / 47.88)


def test_us_and_si_are_the_same_atmosphere() -> None:
    altitudes_ft = np.linspace(-16_000.0, 282_000.0, 301)
    us = us1976(altitudes_ft, units="US")
    si = us1976(altitudes_ft * 0.3048, units="SI")
    np.testing.assert_allclose(us.temperature, si.temperature * 1.8, rtol=1e-14)
    np.testing.assert_allclose(us.pressure, si.pressure / 47.88025898033584, rtol=1e-13)
    np.testing.assert_allclose(us.density, si.density / 515.3788183931961, rtol=1e-13)
    np.testing.assert_allclose(us.speed_of_sound, si.speed_of_sound / 0.3048, rtol=1e-14)
    np.testing.assert_allclose(us.viscosity, si.viscosity / 47.88025898033584, rtol=1e-13)


def test_continuous_across_layer_boundaries() -> None:
    for h_m in LAYER_BASE_H_M[1:]:
        z_m = geometric_from_geopotential_m(h_m)
        below = us1976(z_m - 1e-6)
        above = us1976(z_m + 1e-6)
        for a, b in zip(below, above, strict=True):
            assert float(a) == pytest.approx(float(b), rel=1e-9)


def test_hydrostatic_equilibrium() -> None:
    # dP/dZ = -rho g(Z), g = g0 (r0 / (r0 + Z))^2: the defining equation, checked numerically.
    z = np.linspace(-4_000.0, 85_000.0, 179)
    step = 0.5
    slope = (us1976(z + step).pressure - us1976(z - step).pressure) / (2.0 * step)
    gravity = 9.80665 * (6_356_766.0 / (6_356_766.0 + z)) ** 2
    np.testing.assert_allclose(slope, -us1976(z).density * gravity, rtol=2e-7)


def test_geopotential_round_trip() -> None:
    z = np.linspace(-5_000.0, 86_000.0, 50)
    back = [geometric_from_geopotential_m(geopotential_from_geometric_m(x)) for x in z]
    np.testing.assert_allclose(back, z, rtol=0.0, atol=1e-8)


def test_shapes_and_scalars() -> None:
    scalar = us1976(1000.0)
    assert scalar.density.shape == ()
    grid = us1976(np.zeros((3, 4)))
    assert grid.pressure.shape == (3, 4)
    assert np.all(grid.pressure == 101_325.0)


def test_out_of_range_and_bad_units_raise() -> None:
    with pytest.raises(AltitudeOutOfRange, match="86 km"):
        us1976([0.0, 90_000.0])
    with pytest.raises(AltitudeOutOfRange):
        us1976(-17_000.0, units="US")
    with pytest.raises(AltitudeOutOfRange):
        us1976(np.nan)
    with pytest.raises(UnknownUnitSystem):
        us1976(0.0, units="imperial")
    assert issubclass(AltitudeOutOfRange, ValueError)
    # The compiled kernel returns NaN rather than raising (safe inside prange batches).
    assert all(np.isnan(v) for v in us1976_si_kernel(90_000.0))


@numba.njit(cache=True)
def _density_sum_in_compiled_code(altitudes_ft: np.ndarray) -> float:
    total = 0.0
    for h in altitudes_ft:
        total += us1976_us_kernel(h)[2]
    return total


def test_kernels_usable_from_compiled_code() -> None:
    altitudes_ft = np.linspace(0.0, 50_000.0, 11)
    expected = us1976(altitudes_ft, units="US").density.sum()
    assert _density_sum_in_compiled_code(altitudes_ft) == pytest.approx(expected, rel=1e-14)


# --- NESC check cases (NASA/TM-2015-218675): every tool records the ambient air per row. ------
# sim_04, sim_05 and sim_06 evaluate the 1976 equations (they agree with each other to ~2e-5);
# sim_01, sim_02 and sim_03 interpolate tables (1e-3-level differences) and are not used here.
NESC_REFERENCE_SIMS = ("04", "05", "06")
NESC_COLUMNS = {
    "ambientTemperature_dgR": "temperature",
    "ambientPressure_lbf_ft2": "pressure",
    "airDensity_slug_ft3": "density",
    "speedOfSound_ft_s": "speed_of_sound",
}


def _nesc_files(checkcases: Path) -> list[Path]:
    return sorted(
        path
        for path in checkcases.glob("Atmos_*/Atmos_*_sim_*.csv")
        if path.stem.rsplit("_", 1)[-1] in NESC_REFERENCE_SIMS
    )


def test_against_nesc_check_case_atmospheres(nesc_dir: Path) -> None:
    pd = pytest.importorskip("pandas")
    files = _nesc_files(nesc_dir / "checkcases")
    assert len(files) >= 30
    altitude_span = [np.inf, -np.inf]
    worst: dict[str, float] = dict.fromkeys(NESC_COLUMNS, 0.0)
    for path in files:
        frame = pd.read_csv(path)
        altitude_ft = frame["altitudeMsl_ft"].to_numpy()
        altitude_span = [
            min(altitude_span[0], altitude_ft.min()),
            max(altitude_span[1], altitude_ft.max()),
        ]
        ours = us1976(altitude_ft, units="US")
        for column, field_name in NESC_COLUMNS.items():
            if column not in frame:
                continue
            relative = np.abs(frame[column].to_numpy() / getattr(ours, field_name) - 1.0)
            worst[column] = max(worst[column], float(relative.max()))
    assert altitude_span[0] < 100.0 and altitude_span[1] > 29_000.0
    # Temperature is exact in all three; the others differ by the tools' constants (R*, unit
    # conversions) at the 1e-5 level.
    assert worst["ambientTemperature_dgR"] < 1e-9
    assert worst["ambientPressure_lbf_ft2"] < 3e-5
    assert worst["airDensity_slug_ft3"] < 3e-5
    assert worst["speedOfSound_ft_s"] < 2e-6
