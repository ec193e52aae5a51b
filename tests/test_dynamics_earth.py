"""Rotating WGS-84 Earth with J2 gravity: geodesy, gravity, orbits, NESC check cases 1 and 2."""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np
import pytest

from highalpha.dynamics.earth import (
    P_OMEGA,
    WGS84_STATE,
    InvalidEarthParameter,
    dcm_ned_from_ecef,
    ecef_from_geodetic,
    geodetic_from_ecef,
    j2_gravity_ecef,
    wgs84_derivatives_into,
    wgs84_earth,
    wgs84_euler_angles,
    wgs84_initial_state,
    wgs84_outputs,
    wgs84_parameters,
)
from highalpha.dynamics.integrators import rk4_step, rk4_workspace

FT = 0.3048
PARAMS = wgs84_parameters()
A_FT = 6_378_137.0 / FT
B_FT = A_FT * (1.0 - 1.0 / 298.257223563)


@numba.njit(cache=True, inline="always")
def _derivative(t, x, args, out):
    force, moment, mass, inertia, params = args
    wgs84_derivatives_into(x, force, moment, mass, inertia, 0.0, params, out)


@numba.njit(cache=True)
def _simulate(x0, dt, n_steps, args, record_every):
    """RK4 without forces or moments; rows every ``record_every`` steps."""
    workspace = rk4_workspace(x0.size)
    x = x0.copy()
    records = np.empty((n_steps // record_every + 1, x0.size))
    records[0] = x
    for step in range(n_steps):
        rk4_step(_derivative, step * dt, x, dt, args, workspace, x)
        if (step + 1) % record_every == 0:
            records[(step + 1) // record_every] = x
    return records


def _free_body_args(inertia=(1.0, 1.0, 1.0, 0.0), params=PARAMS):
    return (np.zeros(3), np.zeros(3), 1.0, np.array(inertia, dtype=float), params)


def test_geodetic_reference_points() -> None:
    np.testing.assert_allclose(ecef_from_geodetic(0.0, 0.0, 0.0, PARAMS), (A_FT, 0.0, 0.0))
    np.testing.assert_allclose(
        ecef_from_geodetic(np.pi / 2, 1.0, 0.0, PARAMS), (0.0, 0.0, B_FT), atol=1e-8
    )
    latitude, _, height = geodetic_from_ecef(0.0, 0.0, -B_FT - 1000.0, PARAMS)
    assert latitude == pytest.approx(-np.pi / 2, abs=1e-15)
    assert height == pytest.approx(1000.0, abs=1e-8)


def test_geodetic_round_trip() -> None:
    rng = np.random.default_rng(3)
    latitudes = np.r_[rng.uniform(-np.pi / 2, np.pi / 2, 300), np.radians([89.999999, -89.95, 0.0])]
    for latitude in latitudes:
        longitude = rng.uniform(-np.pi, np.pi)
        height = rng.uniform(-1_000.0, 300_000.0)
        x, y, z = ecef_from_geodetic(latitude, longitude, height, PARAMS)
        back = geodetic_from_ecef(x, y, z, PARAMS)
        assert back[0] == pytest.approx(latitude, abs=1e-14)
        assert np.angle(np.exp(1j * (back[1] - longitude))) == pytest.approx(0.0, abs=1e-14)
        assert back[2] == pytest.approx(height, abs=1e-7)


def test_ned_frame_is_local_north_east_down() -> None:
    latitude, longitude = np.radians(36.0), np.radians(-75.7)
    c_ne = dcm_ned_from_ecef(latitude, longitude)
    np.testing.assert_allclose(c_ne @ c_ne.T, np.eye(3), atol=1e-15)
    # Down is along minus the ellipsoid normal: moving down lowers the height one-for-one.
    position = np.array(ecef_from_geodetic(latitude, longitude, 1000.0, PARAMS))
    lower = position + 10.0 * c_ne[2]
    assert geodetic_from_ecef(*lower, PARAMS)[2] == pytest.approx(990.0, abs=1e-7)
    # North raises the latitude, East the longitude.
    assert geodetic_from_ecef(*(position + c_ne[0]), PARAMS)[0] > latitude
    assert geodetic_from_ecef(*(position + c_ne[1]), PARAMS)[1] > longitude


def _j2_potential(x: float, y: float, z: float) -> float:
    mu, a, j2 = PARAMS[3], PARAMS[0], PARAMS[4]
    r = np.sqrt(x * x + y * y + z * z)
    sin_lat = z / r
    return -mu / r * (1.0 - j2 * (a / r) ** 2 * 0.5 * (3.0 * sin_lat**2 - 1.0))


def test_j2_gravity_is_the_gradient_of_the_j2_potential() -> None:
    point = np.array(ecef_from_geodetic(0.7, 2.0, 30_000.0, PARAMS))
    h = 100.0  # ft: central-difference truncation and round-off both ~1e-9 relative here
    gradient = [
        (_j2_potential(*(point + h * e)) - _j2_potential(*(point - h * e))) / (2 * h)
        for e in np.eye(3)
    ]
    np.testing.assert_allclose(j2_gravity_ecef(*point, PARAMS), -np.array(gradient), rtol=1e-8)


@pytest.mark.parametrize(
    ("latitude_deg", "somigliana_m_s2"),
    # WGS-84 normal gravity at the equator and the poles (NIMA TR8350.2, Table 3.4).
    [(0.0, 9.7803253359), (90.0, 9.8321849378), (-90.0, 9.8321849378)],
)
def test_effective_gravity_matches_normal_gravity(latitude_deg: float, somigliana_m_s2: float):
    # Gravitation (J2 only) plus centrifugal acceleration: within J4-and-higher effects (1e-4).
    x, y, z = ecef_from_geodetic(np.radians(latitude_deg), 0.3, 0.0, PARAMS)
    gravity = np.array(j2_gravity_ecef(x, y, z, PARAMS))
    omega = PARAMS[P_OMEGA]
    effective = gravity + omega**2 * np.array([x, y, 0.0])
    assert np.linalg.norm(effective) * FT == pytest.approx(somigliana_m_s2, rel=1e-4)
    # ... and it is normal to the ellipsoid (plumb line = geodetic vertical) to within 1e-4 rad.
    down = dcm_ned_from_ecef(np.radians(latitude_deg), 0.3)[2]
    assert effective @ down / np.linalg.norm(effective) == pytest.approx(1.0, abs=1e-8)


def test_body_at_rest_on_the_ground_stays_at_rest() -> None:
    # A body fixed to the rotating Earth, held by a normal force cancelling effective gravity, has
    # zero Earth-relative acceleration and keeps its attitude: checks the centrifugal and the
    # rate-transport terms.
    latitude, longitude = np.radians(52.0), np.radians(4.0)
    state = wgs84_initial_state(
        latitude_rad=latitude,
        longitude_rad=longitude,
        euler_rad=(0.1, 0.2, 0.3),
        body_rates_inertial_rad_s=(0.0, 0.0, 0.0),
    )
    # Body rates relative to inertial space of an Earth-fixed body: C_be (0, 0, omega).
    from highalpha.dynamics.rotations import dcm_body_from_ned

    c_be = dcm_body_from_ned(state[6:10])
    state[10:13] = c_be @ np.array([0.0, 0.0, PARAMS[P_OMEGA]])
    x, y, z = state[0:3]
    effective = np.array(j2_gravity_ecef(x, y, z, PARAMS)) + PARAMS[P_OMEGA] ** 2 * np.array(
        [x, y, 0.0]
    )
    mass = 3.0
    normal_force_body = -mass * (c_be @ effective)
    # Turning with the Earth about a non-principal axis also needs the gyroscopic torque w x J w.
    inertia = np.array([2.0, 3.0, 4.0, 0.5])
    matrix = np.array([[2.0, 0.0, -0.5], [0.0, 3.0, 0.0], [-0.5, 0.0, 4.0]])
    holding_moment = np.cross(state[10:13], matrix @ state[10:13])
    out = np.empty(13)
    wgs84_derivatives_into(
        state, normal_force_body, holding_moment, mass, inertia, 0.0, PARAMS, out
    )
    np.testing.assert_allclose(out[0:10], 0.0, atol=1e-12)
    np.testing.assert_allclose(out[10:13], 0.0, atol=1e-16)


def test_circular_orbit_is_keplerian_in_inertial_space() -> None:
    # Spherical Earth, no J2, rotating: an equatorial circular orbit seen from ECEF must still be
    # a circle of period 2 pi sqrt(R^3 / mu) in inertial space (tests Coriolis and centrifugal).
    params = wgs84_parameters(flattening=0.0, j2=0.0)
    mu, omega = params[3], params[P_OMEGA]
    radius = params[0] + 1_000_000.0
    speed_inertial = np.sqrt(mu / radius)
    period = 2.0 * np.pi * np.sqrt(radius**3 / mu)
    state = wgs84_initial_state(
        height_ft=1_000_000.0,
        velocity_ned_ft_s=(0.0, speed_inertial - omega * radius, 0.0),
        params=params,
    )
    n_steps = 4000
    dt = 0.25 * period / n_steps
    records = _simulate(state, dt, n_steps, _free_body_args(params=params), n_steps)
    outputs = wgs84_outputs(np.array([0.0, 0.25 * period]), records, params)
    # After a quarter orbit the vehicle is on the inertial +y axis.
    assert outputs["eiPosition_ft_X"][1] == pytest.approx(0.0, abs=1e-3)
    assert outputs["eiPosition_ft_Y"][1] == pytest.approx(radius, rel=1e-12)
    assert outputs["eiVelocity_ft_s_X"][1] == pytest.approx(-speed_inertial, rel=1e-10)
    assert outputs["altitudeMsl_ft"][1] == pytest.approx(1_000_000.0, abs=1e-3)


def test_initial_state_round_trips_the_flight_condition() -> None:
    euler = (0.3, -0.4, 2.9)
    velocity_ned = (400.0, 400.0, -10.0)
    state = wgs84_initial_state(
        latitude_rad=np.radians(36.01916667),
        longitude_rad=np.radians(-75.67444444),
        height_ft=10_013.0,
        velocity_ned_ft_s=velocity_ned,
        euler_rad=euler,
    )
    np.testing.assert_allclose(wgs84_euler_angles(state, PARAMS), euler, atol=1e-12)
    outputs = wgs84_outputs(np.zeros(1), state[None, :], PARAMS)
    np.testing.assert_allclose(
        [outputs[f"feVelocity_ft_s_{axis}"][0] for axis in "XYZ"], velocity_ned, atol=1e-10
    )
    assert outputs["latitude_deg"][0] == pytest.approx(36.01916667, abs=1e-12)
    assert outputs["altitudeMsl_ft"][0] == pytest.approx(10_013.0, abs=1e-7)


def test_earth_model_interface() -> None:
    earth = wgs84_earth()
    assert earth.name == "wgs84" and earth.state_names == WGS84_STATE
    state = earth.initial_state(height_ft=5_000.0, velocity_ned_ft_s=(300.0, 0.0, 0.0))
    height, u, v, w, p, q, r = earth.air_relative_motion(state, earth.params)
    assert height == pytest.approx(5_000.0, abs=1e-7)
    assert np.hypot(np.hypot(u, v), w) == pytest.approx(300.0)
    # Zero inertial rates seen from the rotating air mass: minus the Earth rate.
    assert np.linalg.norm([p, q, r]) == pytest.approx(PARAMS[P_OMEGA], rel=1e-12)
    _g_north, g_east, g_down = earth.gravity_ned(state, earth.params)
    assert g_down == pytest.approx(32.1, abs=0.1) and abs(g_east) < 1e-12
    with pytest.raises(InvalidEarthParameter):
        wgs84_parameters(flattening=1.5)


# --- NESC check cases over the rotating WGS-84 Earth (no aerodynamics in cases 1 and 2) ---------
NESC_COLUMNS = (
    "altitudeMsl_ft",
    "latitude_deg",
    "longitude_deg",
    "feVelocity_ft_s_X",
    "feVelocity_ft_s_Y",
    "feVelocity_ft_s_Z",
    "localGravity_ft_s2",
    "eulerAngle_deg_Yaw",
    "eulerAngle_deg_Pitch",
    "eulerAngle_deg_Roll",
    "bodyAngularRateWrtEi_deg_s_Roll",
    "bodyAngularRateWrtEi_deg_s_Pitch",
    "bodyAngularRateWrtEi_deg_s_Yaw",
    "eiPosition_ft_X",
    "eiPosition_ft_Y",
    "eiVelocity_ft_s_Y",
)


def _angle_aware_difference(column: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    difference = a - b
    if column.startswith("eulerAngle") or column == "longitude_deg":
        difference = (difference + 180.0) % 360.0 - 180.0
    return difference


def _run_nesc_case(checkcases: Path, case: str, inertia, rates_deg):
    pd = pytest.importorskip("pandas")
    state0 = wgs84_initial_state(
        height_ft=30_000.0, body_rates_inertial_rad_s=tuple(np.radians(rates_deg))
    )
    records = _simulate(state0, 0.01, 3000, _free_body_args(inertia=inertia), 10)
    times = 0.1 * np.arange(records.shape[0])
    ours = wgs84_outputs(times, records, PARAMS)
    references = {}
    for path in sorted(checkcases.glob(f"Atmos_{case}_*/Atmos_{case}_sim_*.csv")):
        frame = pd.read_csv(path)
        # sim_05 records every 0.01 s: keep the 0.1 s rows.
        frame = frame[
            np.isclose((frame["time"] * 10.0) % 1.0, 0.0, atol=1e-4)
            | np.isclose((frame["time"] * 10.0) % 1.0, 1.0, atol=1e-4)
        ]
        frame = frame.iloc[: times.size]
        assert np.allclose(frame["time"].to_numpy(), times, atol=1e-4)
        references[path.stem.rsplit("_", 1)[-1]] = frame
    assert len(references) >= 4
    return ours, references


# Below these differences "spread" is meaningless (1e-9 deg of latitude is 4 micro-ft).  The
# velocity floor covers the RK4 truncation of a body-axis velocity state on a body tumbling at
# 37 deg/s with dt = 0.01 s: 8e-8 ft/s after 30 s in case 2, shrinking 16x per halving of dt
# (the reference tools integrate velocity in a non-rotating frame and show 1e-13).
SPREAD_FLOOR = {"_ft": 1e-5, "_deg": 1e-9, "_ft_s": 1e-6, "_deg_s": 1e-9, "_ft_s2": 1e-10}


def _floor(column: str) -> float:
    for suffix in ("_ft_s2", "_ft_s", "_deg_s", "_deg", "_ft"):
        if suffix in column:
            return SPREAD_FLOOR[suffix]
    return 0.0


def _check_inside_tool_spread(ours, references, exclude=()):
    """The passing rule: no farther from the tools' median than the farthest tool."""
    for column in NESC_COLUMNS:
        tools = {k: f[column].to_numpy() for k, f in references.items() if column in f}
        tools = {k: v for k, v in tools.items() if k not in exclude}
        if len(tools) < 2:
            continue
        stack = np.array(list(tools.values()))
        median = stack[0] + np.median(
            [_angle_aware_difference(column, row, stack[0]) for row in stack], axis=0
        )
        spread = max(np.max(np.abs(_angle_aware_difference(column, row, median))) for row in stack)
        ours_off = np.max(np.abs(_angle_aware_difference(column, ours[column], median)))
        assert ours_off <= max(spread, _floor(column)), (column, ours_off, spread)


def test_nesc_case_01_dropped_sphere_without_drag(nesc_dir: Path) -> None:
    ours, references = _run_nesc_case(
        nesc_dir / "checkcases", "01", (1.0, 1.0, 1.0, 0.0), (0.0, 0.0, 0.0)
    )
    _check_inside_tool_spread(ours, references)
    # Closest agreement with the two tools that agree best with each other (sim_04, sim_05).
    for sim in ("04", "05"):
        frame = references[sim]
        np.testing.assert_allclose(ours["altitudeMsl_ft"], frame["altitudeMsl_ft"], atol=1e-5)
        np.testing.assert_allclose(ours["feVelocity_ft_s_Z"], frame["feVelocity_ft_s_Z"], atol=1e-7)
        np.testing.assert_allclose(ours["feVelocity_ft_s_Y"], frame["feVelocity_ft_s_Y"], atol=1e-7)
        np.testing.assert_allclose(
            ours["localGravity_ft_s2"], frame["localGravity_ft_s2"], rtol=1e-10
        )
        np.testing.assert_allclose(
            ours["eulerAngle_deg_Roll"], frame["eulerAngle_deg_Roll"], atol=1e-10
        )
    assert ours["altitudeMsl_ft"][-1] == pytest.approx(15_598.9, abs=0.1)


def test_nesc_case_02_tumbling_brick_without_damping(nesc_dir: Path) -> None:
    inertia = (0.00189422, 0.006211019, 0.007194665, 0.0)  # brick_inertia.dml, slug ft^2
    ours, references = _run_nesc_case(nesc_dir / "checkcases", "02", inertia, (10.0, 20.0, 30.0))
    # sim_02 drifts by degrees in attitude (a coarse integrator); it is left out of the spread.
    _check_inside_tool_spread(ours, references, exclude=("02",))
    for sim in ("01", "04"):
        frame = references[sim]
        for column in ("eulerAngle_deg_Yaw", "eulerAngle_deg_Pitch", "eulerAngle_deg_Roll"):
            difference = _angle_aware_difference(column, ours[column], frame[column].to_numpy())
            assert np.max(np.abs(difference)) < 1e-7, (sim, column)
        for axis in ("Roll", "Pitch", "Yaw"):
            column = f"bodyAngularRateWrtEi_deg_s_{axis}"
            np.testing.assert_allclose(ours[column], frame[column], atol=1e-9)
