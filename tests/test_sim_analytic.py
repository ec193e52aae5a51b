"""The assembled simulation step against analytic solutions and conservation laws.

A zero-aerodynamics, zero-thrust configuration of the F-16 vehicle goes through the full compiled
step (the same kernel as every run): free fall is a parabola, a roll about a principal axis keeps
its rate, an axisymmetric body with a product of inertia precesses at the Euler rate, and energy
and inertial angular momentum are conserved (with the engine rotor too).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from highalpha.dynamics.rotations import dcm_body_from_ned
from highalpha.fcs import layout as fcs_layout
from highalpha.sim import InitialCondition, f16, simulate
from highalpha.sim.vehicle import initial_state_from_flight

G = 32.174048556430444  # the flat Earth's default gravity (standard gravity), ft/s^2


@pytest.fixture(scope="module")
def inert():
    """The F-16 with no aerodynamic or propulsive force and no rotor (rigid body only)."""
    return f16().replace(aerodynamics=False, thrust=False, engine_momentum=0.0)


def start(
    vehicle,
    *,
    altitude=20_000.0,
    velocity=(600.0, 0.0, 0.0),
    euler=(0.0, 0.0, 0.0),
    rates=(0.0, 0.0, 0.0),
):
    state = initial_state_from_flight(
        vehicle,
        altitude_ft=altitude,
        velocity_body_ft_s=velocity,
        euler_rad=euler,
        body_rates_rad_s=rates,
        power_percent=0.0,
    )
    return InitialCondition(
        state, np.zeros(fcs_layout.N_PILOT_INPUTS), np.zeros(fcs_layout.N_ACTUATORS)
    )


def test_free_fall_is_a_parabola(inert) -> None:
    u0, w0 = 500.0, 30.0
    history = simulate(inert, start(inert, velocity=(u0, 0.0, w0)), duration=10.0, components=False)
    f = history.frame
    t = f["time"].to_numpy()
    # Level attitude is kept (no moment), so body axes stay aligned with NED.
    np.testing.assert_allclose(f["state.north_ft"], u0 * t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        f["state.down_ft"], -20_000.0 + w0 * t + 0.5 * G * t**2, rtol=0, atol=1e-8
    )
    np.testing.assert_allclose(f["w"], w0 + G * t, rtol=0, atol=1e-10)
    np.testing.assert_allclose(f["u"], u0, rtol=0, atol=1e-10)
    # An accelerometer in free fall reads zero; the sensor offset does not matter without rotation.
    assert np.abs(f[["ax", "ay", "az", "nz", "nz_sensor"]].to_numpy()).max() < 1e-12
    assert history.completed


def test_energy_is_conserved_in_free_flight(inert) -> None:
    vehicle = inert.replace(engine_momentum=160.0)
    history = simulate(
        vehicle,
        start(
            vehicle, velocity=(400.0, 50.0, -80.0), euler=(0.3, 0.2, 1.0), rates=(0.8, -0.3, 0.5)
        ),
        duration=10.0,
        components=False,
    )
    f = history.frame
    mass = vehicle.mass_slug
    inertia = vehicle.aircraft.mass.inertia_tensor()
    omega = f[["p", "q", "r"]].to_numpy()
    speed2 = (f[["u", "v", "w"]].to_numpy() ** 2).sum(axis=1)
    rotational = 0.5 * np.einsum("ki,ij,kj->k", omega, inertia, omega)
    energy = 0.5 * mass * speed2 + rotational + mass * G * f["altitude"].to_numpy()
    assert np.abs(energy / energy[0] - 1.0).max() < 1e-10
    # With the rotor (constant momentum about x) the body's own rotational energy is conserved too.
    assert np.abs(rotational / rotational[0] - 1.0).max() < 1e-10


def test_inertial_angular_momentum_is_conserved_with_rotor(inert) -> None:
    rotor = 160.0
    vehicle = inert.replace(engine_momentum=rotor)
    history = simulate(
        vehicle, start(vehicle, rates=(1.2, 0.4, -0.7)), duration=10.0, components=False
    )
    inertia = vehicle.aircraft.mass.inertia_tensor()
    states = history.states()
    momenta = []
    for row in states[::60]:
        body = inertia @ row[10:13] + np.array([rotor, 0.0, 0.0])
        momenta.append(dcm_body_from_ned(np.ascontiguousarray(row[6:10])).T @ body)
    momenta = np.array(momenta)
    assert np.abs(momenta - momenta[0]).max() < 1e-8 * np.linalg.norm(momenta[0])


def test_constant_rate_roll_about_a_principal_axis(inert) -> None:
    # With Ixz = 0, body x is principal: a pure roll stays a pure roll at constant rate.
    vehicle = inert.with_mass(ixz=0.0)
    p0 = 1.0
    history = simulate(
        vehicle,
        start(vehicle, velocity=(600.0, 0.0, 0.0), rates=(p0, 0.0, 0.0)),
        duration=6.0,
        components=False,
    )
    f = history.frame
    t = f["time"].to_numpy()
    np.testing.assert_allclose(f["p"], p0, rtol=0, atol=1e-12)
    assert np.abs(f[["q", "r"]].to_numpy()).max() < 1e-12
    phi = np.radians(f["phi"].to_numpy())
    wrapped = np.angle(np.exp(1j * (phi - p0 * t)))
    assert np.abs(wrapped).max() < 1e-9
    assert np.abs(f[["theta", "psi"]].to_numpy()).max() < 1e-9
    # The c.g. still falls along a parabola whatever the attitude.
    np.testing.assert_allclose(f["altitude"], 20_000.0 - 0.5 * G * t**2, rtol=0, atol=1e-7)
    np.testing.assert_allclose(f["state.north_ft"], 600.0 * t, rtol=0, atol=1e-8)


def test_torque_free_precession_with_a_product_of_inertia(inert) -> None:
    # Axisymmetric body (transverse A, axial C) whose symmetry axis is tilted by delta in the
    # body x-z plane: Ixx, Izz and Ixz follow from the rotation, and in the principal frame the
    # transverse rate rotates at lambda = (C - A)/A * w3 (Euler).
    a_t, c_ax, delta = 30_000.0, 45_000.0, 0.3
    s, c = math.sin(delta), math.cos(delta)
    ixx = a_t * c * c + c_ax * s * s
    izz = a_t * s * s + c_ax * c * c
    ixz = (a_t - c_ax) * s * c  # Ixz = integral x z dm = -J[0, 2]
    vehicle = inert.with_mass(ixx=ixx, iyy=a_t, izz=izz, ixz=ixz)
    rotation = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # principal -> body
    omega_principal = np.array([0.4, -0.2, 1.5])
    omega_body = rotation @ omega_principal
    history = simulate(
        vehicle, start(vehicle, rates=tuple(omega_body)), duration=8.0, components=False
    )
    f = history.frame
    t = f["time"].to_numpy()
    rate = (c_ax - a_t) / a_t * omega_principal[2]
    w1 = omega_principal[0] * np.cos(rate * t) - omega_principal[1] * np.sin(rate * t)
    w2 = omega_principal[0] * np.sin(rate * t) + omega_principal[1] * np.cos(rate * t)
    expected = (rotation @ np.stack([w1, w2, np.full_like(t, omega_principal[2])])).T
    np.testing.assert_allclose(f[["p", "q", "r"]].to_numpy(), expected, rtol=0, atol=1e-9)
    assert abs(ixz) > 4000.0  # a real product of inertia, not a principal-axis case


def test_general_body_rates_match_an_independent_integration(inert) -> None:
    # F-16 inertias (Ixz = 982) and the rotor: compare with scipy on J w' = -w x (J w + h).
    rotor = 160.0
    vehicle = inert.replace(engine_momentum=rotor)
    omega0 = np.array([2.0, 0.3, -0.4])
    history = simulate(vehicle, start(vehicle, rates=tuple(omega0)), duration=5.0, components=False)
    inertia = vehicle.aircraft.mass.inertia_tensor()
    inverse = np.linalg.inv(inertia)
    h = np.array([rotor, 0.0, 0.0])

    def euler(_, w):
        return inverse @ (-np.cross(w, inertia @ w + h))

    reference = solve_ivp(
        euler, (0.0, 5.0), omega0, rtol=1e-12, atol=1e-12, t_eval=history.time, method="DOP853"
    )
    np.testing.assert_allclose(
        history.frame[["p", "q", "r"]].to_numpy(), reference.y.T, rtol=0, atol=1e-8
    )
