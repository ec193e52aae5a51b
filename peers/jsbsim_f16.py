"""Peer check of the coefficient extraction against JSBSim's F-16 (``jsbsim`` package, f16.xml).

JSBSim is flown (trim, then pitch, roll and yaw doublets through its FCS), recorded as a flight
test, run through :func:`highalpha.identification.extract_coefficients` with an
:class:`~highalpha.aircraft.AircraftData` built for JSBSim's geometry
(:func:`jsbsim_f16_aircraft`), and the six extracted body-axis coefficients are compared with
JSBSim's own aerodynamic forces and moments. Needs ``jsbsim`` (the ``bench`` extra).

What is flown (:data:`CASES`; 120 Hz, 17 s, JSBSim's F100 at trim throttle, 3000 lb fuel)
------------------------------------------------------------------------------------------
- ``h10k_v300``: 10,000 ft, 300 kt true (M 0.47), trim alpha 3.2 deg (alpha 1.6..4.9 deg,
  p to 38 deg/s, beta to 2.1 deg, nz -0.5..3.1).
- ``h10k_v450``: 10,000 ft, 450 kt true (M 0.70), trim alpha 0.5 deg (alpha -0.5..1.6 deg,
  p to 43 deg/s).
- ``h10k_alpha19``: 10,000 ft, 140 kt true (M 0.22), trim alpha 19 deg (alpha 17.9..20.2 deg,
  beta +-3.2 deg, p to 22 deg/s; LEF at its 25 deg setting, flaperons 20 deg down).

Each has smoothstep-ramped (0.2 s) doublets on ``fcs/elevator-cmd-norm``, ``aileron-cmd-norm``
and ``rudder-cmd-norm``, 3 s apart, sized to keep alpha on one side of the discrete LEF
thresholds (5 and 15 deg).

What is recorded (:func:`peer_record`, which is :func:`highalpha.jsbsim.record.flight_record`)
---------------------------------------------------------------------------------------------
Gyros = JSBSim's inertial body rates ``velocities/{p,q,r}i-rad_sec``; accelerometer at the eye
point (``metrics/eyepoint``, 12.0 ft ahead of and 2.8 ft above the c.g.); alpha and beta vanes
and the airspeed probe at the radome tip (24.8 ft ahead of the AERORP), computed from JSBSim's
c.g. air velocity plus ``omega x r``; qbar and Mach at the probe; surfaces as the aero tables
read them; ``forces/fbx-prop-lbs`` along body x at the thruster; weight, c.g. and
inertias every step; engine angular momentum zero. Positions are in the highalpha aircraft frame
with its origin at JSBSim's AERORP (structural ``d`` in inches -> body ``(-dx, dy, -dz) / 12``
ft), the AERORP placed at :data:`MOMENT_REFERENCE_XCG` = 0.35 cbar so that
``xcg = 0.35 + (x_cg - x_rp) / (12 cbar)``; S = 300 ft^2, b = 30 ft, cbar = 11.32 ft.

What is compared
----------------
Forces ``forces/fb{x,y,z}-aero-lbs`` over ``qbar S`` (``qbar = aero/qbar-psf``). Moments at two
points: (1) **the flight c.g.** (moving with fuel burn): JSBSim's ``moments/{l,m,n}-aero-lbsft``
against the extraction as it comes; (2) **JSBSim's AERORP** (structural -189.5, 0, 3.9 in): the
sums of the ``aero/coefficient/*`` functions of f16.xml's ROLL, PITCH and YAW axes against the
extraction moved with the full vector transfer ``M_rp = M_cg + (r_cg - r_rp) x F``
(:func:`transfer_moments`). The same transfer moves JSBSim's c.g. moments onto its AERORP sums
to 1e-15 of their range, which pins the frames and points. Over the valid slices (all but the
two at each end), RMS error / range of JSBSim's coefficient:

============  ======  ======  ======  ======  ======  ======
case          CX      CY      CZ      Cl      Cm      Cn
============  ======  ======  ======  ======  ======  ======
h10k_v300     0.002%  0.110%  0.001%  0.024%  0.017%  0.218%
h10k_v450     0.001%  0.137%  0.001%  0.025%  0.028%  0.247%
h10k_alpha19  0.006%  0.027%  0.003%  0.015%  0.035%  0.101%
============  ======  ======  ======  ======  ======  ======

(about the AERORP within 0.003 % of these). Air data inverted to the c.g.: alpha and beta within
1.3e-4 deg RMS, V within 5e-6 ft/s.

Findings (each measured by a :data:`DIAGNOSTICS` entry on ``h10k_v300``; RMS/range)
---------------------------------------------------------------------------------
1. **JSBSim's pilot accelerations are one step late.** ``accelerations/a-pilot-*`` are
   FGAuxiliary's ``F/m + omegadot x r + omega x (omega x r)``, but Auxiliary runs before
   Accelerations, so ``F/m`` and ``omegadot`` are the previous step's (the test holds this to
   1e-9 ft/s^2). Taken as the accelerometer: CY 2.2 %, CX 0.54 %, CZ 0.49 %. Correction: the
   eye-point specific force at the sample instant from ``forces/fb*-total-lbs`` / mass and the
   same transport terms (:func:`eyepoint_specific_force`). Everything else JSBSim outputs after
   ``run()`` describes one instant (Propagate runs first, every model after it).
2. **JSBSim's default body-rate integrator is rectangular Euler**: ``p[k+1] = p[k] + dt
   pdot[k]``, so the sampled rates are piecewise linear and a centred derivative at ``k`` is
   ``(pdot[k] + pdot[k-1]) / 2``, half a step late (measured: the extraction's pdot matches
   that mean, not pdot[k]). Cost: Cl 0.26 %, Cm 0.27 %, Cn 0.50 %, CY 1.15 % (through the
   eye-point lever arm); JSBSim's "trapezoidal" is a full step late (CY 2.3 %). The cases use
   Adams-Bashforth 2 (``3 pdot[k] - pdot[k-1]``, centred on ``k + 1/2``; JSBSim's default for
   the translational rates), under which the sampled rates are those of a smooth motion; AB3
   is slightly worse than AB2 near actuator corners (Cn 0.24 %).
3. **Ixz sign.** ``inertia/ixz-slugs_ft2`` (-1059.9 at trim; f16.xml gives -982 with
   ``negated_crossproduct_inertia``) is the tensor element, minus the ``integral x z dm`` the
   extraction takes; ``J omegadot + omega x J omega = M_total`` closes to round-off only with
   ``Ixz = -property``. With the property as is: Cn 9.5 %, Cm 0.56 %.
4. **Reference point.** JSBSim's flying c.g. (pilot and 3000 lb fuel) is 2.39 in ahead of and
   7.47 in below the AERORP. Comparing the c.g. moments with the AERORP sums untransferred: Cm
   8.9 %, Cn 0.82 %, Cl 0.37 %. The x-only transfer ``Cm_cg = Cm + CZ (xref -
   xcg)`` leaves 2.9-13 % of the Cm range (the ``zcg CX / cbar`` term) and 0.4-0.9 % of Cl;
   only the full vector transfer agrees. f16.xml's mass-balance ``CG`` (-193, 0, -5.1 in) is
   the empty-weight c.g.; recording it instead of ``inertia/cg-*``: CY 1.5 % (accelerometer
   lever arm), Cm 0.74 %.
5. **Thrust line.** The direct thruster sits at structural (0, 0, 0) along body x: 15.79 ft aft
   of and 0.325 ft below the AERORP, 3.6 in above the c.g. (nose-down ``T x 0.30 ft``). The
   extraction's thrust terms reproduce ``moments/*-prop-lbsft`` to 1e-8 lbf ft. With the thrust
   point on the AERORP waterline: Cm 1.9 %; thrust left out: CX 20 %, Cm 1.7 %.
6. **Engine angular momentum.** JSBSim's turbine/direct thruster has none (the moment equation
   closes without it). TP-1538's 160 slug ft^2/s would change Cm by under 1e-5 at these yaw
   rates: invisible here, but the aircraft data must say 0 (the extraction's default is the
   aircraft's).
7. **Fuel burn.** 10-19 lb in 17 s, c.g. moves 0.01-0.02 in, Ixx by 10-18 slug ft^2. Held at
   the first sample: CZ 0.009 % (from 0.001 %). JSBSim's mass trails its tank contents by one
   step (MassBalance runs before Propulsion); it is the mass its equations of motion use, so the
   record takes ``inertia/mass-slugs`` (weight = mass g0) and ``inertia/*`` as they are.
8. **Actuator timing.** The aero tables read ``fcs/aileron-pos-rad`` before the 0.3 s aileron
   actuator (the test reproduces ``aero/coefficient/CYDa`` exactly from it, and not from the
   post-actuator position), so a stepped aileron command steps the rolling moment within one
   sample, which no differentiator follows: one-sample ramps on the roll doublet give CY 4.9 %,
   Cn 1.0 %, Cl 0.85 %; the cases ramp every input over 0.2 s, as a pilot does. The surfaces do
   not enter the extraction; they are recorded as the tables read them for the state (signs:
   dh and dr as JSBSim, da = -``aileron-pos-rad``, since JSBSim's positive aileron rolls
   right).
9. **Discrete leading-edge flap.** ``fcs/lef-pos-rad`` jumps 0 <-> 15 deg as alpha crosses
   5 deg; with alpha across it (a larger pitch doublet) the errors barely change (CX 0.005 %,
   CZ 0.004 %, moments as before): the LEF enters only lift and drag in f16.xml, and acts on
   the c.g. moments only through the 2.4 and 7.5 in arms.
10. **What is left** is the FCS's corners: the kinematic actuators' rate limits and the PID
    clips switching on or off put kinks (near-steps) in the moment histories. The 7 % of slices
    within 3 samples of a surface second difference above 1e-3 rad (:func:`corner_share`) carry
    99-100 % of the mean-square error of CY, Cl and Cn (31-92 % of CX, CZ, Cm). The residual
    falls with the sample rate (h10k_v300 Cn 0.25 % at 100 Hz, 0.22 % at 120 Hz, 0.14 % at
    240 Hz) and grows with a wider differentiator (window 7: CY 0.31 %, window 9: 0.57 %).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from highalpha.aero.axes import transfer_moments
from highalpha.aircraft import (
    AircraftData,
    EngineInstallation,
    MassProperties,
    NozzleLimits,
    ReferenceGeometry,
    ThrustVectoringNozzle,
)
from highalpha.flight.record import FlightRecord
from highalpha.identification.differentiation import Smoothing
from highalpha.identification.extraction import COEFFICIENTS, Extraction, extract_coefficients
from highalpha.jsbsim.flight import ROTATIONAL_INTEGRATORS, FlightCase, JSBSimFlight, JSBSimLayout
from highalpha.jsbsim.flight import fly as fly_jsbsim
from highalpha.jsbsim.manoeuvres import Doublet
from highalpha.jsbsim.package import JSBSimUnavailableError, import_jsbsim
from highalpha.jsbsim.record import (
    RecordOptions,
    SurfaceMap,
    eyepoint_specific_force,
    flight_record,
    reference_coefficients,
)
from highalpha.jsbsim.record import mass_properties_at as jsbsim_mass_properties

__all__ = [
    "CASES",
    "DEFAULT_OPTIONS",
    "DIAGNOSTICS",
    "F16_SURFACES",
    "MOMENT_REFERENCE_XCG",
    "ROTATIONAL_INTEGRATORS",
    "CaseResult",
    "CoefficientError",
    "Diagnostic",
    "Doublet",
    "JSBSimUnavailableError",
    "PeerError",
    "compare_coefficients",
    "corner_share",
    "extracted_about_rp",
    "eyepoint_specific_force",
    "fly",
    "import_jsbsim",
    "jsbsim_f16_aircraft",
    "mass_properties_at",
    "peer_record",
    "reference_coefficients",
    "run_case",
    "run_diagnostic",
    "transfer_moments",
    "x_only_transfer_error",
]

#: Position given to JSBSim's aerodynamic reference point (AERORP) on the MAC, fraction of cbar
#: aft of its leading edge. JSBSim's f16.xml does not place the MAC; any value works as long as
#: the c.g. is measured from the same origin (``xcg = 0.35 + (x_cg - x_rp) / cbar``, structural
#: x aft), and 0.35 is where the F-16 data (TP-1538, Stevens & Lewis) put their reference.
MOMENT_REFERENCE_XCG = 0.35

#: The radome tip of f16.xml (structural in), where the vanes and the airspeed probe are.
F16_BOOM_IN = (-486.6, 0.0, -8.7)

#: How the F-16 peer records are written: vanes at the radome tip, AERORP at 0.35 cbar.
#: The thrust is recorded as the body-x force only, so that the extraction's thrust line (the
#: thruster in :func:`jsbsim_f16_aircraft`) is what is checked against JSBSim's propulsive moment.
DEFAULT_OPTIONS = RecordOptions(
    air_data_in=F16_BOOM_IN, moment_reference_xcg=MOMENT_REFERENCE_XCG, thrust="x_force"
)

#: The surfaces as f16.xml's tables read them: the aileron before its actuator, the discrete
#: leading-edge flap, the speed brake (da = -aileron: JSBSim's positive aileron rolls right).
F16_SURFACES = SurfaceMap(
    {
        "dh": ("fcs/elevator-pos-rad", 1.0),
        "da": ("fcs/aileron-pos-rad", -1.0),
        "dr": ("fcs/rudder-pos-rad", 1.0),
        "dlef": ("fcs/lef-pos-rad", 1.0),
        "dsb": ("fcs/speedbrake-pos-rad", 1.0),
    }
)

#: f16.xml properties recorded besides the package's standard set.
_F16_PROPERTIES = (
    *F16_SURFACES.properties(),
    "fcs/tef-pos-rad", "fcs/flaperon-mix-rad", "fcs/left-aileron-pos-norm", "fcs/lef-pos-deg",
    "propulsion/engine/thrust-lbs", "aero/coefficient/CYDa", "aero/coefficient/CYdr",
)  # fmt: skip


class PeerError(ValueError):
    """A peer case or option that cannot be flown or compared (names the problem)."""


def fly(case: FlightCase) -> JSBSimFlight:
    """Trim JSBSim's F-16 and fly the case (:func:`highalpha.jsbsim.flight.fly`)."""
    return fly_jsbsim(case, _F16_PROPERTIES)


