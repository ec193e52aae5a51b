"""Extraction against analytic flight histories built from chosen coefficients.

The reference here is independent of the implementation: rigid-body kinematics in vector form
(``a_s = a_cg + omegadot x r + omega x (omega x r)``, ``M = J omegadot + omega x (J omega + h)``),
the thrust direction from rotation matrices, the vane readings from the local velocity vectors.
The extraction uses the scalar formulas of its docstring and the project's thrust function.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from highalpha.flight import FlightRecord
from highalpha.identification import COEFFICIENTS, Smoothing, extract_coefficients
from support.analytic_flight import (
    AIRCRAFT,
    CBAR,
    FORCE_COEFFICIENTS,
    HE,
    MASS,
    NOZZLE,
    SENSORS,
    B,
    S,
    cg_position,
    inertia,
    make_record,
    polynomial_rates,
    sinusoidal_rates,
    synthesise,
    thrust_vector,
)


def test_polynomial_rates_give_the_chosen_coefficients_to_1e9():
    time = 100.0 + 0.01 * np.arange(301)
    omega, omega_dot = polynomial_rates(time)
    channels, reference = synthesise(time, omega, omega_dot)
    record = make_record(channels)
    extraction = extract_coefficients(record, smoothing=Smoothing(window=5, polyorder=2))
    inner = slice(2, -2)
    assert extraction.valid[inner].all()
    assert not extraction.valid[:2].any() and not extraction.valid[-2:].any()
    for name in COEFFICIENTS:
        error = np.abs(extraction.coefficients[name][inner] - reference[name][inner])
        assert error.max() < 1e-9, (name, error.max())
    # The moments are not trivially small: the check is about real numbers.
    assert np.abs(reference["Cl"]).max() > 1e-3 and np.abs(reference["Cn"]).max() > 1e-3
    # Flow angles and airspeed moved from the vanes and the probe to the c.g. exactly.
    state = extraction.state
    assert np.abs(state.alpha[inner] - 38.0).max() < 1e-9
    assert np.abs(state.beta[inner] + 6.0).max() < 1e-9
    assert np.abs(state.V[inner] - 610.0).max() < 1e-8
    assert np.abs(state.qbar[inner] - 420.0).max() < 1e-8
    assert np.abs(extraction.terms["qdot"][inner] - omega_dot[inner, 1]).max() < 1e-10


def test_constant_coefficients_through_the_equations_of_motion():
    """Chosen constant moments integrated with a tight ODE solver: the rates are what the rigid
    body does; the differentiator is then not exact, but close (degree 4 over 7 samples)."""
    chosen = np.array([0.002, -0.004, 0.0015])
    qbar = 420.0
    J = inertia()
    h = np.array([HE, 0.0, 0.0])
    cg = cg_position()
    F_T = thrust_vector(14_500.0, -7.0, 4.0)
    torque = qbar * S * chosen * np.array([B, CBAR, B]) + np.cross(NOZZLE - cg, F_T)
    J_inv = np.linalg.inv(J)

    def rates_dot(_t, w):
        return J_inv @ (torque - np.cross(w, J @ w + h))

    time = np.arange(0.0, 2.0, 0.01)
    solution = solve_ivp(
        rates_dot,
        (0.0, 2.0),
        [0.2, -0.1, 0.15],
        method="DOP853",
        rtol=1e-13,
        atol=1e-13,
        t_eval=time,
    )
    omega = solution.y.T
    omega_dot = np.array([rates_dot(0.0, w) for w in omega])
    channels, reference = synthesise(time, omega, omega_dot, qbar=qbar)
    for k, name in enumerate(("Cl", "Cm", "Cn")):
        np.testing.assert_allclose(reference[name], chosen[k], rtol=1e-9)
    assert np.abs(omega[-1] - omega[0]).max() > 1.0  # the rates really change
    extraction = extract_coefficients(make_record(channels), smoothing=Smoothing(7, 4))
    inner = slice(3, -3)
    assert extraction.valid[inner].all()
    for k, name in enumerate(COEFFICIENTS):
        target = FORCE_COEFFICIENTS[k] if k < 3 else chosen[k - 3]
        error = np.abs(extraction.coefficients[name][inner] - target).max()
        assert error < 1e-8, (name, error)
    # The default SIDPAC window (5 samples, degree 2) is the same to its own truncation error.
    default = extract_coefficients(make_record(channels))
    assert np.nanmax(np.abs(default.coefficients["Cm"] - chosen[1])) < 1e-5


def test_sinusoidal_rates_give_the_chosen_coefficients_to_1e6():
    time = np.arange(0.0, 6.0, 0.01)
    omega, omega_dot, _ = sinusoidal_rates(time)
    channels, reference = synthesise(time, omega, omega_dot)
    extraction = extract_coefficients(make_record(channels), smoothing=Smoothing(7, 4))
    assert extraction.valid[3:-3].all()
    for name in COEFFICIENTS:
        error = np.nanmax(np.abs(extraction.coefficients[name] - reference[name]))
        assert error < 1e-6, (name, error)


def test_sidpac_differentiator_on_a_sinusoid_matches_its_frequency_response():
    """Window 5, degree 2: value weights (-3, 12, 17, 12, -3)/35, slope (-2, -1, 0, 1, 2)/(10 dt).
    On sin(w t) they give gains (17 + 24 cos x - 6 cos 2x)/35 and (2 sin x + 4 sin 2x)/(10 x),
    x = w dt, exactly: the extraction must reproduce that, not the true rates."""
    dt = 0.01
    time = np.arange(0.0, 4.0, dt)
    omega, omega_dot, omega_n = sinusoidal_rates(time)
    channels, _ = synthesise(time, omega, omega_dot)
    extraction = extract_coefficients(make_record(channels), smoothing=Smoothing(5, 2))
    x = omega_n * dt
    value_gain = (17 + 24 * np.cos(x) - 6 * np.cos(2 * x)) / 35
    slope_gain = (2 * np.sin(x) + 4 * np.sin(2 * x)) / (10 * x)
    inner = slice(2, -2)
    for k, (rate, derivative) in enumerate((("p", "pdot"), ("q", "qdot"), ("r", "rdot"))):
        np.testing.assert_allclose(
            getattr(extraction.state, rate)[inner], value_gain[k] * omega[inner, k], atol=1e-13
        )
        np.testing.assert_allclose(
            extraction.terms[derivative][inner], slope_gain[k] * omega_dot[inner, k], atol=1e-11
        )


def test_each_correction_matters():
    """Leaving out a term changes the answer well beyond the 1e-9 tolerance (the test can fail)."""
    time = 0.01 * np.arange(101)
    omega, omega_dot = polynomial_rates(time)
    channels, reference = synthesise(time, omega, omega_dot)
    inner = slice(2, -2)

    def worst(record, name):
        extraction = extract_coefficients(record)
        return np.abs(extraction.coefficients[name][inner] - reference[name][inner]).max()

    no_engine_momentum = FlightRecord.from_arrays(
        channels, sensors=SENSORS, constants={**MASS, "engine_momentum": 0.0}
    )
    assert worst(no_engine_momentum, "Cm") > 1e-5  # he r / (qbar S cbar), about 3e-5 here
    no_vectoring = make_record({**channels, "nozzle_yaw": np.zeros(time.size)})
    assert worst(no_vectoring, "CY") > 5e-3 and worst(no_vectoring, "Cn") > 1e-3
    accelerometer_at_cg = FlightRecord.from_arrays(
        channels,
        sensors={**SENSORS, "accelerometer": list(cg_position())},
        constants={**MASS, "engine_momentum": HE},
    )
    assert worst(accelerometer_at_cg, "CZ") > 1e-4
    no_ixz = FlightRecord.from_arrays(
        channels, sensors=SENSORS, constants={**MASS, "Ixz": 0.0, "engine_momentum": HE}
    )
    assert worst(no_ixz, "Cl") > 3e-5 and worst(no_ixz, "Cn") > 3e-5


def test_exact_vane_correction_against_the_linearised_formula():
    """At small alpha and beta the exact inversion agrees with the usual linear
    corrections alpha = alpha_v + (x_a q - y_a p)/V, beta = beta_v - (x_b r - z_b p)/V to second
    order; at alpha = 60 deg the linear alpha correction is off by the factor 1/cos(alpha)."""
    from highalpha.flight.airdata import flow_at_cg, flow_at_sensors

    arm_a = np.array([18.0, -0.8, 0.5])
    arm_b = np.array([17.5, 0.7, -0.4])
    p, q, r = np.array([0.05]), np.array([0.04]), np.array([-0.03])
    V = np.array([700.0])
    for alpha, beta, tolerance in ((0.5, 0.3, 2e-4), (60.0, 0.3, None)):
        alpha_v, beta_v, _ = flow_at_sensors(V, alpha, beta, p, q, r, arm_a, arm_b)
        _, alpha_cg, beta_cg, iterations = flow_at_cg(alpha_v, beta_v, V, p, q, r, arm_a, arm_b)
        assert iterations[0] > 0
        assert alpha_cg[0] == pytest.approx(alpha, abs=1e-11)
        assert beta_cg[0] == pytest.approx(beta, abs=1e-11)
        linear_alpha = alpha_v + np.degrees((arm_a[0] * q - arm_a[1] * p) / V)
        linear_beta = beta_v - np.degrees((arm_b[0] * r - arm_b[2] * p) / V)
        correction = alpha_v[0] - alpha
        if tolerance is not None:
            assert linear_alpha[0] == pytest.approx(alpha, abs=tolerance)
            assert linear_beta[0] == pytest.approx(beta, abs=tolerance)
        else:
            linear_correction = alpha_v[0] - linear_alpha[0]
            assert linear_correction / correction == pytest.approx(
                1 / np.cos(np.radians(alpha)), rel=0.02
            )


def test_thrust_from_the_engine_model_power_channel():
    """Without a thrust channel, the recorded power level goes through the engine tables at the
    recorded altitude and Mach; the thrust used equals F16Engine.thrust, and the coefficients
    equal the reference made with that thrust."""
    engine = AIRCRAFT.make_engine()
    time = 0.01 * np.arange(61)
    omega, omega_dot = polynomial_rates(time)
    altitude, mach, power = 15_000.0, 0.6, 72.0
    thrust = float(engine.thrust(power, altitude, mach))
    assert 10_000 < thrust < 25_000
    channels, reference = synthesise(time, omega, omega_dot, thrust=thrust)
    del channels["thrust"]
    channels["power"] = np.full(time.size, power)
    channels["altitude"] = np.full(time.size, altitude)
    channels["mach"] = np.full(time.size, mach)
    extraction = extract_coefficients(make_record(channels), engine=engine)
    inner = slice(2, -2)
    np.testing.assert_allclose(extraction.state.thrust, thrust, rtol=1e-14)
    for name in COEFFICIENTS:
        np.testing.assert_allclose(
            extraction.coefficients[name][inner], reference[name][inner], atol=1e-9
        )
    assert "engine model" in extraction.settings["thrust"]


def test_thrust_from_the_throttle_follows_the_power_lag():
    """A throttle step: the power level follows F16Engine.power_history (same RK4 power lag)."""
    from highalpha.aircraft import F16Engine

    engine = AIRCRAFT.make_engine()
    time = 0.02 * np.arange(200)
    throttle = np.where(time < 1.0, 0.5, 0.9)
    omega = np.zeros((time.size, 3))
    channels, _ = synthesise(time, omega, omega)
    del channels["thrust"]
    channels |= {
        "throttle": throttle,
        "altitude": np.full(time.size, 10_000.0),
        "mach": np.full(time.size, 0.5),
    }
    extraction = extract_coefficients(make_record(channels), engine=engine)
    power = F16Engine.power_history(F16Engine.commanded_power(0.5), throttle[:-1], 0.02)
    expected = engine.thrust(power, 10_000.0, 0.5)
    np.testing.assert_allclose(extraction.state.thrust, expected, rtol=1e-12)
    assert expected[-1] > expected[0] + 1_000.0  # the step spooled the engine up


def test_missing_engine_inputs_are_named():
    from highalpha.flight import MissingChannelError

    time = 0.01 * np.arange(20)
    omega = np.zeros((time.size, 3))
    channels, _ = synthesise(time, omega, omega)
    del channels["thrust"]
    with pytest.raises(MissingChannelError, match="no thrust channel, and no power or throttle"):
        extract_coefficients(make_record(channels))
    channels["power"] = np.full(time.size, 60.0)
    del channels["mach"]
    with pytest.raises(MissingChannelError, match="engine model needs altitude"):
        extract_coefficients(make_record(channels))


def test_thrust_terms_follow_the_aircraft_thrust_vectoring_convention():
    """The compiled loop's thrust force and moment equal thrust_forces_moments_array."""
    from highalpha.aircraft import thrust_forces_moments_array

    time = 0.01 * np.arange(40)
    omega, omega_dot = polynomial_rates(time)
    channels, _ = synthesise(time, omega, omega_dot)
    channels["nozzle_pitch"] = np.linspace(-15.0, 12.0, time.size)
    channels["nozzle_yaw"] = np.linspace(9.0, -11.0, time.size)
    channels["thrust"] = np.linspace(8_000.0, 21_000.0, time.size)
    channels["ram_drag"] = np.linspace(0.0, 900.0, time.size)
    extraction = extract_coefficients(make_record(channels))
    force, moment = thrust_forces_moments_array(
        channels["thrust"],
        channels["nozzle_pitch"],
        channels["nozzle_yaw"],
        NOZZLE,
        cg_position(),
        channels["ram_drag"],
    )
    for i, name in enumerate(("FTx", "FTy", "FTz")):
        np.testing.assert_allclose(extraction.terms[name], force[:, i], rtol=1e-13, atol=1e-9)
    for i, name in enumerate(("LT", "MT", "NT")):
        np.testing.assert_allclose(extraction.terms[name], moment[:, i], rtol=1e-13, atol=1e-8)


