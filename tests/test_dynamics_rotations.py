"""Attitude and flow-angle kinematics against independent constructions."""

from __future__ import annotations

import numpy as np
import pytest

from highalpha.dynamics.rotations import (
    body_velocity_from_wind,
    dcm_body_from_ned,
    dcm_body_from_wind,
    euler_from_dcm,
    euler_from_quaternion,
    euler_rates,
    quaternion_derivative_into,
    quaternion_from_euler,
    quaternion_multiply,
    quaternion_normalize,
    wind_angles,
)


def _elementary(axis: int, angle: float) -> np.ndarray:
    """Frame rotation (passive) about one axis: v_new = R v_old."""
    c, s = np.cos(angle), np.sin(angle)
    if axis == 0:
        return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
    if axis == 1:
        return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def _dcm_321(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body-from-NED DCM as the product of the three elementary frame rotations."""
    return _elementary(0, phi) @ _elementary(1, theta) @ _elementary(2, psi)


def _euler_samples(rng: np.random.Generator) -> np.ndarray:
    return np.column_stack(
        [
            rng.uniform(-np.pi, np.pi, 200),
            rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, 200),
            rng.uniform(-np.pi, np.pi, 200),
        ]
    )


def test_dcm_matches_product_of_elementary_rotations(rng: np.random.Generator) -> None:
    for phi, theta, psi in _euler_samples(rng):
        quaternion = quaternion_from_euler(phi, theta, psi)
        np.testing.assert_allclose(
            dcm_body_from_ned(quaternion), _dcm_321(phi, theta, psi), rtol=0, atol=2e-15
        )


def test_euler_quaternion_round_trip(rng: np.random.Generator) -> None:
    for phi, theta, psi in _euler_samples(rng):
        quaternion = quaternion_from_euler(phi, theta, psi)
        assert np.linalg.norm(quaternion) == pytest.approx(1.0, abs=1e-15)
        back = np.array(euler_from_quaternion(quaternion))
        np.testing.assert_allclose(back, [phi, theta, psi], rtol=0, atol=1e-9)
        back_dcm = np.array(euler_from_dcm(dcm_body_from_ned(quaternion)))
        np.testing.assert_allclose(back_dcm, [phi, theta, psi], rtol=0, atol=1e-9)


def test_quaternion_round_trip_through_euler_keeps_the_rotation(rng: np.random.Generator) -> None:
    quaternions = rng.normal(size=(200, 4))
    for raw in quaternions:
        quaternion = quaternion_normalize(raw)
        again = quaternion_from_euler(*euler_from_quaternion(quaternion))
        # q and -q are the same rotation.
        sign = np.sign(again @ quaternion)
        np.testing.assert_allclose(sign * again, quaternion, atol=1e-12)


def test_gimbal_lock_gives_a_valid_attitude() -> None:
    for theta in (np.pi / 2, -np.pi / 2):
        quaternion = quaternion_from_euler(0.3, theta, -0.2)
        phi, theta_back, psi = euler_from_quaternion(quaternion)
        assert np.all(np.isfinite([phi, theta_back, psi]))
        assert theta_back == pytest.approx(theta, abs=1e-7)
        # The recovered angles must describe the same rotation.
        np.testing.assert_allclose(
            _dcm_321(phi, theta_back, psi), dcm_body_from_ned(quaternion), atol=1e-7
        )


def test_dcm_normalises_a_non_unit_quaternion() -> None:
    quaternion = quaternion_from_euler(0.4, -0.3, 2.0)
    np.testing.assert_allclose(
        dcm_body_from_ned(1.7 * quaternion), dcm_body_from_ned(quaternion), atol=1e-15
    )


def test_quaternion_multiply_composes_body_rotations() -> None:
    # Yaw 30 deg, then a further pitch of 20 deg about the new y axis = Euler (0, 20, 30) deg.
    yaw = quaternion_from_euler(0.0, 0.0, np.radians(30.0))
    pitch = quaternion_from_euler(0.0, np.radians(20.0), 0.0)
    combined = quaternion_multiply(yaw, pitch)
    np.testing.assert_allclose(
        euler_from_quaternion(combined), [0.0, np.radians(20.0), np.radians(30.0)], atol=1e-15
    )


def test_quaternion_derivative_matches_constant_rate_rotation() -> None:
    # For a constant body rate w, q(t) = q0 (x) [cos(|w| t / 2), sin(|w| t / 2) w / |w|].
    q0 = quaternion_from_euler(0.2, -0.4, 1.1)
    rates = np.array([0.7, -0.3, 0.5])
    out = np.empty(4)
    quaternion_derivative_into(q0, *rates, 0.0, out)
    h = 1e-6
    magnitude = np.linalg.norm(rates)

    def q_at(t: float) -> np.ndarray:
        half = 0.5 * magnitude * t
        return quaternion_multiply(q0, np.r_[np.cos(half), np.sin(half) * rates / magnitude])

    finite_difference = (q_at(h) - q_at(-h)) / (2 * h)
    np.testing.assert_allclose(out, finite_difference, atol=1e-9)


def test_quaternion_norm_correction_pulls_back_to_unit_sphere() -> None:
    quaternion = 1.01 * quaternion_from_euler(0.1, 0.2, 0.3)
    out = np.empty(4)
    quaternion_derivative_into(quaternion, 0.3, -0.2, 0.1, 2.0, out)
    # d|q|^2/dt = 2 q . dq/dt = 2 k (1 - |q|^2) |q|^2 (the rate terms are tangential).
    norm2 = quaternion @ quaternion
    assert 2.0 * quaternion @ out == pytest.approx(2.0 * 2.0 * (1.0 - norm2) * norm2, rel=1e-12)


def test_euler_rates_match_finite_differences() -> None:
    phi, theta, psi = 0.5, 0.3, -1.0
    rates = np.array([0.2, -0.1, 0.4])
    h = 1e-6
    q0 = quaternion_from_euler(phi, theta, psi)
    magnitude = np.linalg.norm(rates)

    def angles(t: float) -> np.ndarray:
        half = 0.5 * magnitude * t
        quaternion = quaternion_multiply(q0, np.r_[np.cos(half), np.sin(half) * rates / magnitude])
        return np.array(euler_from_quaternion(quaternion))

    finite_difference = (angles(h) - angles(-h)) / (2 * h)
    np.testing.assert_allclose(euler_rates(phi, theta, *rates), finite_difference, atol=1e-8)


@pytest.mark.parametrize("alpha_deg", [-179.0, -120.0, -60.0, -10.0, 0.0, 25.0, 89.0, 91.0, 150.0])
@pytest.mark.parametrize("beta_deg", [-80.0, -20.0, 0.0, 5.0, 60.0])
def test_wind_angles_round_trip(alpha_deg: float, beta_deg: float) -> None:
    alpha, beta = np.radians(alpha_deg), np.radians(beta_deg)
    u, v, w = body_velocity_from_wind(500.0, alpha, beta)
    airspeed, alpha_back, beta_back = wind_angles(u, v, w)
    assert airspeed == pytest.approx(500.0, rel=1e-14)
    assert alpha_back == pytest.approx(alpha, abs=1e-12)
    assert beta_back == pytest.approx(beta, abs=1e-12)
    # The wind x axis, resolved in body axes, is the velocity direction.
    np.testing.assert_allclose(dcm_body_from_wind(alpha, beta)[:, 0] * 500.0, [u, v, w], atol=1e-10)


def test_wind_angles_definitions_and_zero_speed() -> None:
    airspeed, alpha, beta = wind_angles(100.0, 0.0, 100.0)
    assert (airspeed, alpha, beta) == pytest.approx((np.sqrt(2.0) * 100.0, np.pi / 4, 0.0))
    assert wind_angles(0.0, 0.0, 0.0) == (0.0, 0.0, 0.0)


def test_wind_to_body_dcm_is_a_rotation_and_matches_elementary_rotations() -> None:
    alpha, beta = np.radians(35.0), np.radians(-12.0)
    c_bw = dcm_body_from_wind(alpha, beta)
    np.testing.assert_allclose(c_bw @ c_bw.T, np.eye(3), atol=1e-15)
    # Wind from body: rotate by -alpha... Stevens and Lewis: C_wb = R3(beta) R2(-alpha).
    expected_c_wb = _elementary(2, beta) @ _elementary(1, -alpha)
    np.testing.assert_allclose(c_bw.T, expected_c_wb, atol=1e-15)