def mass_properties_at(flight: JSBSimFlight, index: int = 0) -> MassProperties:
    """JSBSim's mass properties at one sample, the AERORP at :data:`MOMENT_REFERENCE_XCG`."""
    return jsbsim_mass_properties(flight, index, MOMENT_REFERENCE_XCG)


def peer_record(flight: JSBSimFlight, options: RecordOptions | None = None) -> FlightRecord:
    """The flight as a record (:func:`highalpha.jsbsim.record.flight_record`, F-16 surfaces)."""
    return flight_record(flight, options or DEFAULT_OPTIONS, F16_SURFACES, aircraft="jsbsim-f16")


# -- geometry ------------------------------------------------------------------------------------
def jsbsim_f16_aircraft(
    layout: JSBSimLayout,
    mass: MassProperties,
    nozzle: str | Sequence[float] = "thruster",
    engine_momentum: float = 0.0,
) -> AircraftData:
    """An :class:`~highalpha.aircraft.AircraftData` describing JSBSim's F-16 for the extraction.

    Reference frame origin at JSBSim's AERORP (placed at :data:`MOMENT_REFERENCE_XCG` cbar),
    S, b, cbar as JSBSim's metrics, the nozzle (thrust point) at JSBSim's thruster, engine
    angular momentum zero (JSBSim's turbine and direct thruster have no gyroscopic term).

    Parameters
    ----------
    layout
        JSBSim's geometry (from :func:`fly`).
    mass
        Nominal mass properties (:func:`mass_properties_at`; a record carries its own per step).
    nozzle
        Thrust point: ``"thruster"`` (JSBSim's), ``"reference_line"`` (the thruster's x on the
        AERORP's waterline, as a data file that puts the thrust line through the reference
        point would have it) or a position in the aircraft frame (ft). Diagnostics only.
    engine_momentum
        Engine angular momentum along +x (slug ft^2/s). Diagnostics only.
    """
    (thruster_in, orient), *_ = layout.thrusters
    if any(abs(a) > 1e-12 for a in orient):
        raise PeerError(
            f"thruster orientation {orient} deg: only thrust along body x "
            "is modelled (the extraction's nozzle angles would have to carry it)"
        )
    thruster = layout.body_from_rp(thruster_in)
    if isinstance(nozzle, str):
        if nozzle not in ("thruster", "reference_line"):
            raise PeerError(f"nozzle {nozzle!r}: use 'thruster', 'reference_line' or [x, y, z]")
        position = thruster if nozzle == "thruster" else np.array([thruster[0], 0.0, 0.0])
    else:
        position = np.asarray(nozzle, dtype=float)
    citation = f"JSBSim aircraft/f16/f16.xml as shipped with the jsbsim package ({layout.source})"
    return AircraftData(
        name="jsbsim-f16",
        description="JSBSim's General Dynamics F-16A (f16.xml, E. Hofman) for the peer check",
        geometry=ReferenceGeometry(
            wing_area=layout.wing_area,
            span=layout.span,
            mean_aerodynamic_chord=layout.chord,
            moment_reference_xcg=MOMENT_REFERENCE_XCG,
        ),
        mass=mass,
        engine=EngineInstallation(
            thrust_database="f100_engine",  # unused: the peer records carry thrust
            thrust_variant="tp1538",
            angular_momentum=float(engine_momentum),
        ),
        nozzle=ThrustVectoringNozzle(
            position=tuple(float(v) for v in position),  # type: ignore[arg-type]
            limits=NozzleLimits(max_deflection=0.0, max_pitch=0.0, max_yaw=0.0, max_rate=1.0),
        ),
        references={"jsbsim_f16": citation},
    )


