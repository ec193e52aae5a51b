"""The Earth model plugged into the step: the rotating WGS-84 ellipsoid with J2 gravity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from highalpha.dynamics import wgs84_earth
from highalpha.dynamics.earth import EarthModel, flat_earth, geodetic_from_ecef
from highalpha.sim import Doublet, SimulationError, f16, simulate, trim

KT = 6076.115485564304 / 3600.0


@pytest.fixture(scope="module")
def round_earth():
    return f16(earth=wgs84_earth())


@pytest.fixture(scope="module")
def start(round_earth):
    return trim(
        round_earth, 10_000.0, 400.0 * KT, latitude_deg=37.0, longitude_deg=-122.0, heading_deg=45.0
    )


def test_wgs84_trim_holds(round_earth, start) -> None:
    assert start.max_residual < 1e-9
    history = simulate(round_earth, start, duration=30.0, record_every=12, components=False)
    f = history.frame
    assert history.state_names[0] == "x_ecef_ft"
    assert np.ptp(f["altitude"]) < 0.1 and np.ptp(f["V"]) < 0.01
    assert np.ptp(f["alpha"]) < 1e-4 and np.ptp(f["psi"]) < 1e-3 and np.ptp(f["phi"]) < 1e-3
    # the altitude channel is the geodetic height of the ECEF position
    params = round_earth.earth.params
    last = history.states()[-1]
    _, _, height = geodetic_from_ecef(last[0], last[1], last[2], params)
    assert f["altitude"].iloc[-1] == pytest.approx(height, abs=1e-6)
    # and the aircraft covered V t over the ground (Earth-relative velocity)
    first = history.states()[0]
    travelled = np.linalg.norm(last[:3] - first[:3])
    assert travelled == pytest.approx(start.airspeed_ft_s * 30.0, rel=1e-4)


def test_wgs84_response_is_close_to_the_flat_earths(round_earth, start) -> None:
    flat = f16()
    flat_start = trim(flat, 10_000.0, 400.0 * KT, heading_deg=45.0)
    doublet = [Doublet("pitch_force", 1.0, width=1.0, amplitude=20.0)]
    a = simulate(flat, flat_start, doublet, duration=8.0, components=False)
    b = simulate(round_earth, start, doublet, duration=8.0, components=False)
    # the Eotvos and centripetal terms change the trim by a few thousandths of a g
    assert abs(start.nz_g - flat_start.nz_g) < 0.01
    for channel, tolerance in (("alpha", 0.02), ("nz", 0.01), ("q", 1e-3), ("theta", 0.03)):
        assert np.abs(a[channel] - b[channel]).max() < tolerance, channel
    assert np.ptp(a["nz"]) > 0.2


def test_an_unknown_earth_model_is_refused() -> None:
    flat = flat_earth()
    other = EarthModel(
        "moon",
        flat.state_names,
        flat.state_units,
        flat.params,
        flat.derivatives,
        flat.air_relative_motion,
        flat.euler_angles,
        flat.gravity_ned,
        flat.initial_state,
    )
    with pytest.raises(SimulationError, match="'moon' is not compiled into the step"):
        f16(earth=other)
    assert math.isfinite(flat.params[0])
