"""Analytic flight histories built from chosen coefficients (shared by the extraction tests).

The reference is independent of the implementation: rigid-body kinematics in vector form
(``a_s = a_cg + omegadot x r + omega x (omega x r)``, ``M = J omegadot + omega x (J omega + h)``),
the thrust direction from rotation matrices, the vane readings from the local velocity vectors.
"""

from __future__ import annotations

import math

import numpy as np

from highalpha.aircraft import load_aircraft
from highalpha.flight import FlightRecord

G0 = 9.80665 / 0.3048  # ft/s^2

# Chosen case: F-16 reference geometry, mass properties off nominal, sensors far from the c.g.
AIRCRAFT = load_aircraft("f16")
S = AIRCRAFT.geometry.wing_area
B = AIRCRAFT.geometry.span
CBAR = AIRCRAFT.geometry.mean_aerodynamic_chord
XREF = AIRCRAFT.geometry.moment_reference_xcg
NOZZLE = AIRCRAFT.nozzle.position_ft
MASS = {
    "weight": 23_400.0,
    "xcg": 0.31,
    "ycg": 0.05,
    "zcg": 0.4,
    "Ixx": 10_100.0,
    "Iyy": 57_200.0,
    "Izz": 64_900.0,
    "Ixz": 1_150.0,
}
HE = 160.0
SENSORS = {
    "unit": "ft",
    "reference": "aircraft",
    "accelerometer": [3.2, -0.6, 1.1],
    "alpha_vane": [21.0, -1.2, 0.4],
    "beta_vane": [20.5, 0.9, -0.3],
    "airspeed_probe": [23.0, 0.0, 0.2],
}
FORCE_COEFFICIENTS = np.array([-0.085, 0.042, -1.23])
SURFACES = {"dh": -4.0, "da": 2.5, "dr": -1.5}


def cg_position(mass=MASS):
    return np.array([(XREF - mass["xcg"]) * CBAR, mass["ycg"], mass["zcg"]])


def inertia(mass=MASS):
    return np.array(
        [
            [mass["Ixx"], 0.0, -mass["Ixz"]],
            [0.0, mass["Iyy"], 0.0],
            [-mass["Ixz"], 0.0, mass["Izz"]],
        ]
    )


def rotation_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def thrust_vector(thrust, dp_deg, dy_deg):
    """Thrust on the aircraft: e_x turned by dy about z, then dp about y (right-hand)."""
    return (
        thrust
        * rotation_y(math.radians(dp_deg))
        @ rotation_z(math.radians(dy_deg))
        @ np.array([1.0, 0.0, 0.0])
    )


def flow_vector(V, alpha_deg, beta_deg):
    a, b = np.radians(alpha_deg), np.radians(beta_deg)
    return np.stack([V * np.cos(a) * np.cos(b), V * np.sin(b), V * np.sin(a) * np.cos(b)], -1)


def synthesise(
    time,
    omega,
    omega_dot,
    *,
    qbar=420.0,
    V=610.0,
    alpha=38.0,
    beta=-6.0,
    thrust=14_500.0,
    dp=-7.0,
    dy=4.0,
    mass=MASS,
    force_coefficients=FORCE_COEFFICIENTS,
    sensors=SENSORS,
):
    """Channels of an ideal flight record and the reference coefficients per sample."""
    n = time.size
    m = mass["weight"] / G0
    cg = cg_position(mass)
    J = inertia(mass)
    h = np.array([HE, 0.0, 0.0])
    F_T = thrust_vector(thrust, dp, dy)
    M_T = np.cross(NOZZLE - cg, F_T)
    F_aero = qbar * S * force_coefficients
    specific_cg = (F_aero + F_T) / m
    arm = np.asarray(sensors["accelerometer"]) - cg
    acc = specific_cg + np.cross(omega_dot, arm) + np.cross(omega, np.cross(omega, arm))
    moments = omega_dot @ J.T + np.cross(omega, omega @ J.T + h) - M_T
    reference = {
        "CX": np.full(n, force_coefficients[0]),
        "CY": np.full(n, force_coefficients[1]),
        "CZ": np.full(n, force_coefficients[2]),
        "Cl": moments[:, 0] / (qbar * S * B),
        "Cm": moments[:, 1] / (qbar * S * CBAR),
        "Cn": moments[:, 2] / (qbar * S * B),
    }
    velocity = flow_vector(np.full(n, V), np.full(n, alpha), np.full(n, beta))

    def local(sensor):
        return velocity + np.cross(omega, np.asarray(sensors[sensor]) - cg)

    va, vb, vp = local("alpha_vane"), local("beta_vane"), local("airspeed_probe")
    speed_probe = np.linalg.norm(vp, axis=1)
    channels = {
        "time": time,
        "alpha_vane": np.degrees(np.arctan2(va[:, 2], va[:, 0])),
        "beta_vane": np.degrees(np.arcsin(vb[:, 1] / np.linalg.norm(vb, axis=1))),
        "V": speed_probe,
        # The record's qbar is what the probe sees: the extraction scales it to the c.g.
        "qbar": qbar * (speed_probe / V) ** 2,
        "mach": 0.6 * speed_probe / V,
        "p": omega[:, 0],
        "q": omega[:, 1],
        "r": omega[:, 2],
        "ax": acc[:, 0],
        "ay": acc[:, 1],
        "az": acc[:, 2],
        "thrust": np.full(n, thrust),
        "nozzle_pitch": np.full(n, dp),
        "nozzle_yaw": np.full(n, dy),
        **{k: np.full(n, v) for k, v in SURFACES.items()},
    }
    return channels, reference


def make_record(channels, mass=MASS, **kwargs):
    return FlightRecord.from_arrays(
        channels, sensors=SENSORS, constants={**mass, "engine_momentum": HE}, **kwargs
    )


def polynomial_rates(time):
    t = time - time[0]
    a0 = np.array([0.4, -0.15, 0.2])
    a1 = np.array([-0.6, 0.45, 0.3])
    a2 = np.array([0.35, -0.2, -0.25])
    omega = a0 + np.outer(t, a1) + np.outer(t**2, a2)
    omega_dot = a1 + np.outer(2 * t, a2)
    return omega, omega_dot


def sinusoidal_rates(time, frequency=0.5):
    amplitude = np.array([0.8, 0.3, 0.25])
    phase = np.array([0.3, 1.1, -0.7])
    omega_n = 2 * np.pi * frequency * np.array([1.0, 1.3, 0.7])
    argument = np.outer(time, omega_n) + phase
    return amplitude * np.sin(argument), amplitude * omega_n * np.cos(argument), omega_n