# -- manoeuvres ----------------------------------------------------------------------------------
def _three_axis(amplitudes: tuple[float, float, float], half_period: float = 1.0) -> tuple:
    """Pitch, roll and yaw doublets, one after the other with 3 s between them."""
    pitch, roll, yaw = amplitudes
    spacing = 2.0 * half_period + 3.0
    return (
        Doublet("fcs/elevator-cmd-norm", 1.0, half_period, pitch),
        Doublet("fcs/aileron-cmd-norm", 1.0 + spacing, half_period, roll),
        Doublet("fcs/rudder-cmd-norm", 1.0 + 2.0 * spacing, half_period, yaw),
    )


#: The peer cases: 10,000 ft at 300 and 450 kt (true) and a moderate-alpha case (about 19 deg
#: in trim at 140 kt true, leading-edge flap at its 25 deg setting, trailing-edge flaps down),
#: each with pitch, roll and yaw doublets through JSBSim's FCS. Amplitudes keep alpha on one
#: side of the discrete leading-edge-flap thresholds (5 and 15 deg; see the findings).
CASES: dict[str, FlightCase] = {
    case.name: case
    for case in (
        FlightCase(
            "f16",
            "h10k_v300",
            "10,000 ft, 300 kt true (Mach 0.47), alpha 3.2 deg in trim",
            10_000.0, 300.0, 17.0, _three_axis((0.10, 0.25, 0.8)),
        ),
        FlightCase(
            "f16",
            "h10k_v450",
            "10,000 ft, 450 kt true (Mach 0.70), alpha 0.5 deg in trim",
            10_000.0, 450.0, 17.0, _three_axis((0.05, 0.25, 0.8)),
        ),
        FlightCase(
            "f16",
            "h10k_alpha19",
            "10,000 ft, 140 kt true (Mach 0.22), alpha 19 deg in trim (moderate alpha)",
            10_000.0, 140.0, 17.0, _three_axis((0.15, 0.25, 0.8)),
        ),
    )
}  # fmt: skip


