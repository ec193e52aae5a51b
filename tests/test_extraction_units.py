"""Units: a record in SI (m, m/s, deg/s, g with nz positive up, N, kg, kg m^2, %MAC) gives the
same record and the same extraction as the same flight in US customary units.

``tests/data/flight/si_example.csv`` and ``si_example.yaml`` were written by
:func:`si_example_columns` below (``python tests/test_extraction_units.py`` rewrites them); a test
checks that the files still hold what the generator makes (to the last bits a maths library may
change).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from highalpha.dynamics.atmosphere import us1976
from highalpha.flight import read_record
from highalpha.identification import COEFFICIENTS, extract_coefficients
from support.analytic_flight import (
    HE,
    MASS,
    SENSORS,
    make_record,
    polynomial_rates,
    synthesise,
)

DATA = Path(__file__).parent / "data" / "flight"
FT = 0.3048  # m per ft (exact)
LB = 0.45359237  # kg per lb (exact)
G0_SI = 9.80665
LBF = LB * G0_SI  # N per lbf
SLUG_FT2 = LBF / FT * FT**2  # kg m^2 per slug ft^2 (slug = lbf s^2 / ft)
ALTITUDE_FT = 3000.0 / FT  # 3,000 m
V_CG = 610.0  # ft/s


def us_example():
    """The flight in US units: polynomial rates, qbar from the altitude (c.g. airspeed)."""
    time = 0.01 * np.arange(41)
    omega, omega_dot = polynomial_rates(time)
    density = float(us1976(ALTITUDE_FT, units="US").density)
    qbar = 0.5 * density * V_CG**2
    channels, reference = synthesise(time, omega, omega_dot, qbar=qbar, V=V_CG)
    # The record gets altitude, not qbar or Mach: both are derived on load.
    del channels["qbar"], channels["mach"]
    channels["altitude"] = np.full(time.size, ALTITUDE_FT)
    return channels, reference


def si_example_columns():
    """The same flight as flight-test columns in SI units (nz positive up)."""
    channels, _ = us_example()
    g0 = G0_SI / FT
    return {
        "TIME_S": channels["time"],
        "AOA_DEG": channels["alpha_vane"],
        "AOS_DEG": channels["beta_vane"],
        "VTRUE_MS": channels["V"] * FT,
        "ALT_M": channels["altitude"] * FT,
        "P_DPS": np.degrees(channels["p"]),
        "Q_DPS": np.degrees(channels["q"]),
        "R_DPS": np.degrees(channels["r"]),
        "NX_G": channels["ax"] / g0,
        "NY_G": channels["ay"] / g0,
        "NZ_G": -channels["az"] / g0,
        "DH_DEG": channels["dh"],
        "DA_DEG": channels["da"],
        "DR_DEG": channels["dr"],
        "FN_N": channels["thrust"] * LBF,
        "TVP_DEG": channels["nozzle_pitch"],
        "TVY_DEG": channels["nozzle_yaw"],
    }


def si_example_map() -> str:
    m = lambda v: repr(float(v) * FT)  # noqa: E731
    sensors = "\n".join(
        f"  {name}: [{', '.join(m(v) for v in SENSORS[name])}]"
        for name in ("accelerometer", "alpha_vane", "beta_vane", "airspeed_probe")
    )
    return f"""\
# Synthetic record in SI units (written by tests/test_extraction_units.py).
format: highalpha-channel-map/1
aircraft: f16
flight: FT-0001 (synthetic)
test_point: TP-01 polynomial rates, SI units
description: F-16 at 3,000 m, alpha 38 deg, vectored thrust, sensors away from the c.g.
sample_rate: {{value: 100, unit: Hz}}
channels:
  time: {{column: TIME_S, unit: s}}
  alpha_vane: {{column: AOA_DEG, unit: deg, noise: 0.1}}
  beta_vane: {{column: AOS_DEG, unit: deg, noise: 0.1}}
  V: {{column: VTRUE_MS, unit: m/s, noise: 0.3}}
  altitude: {{column: ALT_M, unit: m}}
  p: {{column: P_DPS, unit: deg/s, noise: 0.1}}
  q: {{column: Q_DPS, unit: deg/s, noise: 0.1}}
  r: {{column: R_DPS, unit: deg/s, noise: 0.1}}
  ax: {{column: NX_G, unit: g, noise: 0.005}}
  ay: {{column: NY_G, unit: g, noise: 0.005}}
  az: {{column: NZ_G, unit: g, scale: -1, noise: 0.005}}    # nz is positive up
  dh: {{column: DH_DEG, unit: deg}}
  da: {{column: DA_DEG, unit: deg}}
  dr: {{column: DR_DEG, unit: deg}}
  thrust: {{column: FN_N, unit: N, noise: 500}}
  nozzle_pitch: {{column: TVP_DEG, unit: deg}}
  nozzle_yaw: {{column: TVY_DEG, unit: deg}}
