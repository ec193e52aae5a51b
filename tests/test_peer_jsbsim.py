"""Peer check of the coefficient extraction against JSBSim's F-16 (peers.jsbsim_f16).

The reference is JSBSim itself: its aerodynamic forces and moments along a flight, and the
physical identities its outputs obey (rigid-body moment equation, c.g. transfer, thrust moment,
the pilot-acceleration formula). Skipped when the ``jsbsim`` package is not importable.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("jsbsim", reason="jsbsim is not installed (bench extra)")

from peers import jsbsim_f16 as peer

from highalpha.identification.extraction import COEFFICIENTS
from highalpha.jsbsim.flight import FlightError, JSBSimFlight
from highalpha.jsbsim.manoeuvres import ManoeuvreError


@pytest.fixture(scope="module")
def results() -> dict[str, peer.CaseResult]:
    """Every peer case flown, recorded, extracted and compared once."""
    return {name: peer.run_case(case) for name, case in peer.CASES.items()}


@pytest.fixture(scope="module")
def flight(results) -> JSBSimFlight:
    return results["h10k_v300"].flight


def _vectors(flight: JSBSimFlight, pattern: str, axes: str) -> np.ndarray:
    return np.stack([flight.data[pattern.format(a)] for a in axes], axis=1)


@pytest.mark.peer
@pytest.mark.slow
@pytest.mark.parametrize("name", list(peer.CASES))
@pytest.mark.parametrize("about", ["cg", "aero_rp"])
def test_extraction_within_one_percent_of_range(results, name, about):
    """RMS(extracted - JSBSim) <= 1% of JSBSim's range for all six coefficients, both points."""
    errors = results[name].errors[about]
    for coefficient in COEFFICIENTS:
        error = errors[coefficient]
        assert error.samples > 1900
        assert error.range > 1e-3, f"{coefficient} barely moves in {name}"
        assert error.ratio <= 0.01, f"{name} {coefficient} about {about}: {error}"
    # Forces carry no differentiation: they match far better than the target.
    for coefficient in ("CX", "CZ"):
        assert errors[coefficient].ratio < 2e-4


@pytest.mark.peer
@pytest.mark.slow
def test_air_data_recovered_at_the_cg(results):
    """Boom vanes and probe (25 ft ahead of the AERORP) inverted back to JSBSim's c.g. values."""
    for result in results.values():
        assert result.airdata["alpha_deg"] < 1e-3
        assert result.airdata["beta_deg"] < 1e-3
        assert result.airdata["V_fps"] < 1e-3


@pytest.mark.peer
@pytest.mark.slow
def test_moment_equation_fixes_the_ixz_sign(flight):
    """J omegadot + omega x J omega = M_total to round-off with Ixz = -inertia/ixz-slugs_ft2."""
    omega = _vectors(flight, "velocities/{}i-rad_sec", "pqr")
    omega_dot = _vectors(flight, "accelerations/{}idot-rad_sec2", "pqr")
    moment = _vectors(flight, "moments/{}-total-lbsft", "lmn")
    d = flight.data
    for sign, should_fit in ((1.0, True), (-1.0, False)):
        ixz = -sign * d["inertia/ixz-slugs_ft2"]
        zero = np.zeros_like(ixz)
        tensor = np.stack(
            [
                np.stack([d["inertia/ixx-slugs_ft2"], zero, -ixz], axis=1),
                np.stack([zero, d["inertia/iyy-slugs_ft2"], zero], axis=1),
                np.stack([-ixz, zero, d["inertia/izz-slugs_ft2"]], axis=1),
            ],
            axis=1,
        )
        left = np.einsum("kij,kj->ki", tensor, omega_dot) + np.cross(
            omega, np.einsum("kij,kj->ki", tensor, omega)
        )
        residual = np.abs(left - moment).max() / np.abs(moment).max()
        assert (residual < 1e-10) == should_fit, (sign, residual)


@pytest.mark.peer
@pytest.mark.slow
def test_jsbsim_pilot_acceleration_is_one_step_late(flight):
    """JSBSim's a-pilot = previous step's F/m and omegadot with this step's rates and arm.

    The record's eye-point accelerometer is the same formula at the sample instant; JSBSim's
    property as it is differs from it by several ft/s^2 in the doublets.
    """
    d = flight.data
    force = _vectors(flight, "forces/fb{}-total-lbs", "xyz") / d["inertia/mass-slugs"][:, None]
    omega = _vectors(flight, "velocities/{}i-rad_sec", "pqr")
    omega_dot = _vectors(flight, "accelerations/{}idot-rad_sec2", "pqr")
    arm = flight.layout.body_from_rp(flight.layout.eyepoint_in)[None, :] - flight.cg_ft
    a_pilot = _vectors(flight, "accelerations/a-pilot-{}-ft_sec2", "xyz")
    lagged = (
        force[:-1]
        + np.cross(omega_dot[:-1], arm[1:])
        + np.cross(omega[1:], np.cross(omega[1:], arm[1:]))
    )
    np.testing.assert_allclose(a_pilot[1:], lagged, rtol=0, atol=1e-9)
    instant = peer.eyepoint_specific_force(flight)
    assert np.abs(instant - a_pilot).max() > 0.5