# -- comparison ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class CoefficientError:
    """Extracted minus JSBSim for one coefficient over the valid slices of a case.

    Attributes
    ----------
    rms, max_abs
        RMS and largest absolute difference (dimensionless).
    range
        Max minus min of JSBSim's coefficient over the same slices.
    ratio
        ``rms / range`` (the target is at most 0.01).
    samples
        Slices compared.
    """

    rms: float
    max_abs: float
    range: float
    ratio: float
    samples: int


def compare_coefficients(
    extracted: Mapping[str, np.ndarray],
    reference: Mapping[str, np.ndarray],
    valid: np.ndarray,
) -> dict[str, CoefficientError]:
    """RMS error, range and their ratio per coefficient over the ``valid`` slices."""
    valid = np.asarray(valid, bool)
    out: dict[str, CoefficientError] = {}
    for name in COEFFICIENTS:
        truth = np.asarray(reference[name])[valid]
        error = np.asarray(extracted[name])[valid] - truth
        if truth.size == 0:
            raise PeerError("no valid slices to compare")
        span = float(truth.max() - truth.min())
        rms = float(np.sqrt(np.mean(error**2)))
        out[name] = CoefficientError(
            rms=rms,
            max_abs=float(np.max(np.abs(error))),
            range=span,
            ratio=rms / span if span > 0 else math.inf,
            samples=int(truth.size),
        )
    return out