constants:
  weight: {{value: {MASS["weight"] * LB!r}, unit: kg}}
  xcg: {{value: {MASS["xcg"] * 100!r}, unit: '%MAC'}}
  ycg: {{value: {MASS["ycg"] * FT!r}, unit: m}}
  zcg: {{value: {MASS["zcg"] * FT!r}, unit: m}}
  Ixx: {{value: {MASS["Ixx"] * SLUG_FT2!r}, unit: kg*m^2}}
  Iyy: {{value: {MASS["Iyy"] * SLUG_FT2!r}, unit: kg*m^2}}
  Izz: {{value: {MASS["Izz"] * SLUG_FT2!r}, unit: kg*m^2}}
  Ixz: {{value: {MASS["Ixz"] * SLUG_FT2!r}, unit: kg*m^2}}
  engine_momentum: {{value: {HE * SLUG_FT2!r}, unit: kg*m^2/s}}
sensors:
  unit: m
  reference: aircraft
{sensors}
"""


def write_example(folder: Path = DATA) -> None:
    import pandas as pd

    folder.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(si_example_columns()).to_csv(folder / "si_example.csv", index=False)
    (folder / "si_example.yaml").write_text(si_example_map(), encoding="utf-8")


@pytest.fixture(scope="module")
def si_record():
    return read_record(DATA / "si_example.csv", DATA / "si_example.yaml")


def test_the_example_files_hold_what_the_generator_makes():
    import pandas as pd

    # The columns go through sin/cos/arctan2 and unit factors (each within 1 ulp, a few dozen
    # operations at most) and a CSV round trip of repr (exact): 64 ulp relative covers any libm.
    frame = pd.read_csv(DATA / "si_example.csv")
    for name, values in si_example_columns().items():
        tolerance = 64 * np.finfo(float).eps * np.max(np.abs(values))
        np.testing.assert_allclose(
            frame[name].to_numpy(), values, rtol=0, atol=tolerance, err_msg=name
        )
    assert (DATA / "si_example.yaml").read_text(encoding="utf-8") == si_example_map()


def test_si_record_converts_to_project_units(si_record):
    us, _ = us_example()
    for name in (
        "time",
        "alpha_vane",
        "beta_vane",
        "V",
        "altitude",
        "p",
        "q",
        "r",
        "ax",
        "ay",
        "az",
        "thrust",
    ):
        np.testing.assert_allclose(si_record[name], us[name], rtol=1e-13, atol=1e-13, err_msg=name)
    for name, value in MASS.items():
        assert si_record.constants[name] == pytest.approx(value, rel=1e-13), name
    assert si_record.constants["engine_momentum"] == pytest.approx(HE, rel=1e-13)
    for sensor in ("accelerometer", "alpha_vane", "beta_vane", "airspeed_probe"):
        np.testing.assert_allclose(si_record.sensors.position(sensor), SENSORS[sensor], rtol=1e-14)
    # Noise figures converted with the units: 0.1 deg/s, 0.005 g, 500 N, 0.3 m/s.
    assert si_record.noise["q"] == pytest.approx(np.radians(0.1), rel=1e-14)
    assert si_record.noise["az"] == pytest.approx(0.005 * G0_SI / FT, rel=1e-14)
    assert si_record.noise["thrust"] == pytest.approx(500.0 / LBF, rel=1e-14)
    assert si_record.noise["V"] == pytest.approx(0.3 / FT, rel=1e-14)
    assert set(si_record.derived) == {"qbar", "mach"}
    assert si_record.report.clean, si_record.report


def test_si_and_us_records_give_the_same_extraction(si_record):
    us_channels, reference = us_example()
    us_record = make_record(us_channels)
    from_si = extract_coefficients(si_record)
    from_us = extract_coefficients(us_record)
    assert np.array_equal(from_si.valid, from_us.valid)
    inner = from_us.valid
    assert inner.sum() == 41 - 4
    for name in COEFFICIENTS:
        np.testing.assert_allclose(
            from_si.coefficients[name][inner],
            from_us.coefficients[name][inner],
            rtol=1e-11,
            atol=1e-13,
        )
        # and both are the chosen coefficients (qbar derived from the altitude, moved to the c.g.)
        np.testing.assert_allclose(
            from_si.coefficients[name][inner], reference[name][inner], rtol=0, atol=1e-9
        )
    for name in ("alpha", "beta", "V", "qbar", "mach"):
        np.testing.assert_allclose(
            getattr(from_si.state, name)[inner], getattr(from_us.state, name)[inner], rtol=1e-12
        )


if __name__ == "__main__":
    write_example(Path(sys.argv[1]) if len(sys.argv) > 1 else DATA)