@pytest.mark.peer
@pytest.mark.slow
def test_cg_moments_transfer_to_the_aero_reference_point(flight):
    """JSBSim's c.g. moments moved to the AERORP by the full vector transfer equal its sums of
    aero/coefficient/* (this pins the frames and points); the x-only transfer does not."""
    at_cg = peer.reference_coefficients(flight, "cg")
    at_rp = peer.reference_coefficients(flight, "aero_rp")
    layout = flight.layout
    moved = peer.transfer_moments(at_cg, flight.cg_ft, layout.span, layout.chord)
    for name in ("Cl", "Cm", "Cn"):
        np.testing.assert_allclose(moved[name], at_rp[name], rtol=0, atol=1e-12)
    # c.g. 2.4 in ahead of and 7.5 in below the AERORP (JSBSim's mass balance with pilot, fuel)
    cg = flight.cg_ft[0] * 12.0
    assert cg[0] == pytest.approx(2.39, abs=0.05)
    assert cg[2] == pytest.approx(7.47, abs=0.05)
    x_only = peer.x_only_transfer_error(flight)
    assert x_only["x_only_Cm"] > 0.02
    assert x_only["full_Cm"] < 1e-10


@pytest.mark.peer
@pytest.mark.slow
def test_thrust_force_and_moment_match_jsbsim(results):
    """The extraction's thrust terms (JSBSim's thruster in the AircraftData) = JSBSim's prop."""
    result = results["h10k_v300"]
    d = result.flight.data
    terms = result.extraction.terms
    np.testing.assert_allclose(terms["FTx"], d["forces/fbx-prop-lbs"], rtol=1e-12)
    assert np.abs(d["forces/fby-prop-lbs"]).max() == 0.0
    assert np.abs(d["forces/fbz-prop-lbs"]).max() == 0.0
    for term, name in (("LT", "l"), ("MT", "m"), ("NT", "n")):
        np.testing.assert_allclose(terms[term], d[f"moments/{name}-prop-lbsft"], atol=1e-8)
    # The thrust line passes 3.6 in above the c.g.: a nose-down moment of about T * 0.3 ft.
    assert d["moments/m-prop-lbsft"][0] == pytest.approx(
        -0.2979 * d["forces/fbx-prop-lbs"][0], 1e-3
    )


@pytest.mark.peer
@pytest.mark.slow
def test_surfaces_are_what_the_tables_read(results):
    """CYDa and CYdr are constants times the surface: the record's da, dr reproduce them, the
    aileron after its 0.3 s actuator does not (the tables read it before)."""
    result = results["h10k_v300"]
    d = result.flight.data
    scale = d["aero/qbar-psf"] * result.flight.layout.wing_area
    da = np.radians(result.record.get("da"))
    dr = np.radians(result.record.get("dr"))
    np.testing.assert_allclose(d["aero/coefficient/CYDa"], scale * -0.0226 * -da, atol=1e-9)
    np.testing.assert_allclose(d["aero/coefficient/CYdr"], scale * 0.0860 * dr, atol=1e-9)
    after_actuator = 0.375 * d["fcs/left-aileron-pos-norm"]
    assert np.abs(scale * -0.0226 * after_actuator - d["aero/coefficient/CYDa"]).max() > 1.0


@pytest.mark.peer
@pytest.mark.slow
def test_mass_properties_follow_fuel_burn(results):
    """The record's weight falls by JSBSim's fuel burnt; inertias and c.g. are per step.

    JSBSim's MassBalance runs before Propulsion, so its mass (the one its equations of motion
    use, and the record's) trails the tank contents by one step.
    """
    result = results["h10k_alpha19"]
    d = result.flight.data
    weight = result.record.get("weight")
    fuel = d["propulsion/total-fuel-lbs"]
    assert fuel[0] - fuel[-1] > 5.0
    np.testing.assert_allclose(weight[0] - weight[1:], fuel[0] - fuel[:-1], atol=1e-6)
    assert np.ptp(result.record.get("Ixx")) > 1.0
    assert np.ptp(result.record.get("xcg")) > 0.0


@pytest.mark.peer
@pytest.mark.slow
@pytest.mark.parametrize(
    ("diagnostic", "coefficient"),
    [
        ("jsbsim_a_pilot", "CY"),
        ("euler_rates", "CY"),
        ("ixz_property_sign", "Cn"),
        ("moments_about_aero_rp", "Cm"),
        ("thrust_on_reference_line", "Cm"),
        ("thrust_left_out", "CX"),
        ("aileron_step", "CY"),
    ],
)
def test_the_check_catches_mistakes(diagnostic, coefficient):
    """Each mistake or peer artefact pushes a coefficient past the 1% target, or is refused."""
    result = peer.run_diagnostic(diagnostic)
    if diagnostic == "aileron_step":
        # One-sample steps move faster than any actuator: the plausibility check invalidates
        # the slices they touch instead of letting the artefact into the coefficients.
        implausible = result.extraction.settings["implausible"]
        assert implausible["samples"].get("da", 0) > 0 and implausible["slices_invalidated"] > 0
        return
    assert result.errors["cg"][coefficient].ratio > 0.01


@pytest.mark.peer
@pytest.mark.slow
def test_residual_error_sits_at_actuator_corners(results):
    """Most of the residual moment error is within 3 samples of an FCS rate-limit/clip corner."""
    for result in results.values():
        share = peer.corner_share(result)
        assert share["slices"] < 0.1
        for coefficient in ("CY", "Cl", "Cn"):
            assert share[coefficient] > 0.9


@pytest.mark.peer
@pytest.mark.slow
def test_bad_requests_are_one_line_errors():
    with pytest.raises(peer.PeerError, match="unknown case"):
        peer.run_case("h99k")
    with pytest.raises(FlightError, match="accelerometer"):
        peer.RecordOptions(accelerometer="wing tip")
    with pytest.raises(FlightError, match="rotational_integrator"):
        peer.CASES["h10k_v300"].with_changes(rotational_integrator="rk45")
    with pytest.raises(ManoeuvreError, match="ramp_s"):
        peer.Doublet("fcs/aileron-cmd-norm", 1.0, 0.5, 0.1, ramp_s=0.6)