@dataclass(eq=False)
class CaseResult:
    """A case flown, recorded, extracted and compared.

    Attributes
    ----------
    flight, record, extraction
        The JSBSim flight, its flight record, the extraction.
    errors
        ``{"cg": {...}, "aero_rp": {...}}``: :class:`CoefficientError` per coefficient with the
        moments about the c.g. (extraction as it comes, JSBSim's ``moments/*-aero-lbsft``) and
        about the AERORP (extraction transferred with :func:`transfer_moments`, JSBSim's sums
        of ``aero/coefficient/*``).
    airdata
        RMS differences of the extraction's c.g. alpha, beta (deg) and V (ft/s) from JSBSim's.
    """

    flight: JSBSimFlight
    record: FlightRecord
    extraction: Extraction
    errors: dict[str, dict[str, CoefficientError]]
    airdata: dict[str, float]

    @property
    def worst_ratio(self) -> float:
        """Largest RMS/range over the six coefficients, about the c.g."""
        return max(e.ratio for e in self.errors["cg"].values())


def extracted_about_rp(extraction: Extraction, record: FlightRecord, aircraft: AircraftData):
    """The extraction's moments moved from the flight c.g. to the AERORP (frame origin)."""
    cg = record.cg_position(aircraft.geometry)
    return transfer_moments(
        extraction.coefficients,
        cg,
        aircraft.geometry.span,
        aircraft.geometry.mean_aerodynamic_chord,
    )