def test_mass_properties_as_channels_fuel_burn():
    """Weight, c.g. and inertias changing every sample (fuel burn, c.g. shift): the lever arms
    and inertias of each slice are used."""
    time = 0.01 * np.arange(61)
    omega, omega_dot = polynomial_rates(time)
    burn = np.linspace(0.0, 1.0, time.size)
    mass_history = {
        "weight": MASS["weight"] - 900.0 * burn,
        "xcg": MASS["xcg"] + 0.02 * burn,
        "ycg": MASS["ycg"] - 0.1 * burn,
        "zcg": MASS["zcg"] + 0.2 * burn,
        "Ixx": MASS["Ixx"] - 300.0 * burn,
        "Iyy": MASS["Iyy"] - 1500.0 * burn,
        "Izz": MASS["Izz"] - 1700.0 * burn,
        "Ixz": MASS["Ixz"] - 40.0 * burn,
    }
    per_slice = [
        synthesise(
            time[k : k + 1],
            omega[k : k + 1],
            omega_dot[k : k + 1],
            mass={name: values[k] for name, values in mass_history.items()},
        )
        for k in range(time.size)
    ]
    channels = {name: np.concatenate([c[name] for c, _ in per_slice]) for name in per_slice[0][0]}
    reference = {name: np.concatenate([r[name] for _, r in per_slice]) for name in COEFFICIENTS}
    record = FlightRecord.from_arrays(
        {**channels, **mass_history}, sensors=SENSORS, constants={"engine_momentum": HE}
    )
    extraction = extract_coefficients(record)
    inner = slice(2, -2)
    for name in COEFFICIENTS:
        np.testing.assert_allclose(
            extraction.coefficients[name][inner], reference[name][inner], atol=1e-9, err_msg=name
        )
    np.testing.assert_allclose(extraction.state.alpha[inner], 38.0, atol=1e-9)
    np.testing.assert_allclose(extraction.state.xcg, mass_history["xcg"])
