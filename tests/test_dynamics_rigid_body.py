"""Flat-Earth rigid-body equations of motion: analytic cases, invariants, independent forms."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from highalpha.dynamics.earth import flat_earth, flat_earth_initial_state
from highalpha.dynamics.integrators import rk4_step, rk4_workspace
from highalpha.dynamics.rigid_body import (
    N_STATES,
    STATE,
    InvalidMassProperties,
    cg_from_sensor_specific_force,
    check_mass_properties,
    rigid_body_derivatives,
    rigid_body_derivatives_into,
    sensor_specific_force,
    specific_force_at_point,
)
from highalpha.dynamics.rotations import (
    dcm_body_from_ned,
    euler_from_quaternion,
    quaternion_from_euler,
    quaternion_multiply,
)

# F-16 mass properties (NASA TP-1538): W = 20,500 lb, slug ft^2, engine 160 slug ft^2/s.
F16_MASS = 20_500.0 / 32.174
F16_INERTIA = np.array([9_496.0, 55_814.0, 63_100.0, 982.0])
F16_ENGINE_MOMENTUM = 160.0
G = 32.174


@numba.njit(cache=True, inline="always")
def _derivative(t, x, args, out):
    force, moment, mass, inertia, engine_momentum, gravity = args
    rigid_body_derivatives_into(x, force, moment, mass, inertia, engine_momentum, gravity, out)


@numba.njit(cache=True)
def _simulate(x0, dt, n_steps, args, record_every):
    """RK4 with constant forces and moments; rows every ``record_every`` steps."""
    workspace = rk4_workspace(x0.size)
    x = x0.copy()
    records = np.empty((n_steps // record_every + 1, x0.size))
    records[0] = x
    for step in range(n_steps):
        rk4_step(_derivative, step * dt, x, dt, args, workspace, x)
        if (step + 1) % record_every == 0:
            records[(step + 1) // record_every] = x
    return records


def _args(
    force=(0.0, 0.0, 0.0),
    moment=(0.0, 0.0, 0.0),
    mass=F16_MASS,
    inertia=F16_INERTIA,
    engine_momentum=0.0,
    gravity=(0.0, 0.0, G),
):
    return (
        np.array(force, dtype=float),
        np.array(moment, dtype=float),
        float(mass),
        np.array(inertia, dtype=float),
        float(engine_momentum),
        np.array(gravity, dtype=float),
    )


def _inertia_matrix(inertia: np.ndarray) -> np.ndarray:
    ixx, iyy, izz, ixz = inertia
    return np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]])


def _reference_derivative(state, force, moment, mass, inertia, engine_momentum, gravity):
    """Textbook vector form, written independently with numpy linear algebra."""
    velocity = state[3:6]
    quaternion = state[6:10] / np.linalg.norm(state[6:10])
    omega = state[10:13]
    c_bn = dcm_body_from_ned(quaternion)
    matrix = _inertia_matrix(inertia)
    angular_momentum = matrix @ omega + np.array([engine_momentum, 0.0, 0.0])
    p, q, r = omega
    omega_matrix = np.array([[0, -p, -q, -r], [p, 0, r, -q], [q, -r, 0, p], [r, q, -p, 0]])
    out = np.empty(N_STATES)
    out[0:3] = c_bn.T @ velocity
    out[3:6] = force / mass + c_bn @ gravity - np.cross(omega, velocity)
    out[6:10] = 0.5 * omega_matrix @ quaternion
    out[10:13] = np.linalg.solve(matrix, moment - np.cross(omega, angular_momentum))
    return out


def _stevens_lewis_rates(p, q, r, moment, inertia, engine_momentum):
    """Stevens and Lewis (3rd ed., Table 1.7-1, sec. 2.5) c1..c9 form of the moment equations."""
    ixx, iyy, izz, ixz = inertia
    gamma = ixx * izz - ixz**2
    c1 = ((iyy - izz) * izz - ixz**2) / gamma
    c2 = (ixx - iyy + izz) * ixz / gamma
    c3, c4 = izz / gamma, ixz / gamma
    c5, c6, c7 = (izz - ixx) / iyy, ixz / iyy, 1.0 / iyy
    c8 = (ixx * (ixx - iyy) + ixz**2) / gamma
    c9 = ixx / gamma
    moment_l, moment_m, moment_n = moment
    he = engine_momentum
    p_dot = (c1 * r + c2 * p) * q + c3 * moment_l + c4 * (moment_n + q * he)
    q_dot = c5 * p * r - c6 * (p**2 - r**2) + c7 * (moment_m - r * he)
    r_dot = (c8 * p - c2 * r) * q + c4 * moment_l + c9 * (moment_n + q * he)
    return np.array([p_dot, q_dot, r_dot])


def _random_state(rng: np.random.Generator) -> np.ndarray:
    return flat_earth_initial_state(
        north_ft=rng.normal(0, 1e4),
        east_ft=rng.normal(0, 1e4),
        altitude_ft=rng.uniform(0, 4e4),
        velocity_body_ft_s=tuple(rng.normal(0, 300, 3)),
        euler_rad=(
            rng.uniform(-np.pi, np.pi),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-np.pi, np.pi),
        ),
        body_rates_rad_s=tuple(rng.normal(0, 1.0, 3)),
    )


def test_state_layout_is_documented() -> None:
    assert len(STATE) == N_STATES == 13
    assert STATE[:3] == ("north_ft", "east_ft", "down_ft")
    assert STATE[6:10] == ("q0", "q1", "q2", "q3")


def test_derivative_matches_independent_vector_form(rng: np.random.Generator) -> None:
    for _ in range(50):
        state = _random_state(rng)
        force = rng.normal(0, 1e4, 3)
        moment = rng.normal(0, 1e5, 3)
        gravity = np.array([0.1, -0.2, G])
        ours = rigid_body_derivatives(
            state, force, moment, F16_MASS, F16_INERTIA, F16_ENGINE_MOMENTUM, gravity
        )
        reference = _reference_derivative(
            state, force, moment, F16_MASS, F16_INERTIA, F16_ENGINE_MOMENTUM, gravity
        )
        np.testing.assert_allclose(ours, reference, rtol=1e-12, atol=1e-12)
        # ... and the rotational part matches Stevens and Lewis's c1..c9 form.
        np.testing.assert_allclose(
            ours[10:13],
            _stevens_lewis_rates(*state[10:13], moment, F16_INERTIA, F16_ENGINE_MOMENTUM),
            rtol=1e-12,
            atol=1e-14,
        )


def test_free_fall_is_exact_under_rk4() -> None:
    # Constant body attitude, no rotation: a(t) constant, so position is quadratic in t and RK4
    # reproduces it to round-off.
    velocity_body = np.array([400.0, 20.0, -30.0])
    euler = (0.3, -0.2, 1.0)
    state0 = flat_earth_initial_state(
        altitude_ft=30_000.0, velocity_body_ft_s=tuple(velocity_body), euler_rad=euler
    )
    dt, n_steps = 0.05, 400
    records = _simulate(state0, dt, n_steps, _args(), 1)
    t = dt * np.arange(n_steps + 1)
    c_bn = dcm_body_from_ned(state0[6:10])
    velocity_ned0 = c_bn.T @ velocity_body
    gravity_ned = np.array([0.0, 0.0, G])
    expected_position = state0[0:3] + np.outer(t, velocity_ned0) + 0.5 * np.outer(t**2, gravity_ned)
    expected_velocity_body = velocity_body + np.outer(t, c_bn @ gravity_ned)
    np.testing.assert_allclose(records[:, 0:3], expected_position, rtol=1e-12, atol=1e-7)
    np.testing.assert_allclose(records[:, 3:6], expected_velocity_body, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(
        records[:, 6:10], np.tile(state0[6:10], (n_steps + 1, 1)), atol=1e-15
    )


def test_constant_rate_roll_with_product_of_inertia() -> None:
    # Steady roll about body x with Ixz != 0 needs the pitching moment M = Ixz p^2 (x is not a
    # principal axis: omega x J omega = (0, Ixz p^2, 0)).  Attitude is then q0 (x) q_x(p t).
    roll_rate = np.radians(90.0)
    psi0, theta0 = np.radians(40.0), np.radians(10.0)
    state0 = flat_earth_initial_state(
        altitude_ft=10_000.0,
        velocity_body_ft_s=(600.0, 0.0, 0.0),
        euler_rad=(0.0, theta0, psi0),
        body_rates_rad_s=(roll_rate, 0.0, 0.0),
    )
    moment = (0.0, F16_INERTIA[3] * roll_rate**2, 0.0)
    dt, n_steps = 0.01, 1000
    records = _simulate(state0, dt, n_steps, _args(moment=moment, gravity=(0.0, 0.0, 0.0)), 10)
    t = dt * 10 * np.arange(records.shape[0])
    np.testing.assert_allclose(records[:, 10], roll_rate, rtol=1e-13)
    np.testing.assert_allclose(records[:, 11:13], 0.0, atol=1e-13)
    for time, row in zip(t, records, strict=True):
        half = 0.5 * roll_rate * time
        expected = quaternion_multiply(state0[6:10], np.array([np.cos(half), np.sin(half), 0, 0]))
        # RK4 truncation of a rotation at p dt = 0.016 rad: ~1e-10 after 10 s.
        np.testing.assert_allclose(row[6:10], expected, atol=1e-9)
    # Level start: phi(t) = p t wrapped, theta and psi constant.
    level = flat_earth_initial_state(euler_rad=(0.0, 0.0, psi0), body_rates_rad_s=(roll_rate, 0, 0))
    level_records = _simulate(level, dt, 250, _args(moment=moment, gravity=(0.0, 0.0, 0.0)), 250)
    phi, theta, psi = euler_from_quaternion(level_records[-1, 6:10])
    assert phi == pytest.approx(np.angle(np.exp(1j * roll_rate * 2.5)), abs=1e-9)
    assert (theta, psi) == pytest.approx((0.0, psi0), abs=1e-9)


def _rotational_invariants(omega: np.ndarray, inertia: np.ndarray, engine_momentum: float):
    matrix = _inertia_matrix(inertia)
    energy = 0.5 * np.einsum("...i,ij,...j->...", omega, matrix, omega)
    momentum = omega @ matrix.T + np.array([engine_momentum, 0.0, 0.0])
    return energy, np.linalg.norm(momentum, axis=-1)


@pytest.mark.parametrize("engine_momentum", [0.0, F16_ENGINE_MOMENTUM])
def test_torque_free_invariants_with_product_of_inertia(engine_momentum: float) -> None:
    # Tumbling F-16 (Ixz = 982): airframe kinetic energy and |J w + h| are constant (the rotor's
    # relative spin is constant, so it does no work).  ~20 periods of the fast motion.
    state0 = flat_earth_initial_state(euler_rad=(0.1, 0.2, 0.3), body_rates_rad_s=(1.5, 0.4, -0.6))
    dt, n_steps = 0.002, 40_000
    records = _simulate(state0, dt, n_steps, _args(engine_momentum=engine_momentum), 100)
    energy, momentum = _rotational_invariants(records[:, 10:13], F16_INERTIA, engine_momentum)
    assert np.ptp(energy) / energy[0] < 1e-9
    assert np.ptp(momentum) / momentum[0] < 1e-9
    # The angular momentum is also fixed in inertial (NED) space, not only in magnitude.
    matrix = _inertia_matrix(F16_INERTIA)
    inertial = [
        dcm_body_from_ned(row[6:10]).T @ (matrix @ row[10:13] + [engine_momentum, 0.0, 0.0])
        for row in records
    ]
    np.testing.assert_allclose(
        inertial, np.tile(inertial[0], (len(inertial), 1)), rtol=0, atol=1e-9 * momentum[0]
    )


def test_torque_free_trajectory_matches_scipy() -> None:
    state0 = flat_earth_initial_state(euler_rad=(0.1, 0.2, 0.3), body_rates_rad_s=(1.5, 0.4, -0.6))
    args = _args(engine_momentum=F16_ENGINE_MOMENTUM, gravity=(0.0, 0.0, 0.0))
    dt, n_steps = 0.002, 5_000
    records = _simulate(state0, dt, n_steps, args, 50)
    times = dt * 50 * np.arange(records.shape[0])

    def reference(_t, y):
        return _reference_derivative(y, *[np.asarray(a) for a in args])

    solution = solve_ivp(
        reference,
        (0.0, times[-1]),
        state0,
        method="DOP853",
        t_eval=times,
        rtol=1e-12,
        atol=1e-12,
    )
    assert solution.success
    np.testing.assert_allclose(records[:, 10:13], solution.y[10:13].T, rtol=0, atol=1e-9)
    np.testing.assert_allclose(records[:, 6:10], solution.y[6:10].T, rtol=0, atol=1e-9)


def test_engine_gyroscopic_coupling_sign_and_linear_solution() -> None:
    # Pitching up with the rotor's angular momentum along +x yaws the nose right:
    # omega x h = (0, r h, -q h), so the airframe feels N = +q h and M = -r h.
    pitch_up = flat_earth_initial_state(body_rates_rad_s=(0.0, 0.1, 0.0))
    rates = rigid_body_derivatives(
        pitch_up,
        np.zeros(3),
        np.zeros(3),
        F16_MASS,
        F16_INERTIA,
        F16_ENGINE_MOMENTUM,
        np.zeros(3),
    )[10:13]
    gamma = F16_INERTIA[0] * F16_INERTIA[2] - F16_INERTIA[3] ** 2
    assert rates[2] > 0.0
    assert rates[2] == pytest.approx(F16_INERTIA[0] / gamma * 0.1 * F16_ENGINE_MOMENTUM, rel=1e-12)
    # With Ixz = 0 and a tiny initial q the motion is the linear gyroscopic oscillation
    # q = q0 cos(w t), r = q0 sqrt(Iyy/Izz) sin(w t), w = h / sqrt(Iyy Izz).  A large rotor
    # momentum (1e5 slug ft^2/s) makes the period short.
    inertia = np.array([9_496.0, 55_814.0, 63_100.0, 0.0])
    engine_momentum = 1.0e5
    q0 = 1e-5
    omega_n = engine_momentum / np.sqrt(inertia[1] * inertia[2])
    state0 = flat_earth_initial_state(body_rates_rad_s=(0.0, q0, 0.0))
    dt, n_steps = 0.001, 2_000
    args = _args(inertia=inertia, engine_momentum=engine_momentum, gravity=(0.0, 0.0, 0.0))
    records = _simulate(state0, dt, n_steps, args, 20)
    t = dt * 20 * np.arange(records.shape[0])
    np.testing.assert_allclose(records[:, 11], q0 * np.cos(omega_n * t), rtol=0, atol=1e-11)
    np.testing.assert_allclose(
        records[:, 12], q0 * np.sqrt(inertia[1] / inertia[2]) * np.sin(omega_n * t), atol=1e-11
    )


def test_ballistic_energy_conservation() -> None:
    # A tumbling body thrown up and across: total energy (translation + rotation + potential)
    # is conserved; only RK4 truncation error remains.
    state0 = flat_earth_initial_state(
        altitude_ft=5_000.0,
        velocity_body_ft_s=(800.0, 50.0, -300.0),
        euler_rad=(0.2, 0.4, -0.5),
        body_rates_rad_s=(2.0, -0.5, 0.8),
    )
    dt, n_steps = 0.002, 15_000
    records = _simulate(state0, dt, n_steps, _args(engine_momentum=F16_ENGINE_MOMENTUM), 100)
    rotational, _ = _rotational_invariants(records[:, 10:13], F16_INERTIA, F16_ENGINE_MOMENTUM)
    translational = 0.5 * F16_MASS * np.sum(records[:, 3:6] ** 2, axis=1)
    potential = F16_MASS * G * (-records[:, 2])
    total = translational + rotational + potential
    assert np.ptp(total) / total[0] < 1e-10
    assert np.ptp(potential) > 0.1 * total[0]  # the exchange is not trivial


def test_quaternion_norm_is_held() -> None:
    state0 = flat_earth_initial_state(body_rates_rad_s=(3.0, 1.0, -2.0))
    state0[6:10] *= 1.001  # start off the unit sphere: the correction must pull it back
    records = _simulate(state0, 0.01, 2_000, _args(gravity=(0.0, 0.0, 0.0)), 2_000)
    # What remains is the balance of RK4 truncation (|w| dt = 0.04) against the 1/s correction.
    assert np.linalg.norm(records[-1, 6:10]) == pytest.approx(1.0, abs=1e-8)


def test_specific_force_at_cg_and_sensor(rng: np.random.Generator) -> None:
    state = _random_state(rng)
    force = np.array([3_000.0, -500.0, -40_000.0])
    moment = np.array([2e4, -5e4, 1e4])
    gravity = np.array([0.0, 0.0, G])
    derivative = rigid_body_derivatives(
        state, force, moment, F16_MASS, F16_INERTIA, F16_ENGINE_MOMENTUM, gravity
    )
    sensor = np.array([12.0, -1.5, 2.0])
    acceleration, at_cg, at_sensor = sensor_specific_force(state, derivative, gravity, sensor)
    # At the c.g. an accelerometer reads the non-gravitational force per unit mass.
    np.testing.assert_allclose(at_cg, force / F16_MASS, rtol=1e-12)
    np.testing.assert_allclose(
        acceleration, force / F16_MASS + dcm_body_from_ned(state[6:10]) @ gravity, rtol=1e-12
    )
    # The flight-test correction of Morelli and Klein, term by term.
    p, q, r = state[10:13]
    p_dot, q_dot, r_dot = derivative[10:13]
    x, y, z = sensor
    ax, ay, az = at_sensor
    expected_cg = [
        ax + (q**2 + r**2) * x - (p * q - r_dot) * y - (p * r + q_dot) * z,
        ay - (p * q + r_dot) * x + (p**2 + r**2) * y - (q * r - p_dot) * z,
        az - (p * r - q_dot) * x - (q * r + p_dot) * y + (p**2 + q**2) * z,
    ]
    np.testing.assert_allclose(expected_cg, at_cg, rtol=1e-12, atol=1e-9)
    back = cg_from_sensor_specific_force(
        at_sensor, state[10:13].copy(), derivative[10:13].copy(), sensor
    )
    np.testing.assert_allclose(back, at_cg, rtol=1e-12, atol=1e-9)


def test_centripetal_reading_of_a_spinning_body() -> None:
    # Spinning at r about z, a sensor 10 ft ahead of the c.g. reads -r^2 x along x.
    reading = specific_force_at_point(
        np.zeros(3), np.array([0.0, 0.0, 2.0]), np.zeros(3), np.array([10.0, 0.0, 0.0])
    )
    np.testing.assert_allclose(reading, [-40.0, 0.0, 0.0], atol=1e-14)


def test_flat_earth_model_interface_matches_rigid_body(rng: np.random.Generator) -> None:
    earth = flat_earth()
    state = _random_state(rng)
    force, moment = rng.normal(0, 1e4, 3), rng.normal(0, 1e4, 3)
    out = np.empty(N_STATES)
    earth.derivatives(
        state, force, moment, F16_MASS, F16_INERTIA, F16_ENGINE_MOMENTUM, earth.params, out
    )
    expected = rigid_body_derivatives(
        state,
        force,
        moment,
        F16_MASS,
        F16_INERTIA,
        F16_ENGINE_MOMENTUM,
        np.array([0.0, 0.0, earth.params[0]]),
    )
    np.testing.assert_array_equal(out, expected)
    assert earth.params[0] == pytest.approx(32.174049, abs=1e-6)
    altitude, u, v, w, p, q, r = earth.air_relative_motion(state, earth.params)
    assert altitude == -state[2]
    assert (u, v, w, p, q, r) == tuple(state[[3, 4, 5, 10, 11, 12]])
    np.testing.assert_allclose(
        earth.euler_angles(state, earth.params), euler_from_quaternion(state[6:10])
    )
    assert earth.state_names == STATE


def test_invalid_mass_properties_are_rejected() -> None:
    check_mass_properties(F16_MASS, F16_INERTIA)
    with pytest.raises(InvalidMassProperties, match="mass"):
        check_mass_properties(0.0, F16_INERTIA)
    with pytest.raises(InvalidMassProperties, match="positive definite"):
        check_mass_properties(F16_MASS, [1.0, 1.0, 1.0, 2.0])
    with pytest.raises(InvalidMassProperties, match="triangle"):
        check_mass_properties(F16_MASS, [1.0, 1.0, 5.0, 0.0])
    with pytest.raises(InvalidMassProperties, match="shape"):
        check_mass_properties(F16_MASS, [1.0, 1.0, 1.0])
    assert issubclass(InvalidMassProperties, ValueError)


def test_quaternion_from_euler_is_the_initial_attitude() -> None:
    state = flat_earth_initial_state(euler_rad=(0.1, -0.2, 2.5))
    np.testing.assert_allclose(state[6:10], quaternion_from_euler(0.1, -0.2, 2.5))
    np.testing.assert_allclose(euler_from_quaternion(state[6:10]), (0.1, -0.2, 2.5), atol=1e-14)