def run_case(
    case: FlightCase | str,
    options: RecordOptions | None = None,
    smoothing: Smoothing | int | None = None,
    flight: JSBSimFlight | None = None,
    aircraft_changes: Mapping[str, Any] | None = None,
) -> CaseResult:
    """Fly a case (or reuse ``flight``), record it, extract, compare about the c.g. and AERORP.

    Parameters
    ----------
    case
        A :class:`~highalpha.jsbsim.flight.FlightCase` or a key of :data:`CASES`.
    options
        How the flight is recorded (default: the correct way).
    smoothing
        The extraction's smoothing (default: window 5, degree 2).
    flight
        A flight of this case already flown.
    aircraft_changes
        Keyword arguments of :func:`jsbsim_f16_aircraft` (``nozzle``, ``engine_momentum``)
        for diagnostics.
    """
    if isinstance(case, str):
        if case not in CASES:
            raise PeerError(f"unknown case {case!r}; cases are {', '.join(CASES)}")
        case = CASES[case]
    if flight is None:
        flight = fly(case)
    record = peer_record(flight, options)
    aircraft = jsbsim_f16_aircraft(
        flight.layout, mass_properties_at(flight), **dict(aircraft_changes or {})
    )
    extraction = extract_coefficients(record, aircraft=aircraft, smoothing=smoothing)
    valid = extraction.valid
    errors = {
        "cg": compare_coefficients(
            extraction.coefficients, reference_coefficients(flight, "cg"), valid
        ),
        "aero_rp": compare_coefficients(
            extracted_about_rp(extraction, record, aircraft),
            reference_coefficients(flight, "aero_rp"),
            valid,
        ),
    }
    d = flight.data
    state = extraction.state

    def rms(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.sqrt(np.mean((np.asarray(a)[valid] - np.asarray(b)[valid]) ** 2)))

    airdata = {
        "alpha_deg": rms(state.alpha, np.degrees(d["aero/alpha-rad"])),
        "beta_deg": rms(state.beta, np.degrees(d["aero/beta-rad"])),
        "V_fps": rms(state.V, d["velocities/vt-fps"]),
    }
    return CaseResult(flight, record, extraction, errors, airdata)


