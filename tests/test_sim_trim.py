"""Trim: residuals, published F-16 trims, turns and sideslips, holding, no-trim errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from highalpha.sim import TrimError, f16, simulate, trim, trim_sideslip, trim_turn

KT = 6076.115485564304 / 3600.0
# Stevens, Lewis and Johnson, "Aircraft Control and Simulation", 3rd ed., Table 3.6-2: F-16 trim
# at sea level, xcg = 0.35, wings level: (V ft/s, throttle, alpha deg, elevator deg). Their model
# is the low-fidelity F-16 (no LEF, tables to alpha 45 deg); ours is TP-1538 with the scheduled
# LEF, so agreement within a degree of alpha and a few percent of throttle is what two honest
# models of the same aircraft give (a unit or sign slip would be far outside it).
STEVENS_LEWIS_TABLE_3_6_2 = (
    (150.0, 0.619, 34.6, 0.173),
    (200.0, 0.287, 19.7, 0.723),
    (300.0, 0.122, 8.49, -0.591),
    (400.0, 0.108, 4.16, -0.591),
    (500.0, 0.137, 2.14, -0.756),
    (600.0, 0.200, 1.04, -0.846),
    (800.0, 0.378, -0.045, -0.943),
)


@pytest.fixture(scope="module")
def vehicle():
    return f16()


@pytest.fixture(scope="module")
def cruise(vehicle):
    """10,000 ft, 400 KTAS, wings level."""
    return trim(vehicle, 10_000.0, 400.0 * KT)


def test_level_trim_residuals_and_consistency(cruise) -> None:
    assert cruise.kind == "level"
    assert cruise.max_residual < 1e-9
    assert abs(cruise.theta_deg - cruise.alpha_deg) < 1e-9  # gamma = 0, wings level
    assert cruise.phi_deg == 0.0
    # lift balances weight: nz = cos(theta) minus the thrust's share along -z (none here)
    assert cruise.nz_g == pytest.approx(math.cos(math.radians(cruise.theta_deg)), abs=1e-9)
    # LEF on its TP-1538 schedule: 1.38 alpha - 9.05 qbar/ps + 1.45
    lef = 1.38 * cruise.alpha_deg - 9.05 * cruise.qbar_psf / cruise.record["ps"] + 1.45
    assert cruise.surfaces["dlef"] == pytest.approx(min(max(lef, 0.0), 25.0), abs=1e-9)
    assert cruise.vtas_kt == pytest.approx(400.0, abs=1e-9)
    # the report's trim at this condition (recorded in the final report): small alpha, idle-ish
    assert 0.5 < cruise.alpha_deg < 2.5 and 0.1 < cruise.throttle < 0.4


@pytest.mark.parametrize(("speed", "throttle", "alpha", "elevator"), STEVENS_LEWIS_TABLE_3_6_2)
def test_trim_against_stevens_and_lewis(vehicle, speed, throttle, alpha, elevator) -> None:
    result = trim(vehicle, 0.0, speed)
    assert result.max_residual < 1e-8
    assert result.alpha_deg == pytest.approx(alpha, abs=1.5)
    assert result.throttle == pytest.approx(throttle, abs=0.03)
    assert result.surfaces["dh"] == pytest.approx(elevator, abs=0.5)


def test_coordinated_turn(vehicle) -> None:
    rate = 5.0
    turn = trim_turn(vehicle, 10_000.0, 400.0 * KT, turn_rate_deg_s=rate)
    assert turn.kind == "turn"
    assert turn.max_residual < 1e-9
    assert abs(turn.ny_g) < 1e-12  # ball centred
    # level-turn kinematics: tan(bank) = V psi_dot / g (the bank of the lift, wind axes ~ body)
    v, psi_dot = turn.airspeed_ft_s, math.radians(rate)
    assert math.degrees(math.atan(v * psi_dot / 32.174)) == pytest.approx(turn.phi_deg, abs=0.3)
    p, q, r = turn.rates_rad_s
    assert math.hypot(p, q, r) == pytest.approx(psi_dot, rel=1e-12)
    # flown for 10 s the heading turns at the trimmed rate with the FCS holding everything
    history = simulate(vehicle, turn, duration=10.0, record_every=12, components=False)
    heading = np.unwrap(np.radians(history["psi"]))
    assert math.degrees(heading[-1] - heading[0]) == pytest.approx(50.0, abs=0.05)
    assert np.ptp(history["alpha"]) < 1e-6 and np.ptp(history["nz"]) < 1e-6


def test_load_factor_turn(vehicle) -> None:
    turn = trim_turn(vehicle, 10_000.0, 400.0 * KT, load_factor=3.0)
    expected = math.degrees(32.174048556 * math.sqrt(8.0) / turn.airspeed_ft_s)
    assert turn.turn_rate_deg_s == pytest.approx(expected, rel=1e-9)
    assert turn.nz_g == pytest.approx(3.0, abs=0.05)


def test_steady_sideslip(vehicle) -> None:
    slip = trim_sideslip(vehicle, 10_000.0, 400.0 * KT, beta_deg=3.0)
    assert slip.kind == "sideslip"
    assert slip.beta_deg == 3.0 and slip.max_residual < 1e-9
    # right sideslip (wind from the right) is held with left-yaw rudder (dr > 0) and a bank
    # into the wind (right wing down): TP-1538 signs
    assert slip.surfaces["dr"] > 1.0 and slip.phi_deg > 1.0
    history = simulate(vehicle, slip, duration=10.0, record_every=12, components=False)
    assert np.abs(history["beta"] - 3.0).max() < 1e-6
    # steady heading: the velocity keeps its direction
    assert np.ptp(history["psi"]) < 1e-6


@pytest.mark.parametrize("fcs_on", [True, False])
def test_trimmed_start_holds_for_30_seconds(vehicle, cruise, fcs_on) -> None:
    run_vehicle = vehicle if fcs_on else vehicle.with_fcs(fcs_on=False)
    history = simulate(run_vehicle, cruise, duration=30.0, components=False)
    f = history.frame
    drift = {
        c: float(np.ptp(f[c]))
        for c in ("alpha", "beta", "V", "altitude", "theta", "phi", "dh", "nz", "power")
    }
    assert drift["alpha"] < 1e-9 and drift["theta"] < 1e-9 and drift["beta"] < 1e-9
    assert drift["V"] < 1e-9 and drift["altitude"] < 1e-6 and drift["phi"] < 1e-9
    assert drift["dh"] < 1e-9 and drift["power"] < 1e-9


def test_fcs_cannot_hold_alpha_above_the_limiter(vehicle) -> None:
    slow = trim(vehicle, 0.0, 150.0)  # alpha about 33 deg: beyond the 1-g limiter equilibrium
    with pytest.raises(TrimError, match="g command"):
        slow.initial_condition(1.0 / 120.0)
    # the FCS off holds it (the surfaces stay where the trim puts them)
    off = vehicle.with_fcs(fcs_on=False)
    history = simulate(off, slow, duration=2.0, components=False)
    assert np.ptp(history["alpha"]) < 1e-6


def test_no_trim_errors(vehicle) -> None:
    with pytest.raises(TrimError, match="out of thrust"):
        trim(vehicle, 45_000.0, 400.0)
    with pytest.raises(TrimError, match=r"not enough lift|alpha at its"):
        trim(vehicle, 0.0, 100.0)
    with pytest.raises(TrimError, match="airspeed must be positive"):
        trim(vehicle, 0.0, -5.0)
    with pytest.raises(TrimError, match="altitude"):
        trim(vehicle, 400_000.0, 500.0)
    with pytest.raises(TrimError, match="turn_rate_deg_s or load_factor"):
        trim_turn(vehicle, 10_000.0, 600.0)
    assert issubclass(TrimError, ValueError)