def corner_share(
    result: CaseResult, threshold_rad: float = 1e-3, half_width: int = 3
) -> dict[str, float]:
    """Share of each coefficient's mean-square error near an actuator corner.

    A corner is a sample where the second difference of ``fcs/elevator-pos-rad``,
    ``fcs/aileron-pos-rad`` or ``fcs/rudder-pos-rad`` exceeds ``threshold_rad`` (1e-3 rad per
    step^2 is 14 rad/s^2 at 120 Hz: the FCS's rate limits and clips switching on or off, a step
    of the aileron, which the tables read before its actuator). Slices within ``half_width``
    samples of a corner count as near it. Returns the shares and ``"slices"``, the fraction of
    the valid slices that are near a corner.
    """
    d = result.flight.data
    valid = result.extraction.valid
    jerk = np.zeros(len(result.flight))
    for name in ("fcs/elevator-pos-rad", "fcs/aileron-pos-rad", "fcs/rudder-pos-rad"):
        x = d[name]
        jerk[1:-1] = np.maximum(jerk[1:-1], np.abs(x[2:] - 2.0 * x[1:-1] + x[:-2]))
    near = np.convolve((jerk > threshold_rad).astype(float), np.ones(2 * half_width + 1), "same")
    near = (near > 0) & valid
    reference = reference_coefficients(result.flight, "cg")
    out = {"slices": float(np.count_nonzero(near) / max(np.count_nonzero(valid), 1))}
    for name in COEFFICIENTS:
        squared = np.where(valid, (result.extraction.coefficients[name] - reference[name]) ** 2, 0)
        total = float(squared.sum())
        out[name] = float(squared[near].sum() / total) if total > 0 else 0.0
    return out


def x_only_transfer_error(flight: JSBSimFlight) -> dict[str, float]:
    """RMS/range of the x-only moment transfer on JSBSim's own moments.

    JSBSim's c.g. moments moved to the AERORP with ``Cm_ref = Cm_cg - CZ (xref - xcg)``,
    ``Cn_ref = Cn_cg + CY (xref - xcg) cbar / b`` (Cl unchanged), compared with JSBSim's AERORP
    sums, and the same with the full vector transfer (:func:`transfer_moments`). Keys
    ``"x_only_Cl"``, ..., ``"full_Cn"``.
    """
    layout = flight.layout
    at_cg = reference_coefficients(flight, "cg")
    at_rp = reference_coefficients(flight, "aero_rp")
    lever = MOMENT_REFERENCE_XCG - layout.xcg_fraction(
        flight.data["inertia/cg-x-in"], MOMENT_REFERENCE_XCG
    )
    x_only = {
        "Cl": at_cg["Cl"],
        "Cm": at_cg["Cm"] - at_cg["CZ"] * lever,
        "Cn": at_cg["Cn"] + at_cg["CY"] * lever * layout.chord / layout.span,
    }
    full = transfer_moments(at_cg, flight.cg_ft, layout.span, layout.chord)
    out = {}
    for name in ("Cl", "Cm", "Cn"):
        span = float(np.ptp(at_rp[name]))
        out[f"x_only_{name}"] = float(np.sqrt(np.mean((x_only[name] - at_rp[name]) ** 2))) / span
        out[f"full_{name}"] = float(np.sqrt(np.mean((full[name] - at_rp[name]) ** 2))) / span
    return out


# -- diagnostics ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Diagnostic:
    """One way of getting the peer check wrong (or one peer artefact), to measure its cost.

    Attributes
    ----------
    name, what
        Identity and what is changed from the correct set-up.
    case_changes
        Fields of the :class:`~highalpha.jsbsim.flight.FlightCase` replaced (e.g. the integrator).
    doublet_changes
        ``(index, {field: value})``: one of the case's doublets changed.
    options
        Fields of :class:`RecordOptions` replaced.
    aircraft_changes
        Keyword arguments of :func:`jsbsim_f16_aircraft`.
    untransferred
        Compare the extraction's c.g. moments with JSBSim's AERORP sums (no transfer).
    """

    name: str
    what: str
    case_changes: Mapping[str, Any] = field(default_factory=dict)
    doublet_changes: tuple[int, Mapping[str, Any]] | None = None
    options: Mapping[str, Any] = field(default_factory=dict)
    aircraft_changes: Mapping[str, Any] = field(default_factory=dict)
    untransferred: bool = False


def _with_doublet(case: FlightCase, index: int, **changes: Any) -> tuple[Doublet, ...]:
    doublets = list(case.signals)
    doublets[index] = dataclasses.replace(doublets[index], **changes)
    return tuple(doublets)


#: The diagnostics, each run on a base case by :func:`run_diagnostic`.
DIAGNOSTICS: dict[str, Diagnostic] = {
    d.name: d
    for d in (
        Diagnostic("jsbsim_a_pilot", "accelerometer = JSBSim's accelerations/a-pilot-* as is "
                   "(force and omegadot one step late)", options={"accelerometer": "a_pilot"}),
        Diagnostic("euler_rates", "JSBSim's default rectangular-Euler body-rate integration",
                   case_changes={"rotational_integrator": "euler"}),
        Diagnostic("trapezoidal_rates", "JSBSim's trapezoidal body-rate integration",
                   case_changes={"rotational_integrator": "trapezoidal"}),
        Diagnostic("ab3_rates", "JSBSim's Adams-Bashforth 3 body-rate integration",
                   case_changes={"rotational_integrator": "ab3"}),
        Diagnostic("ixz_property_sign", "Ixz taken as inertia/ixz-slugs_ft2 (wrong sign)",
                   options={"ixz_sign": -1}),
        Diagnostic("moments_about_aero_rp", "extraction's c.g. moments compared with JSBSim's "
                   "aero/coefficient sums about the AERORP without transfer", untransferred=True),
        Diagnostic("cg_from_xml", "c.g. fixed at f16.xml's empty-weight CG (-193, 0, -5.1) in "
                   "instead of inertia/cg-*", options={"cg_in": (-193.0, 0.0, -5.1)}),
        Diagnostic("fuel_burn_ignored", "weight, c.g. and inertias held at their first sample",
                   options={"mass_properties": "initial"}),
        Diagnostic("thrust_on_reference_line", "thrust point on the AERORP waterline instead "
                   "of JSBSim's thruster (0.33 ft above it)",
                   aircraft_changes={"nozzle": "reference_line"}),
        Diagnostic("thrust_left_out", "no thrust in the extraction",
                   options={"thrust": "none"}),
        Diagnostic("engine_momentum_tp1538", "engine angular momentum 160 slug ft^2/s "
                   "(TP-1538) though JSBSim has none", aircraft_changes={"engine_momentum": 160.0}),
        Diagnostic("aileron_step", "roll doublet as steps (one-sample ramps): the aileron "
                   "reaches the tables before its 0.3 s actuator",
                   doublet_changes=(1, {"ramp_s": 1.0 / 120.0})),
        Diagnostic("lef_switching", "larger pitch doublet taking alpha across 5 deg: the "
                   "discrete leading-edge flap jumps 0 <-> 15 deg",
                   doublet_changes=(0, {"amplitude": 0.3})),
    )
}  # fmt: skip


def run_diagnostic(
    diagnostic: Diagnostic | str, case: FlightCase | str = "h10k_v300"
) -> CaseResult:
    """Run a :class:`Diagnostic` on a case; ``errors["cg"]`` holds its comparison."""
    if isinstance(diagnostic, str):
        if diagnostic not in DIAGNOSTICS:
            raise PeerError(f"unknown diagnostic {diagnostic!r}; use {', '.join(DIAGNOSTICS)}")
        diagnostic = DIAGNOSTICS[diagnostic]
    if isinstance(case, str):
        if case not in CASES:
            raise PeerError(f"unknown case {case!r}; cases are {', '.join(CASES)}")
        case = CASES[case]
    changes = dict(diagnostic.case_changes)
    if diagnostic.doublet_changes is not None:
        index, doublet_changes = diagnostic.doublet_changes
        changes["signals"] = _with_doublet(case, index, **doublet_changes)
    if changes:
        case = case.with_changes(name=f"{case.name}+{diagnostic.name}", **changes)
    options = dataclasses.replace(DEFAULT_OPTIONS, **dict(diagnostic.options))
    result = run_case(case, options=options, aircraft_changes=diagnostic.aircraft_changes)
    if diagnostic.untransferred:
        result.errors["cg"] = compare_coefficients(
            result.extraction.coefficients,
            reference_coefficients(result.flight, "aero_rp"),
            result.extraction.valid,
        )
    return result
