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

What is recorded (:func:`peer_record`)
--------------------------------------
Gyros = JSBSim's inertial body rates ``velocities/{p,q,r}i-rad_sec``; accelerometer at the eye
point (``metrics/eyepoint``, 12.0 ft ahead of and 2.8 ft above the c.g.); alpha and beta vanes
and the airspeed probe at the radome tip (24.8 ft ahead of the AERORP), computed from JSBSim's
c.g. air velocity plus ``omega x r``; qbar and Mach at the probe; surfaces as the aero tables
read them; ``propulsion/engine/thrust-lbs`` along body x at the thruster; weight, c.g. and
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
   8.9 %, Cn 0.82 %, Cl 0.37 %. The design notes' x-only transfer ``Cm_cg = Cm + CZ (xref -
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

import contextlib
import dataclasses
import math
import os
import sys
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from highalpha.aircraft import (
    STANDARD_GRAVITY_FT_S2,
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

__all__ = [
    "CASES",
    "DIAGNOSTICS",
    "MOMENT_REFERENCE_XCG",
    "ROTATIONAL_INTEGRATORS",
    "Case",
    "CaseResult",
    "CoefficientError",
    "Diagnostic",
    "Doublet",
    "F16Layout",
    "JSBSimUnavailableError",
    "PeerError",
    "PeerFlight",
    "RecordOptions",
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

#: JSBSim's ``simulation/integrator/rate/rotational`` settings (FGPropagate::eIntegrateType).
ROTATIONAL_INTEGRATORS = {
    "euler": 1,
    "trapezoidal": 2,
    "ab2": 3,
    "ab3": 4,
    "ab4": 5,
}

_IN_TO_FT = 1.0 / 12.0

# JSBSim properties recorded at every step (JSBSim units: ft, lbf, slug, rad, in for c.g.).
_PROPERTIES = (
    "simulation/sim-time-sec",
    "velocities/pi-rad_sec", "velocities/qi-rad_sec", "velocities/ri-rad_sec",
    "velocities/p-aero-rad_sec", "velocities/q-aero-rad_sec", "velocities/r-aero-rad_sec",
    "accelerations/pidot-rad_sec2", "accelerations/qidot-rad_sec2",
    "accelerations/ridot-rad_sec2",
    "velocities/u-aero-fps", "velocities/v-aero-fps", "velocities/w-aero-fps",
    "velocities/vt-fps", "velocities/mach", "velocities/vc-kts",
    "aero/alpha-rad", "aero/beta-rad", "aero/qbar-psf",
    "position/h-sl-ft", "attitude/phi-rad", "attitude/theta-rad", "attitude/psi-rad",
    "accelerations/a-pilot-x-ft_sec2", "accelerations/a-pilot-y-ft_sec2",
    "accelerations/a-pilot-z-ft_sec2",
    "forces/fbx-aero-lbs", "forces/fby-aero-lbs", "forces/fbz-aero-lbs",
    "forces/fbx-prop-lbs", "forces/fby-prop-lbs", "forces/fbz-prop-lbs",
    "forces/fbx-total-lbs", "forces/fby-total-lbs", "forces/fbz-total-lbs",
    "moments/l-aero-lbsft", "moments/m-aero-lbsft", "moments/n-aero-lbsft",
    "moments/l-prop-lbsft", "moments/m-prop-lbsft", "moments/n-prop-lbsft",
    "moments/l-total-lbsft", "moments/m-total-lbsft", "moments/n-total-lbsft",
    "propulsion/engine/thrust-lbs", "propulsion/total-fuel-lbs",
    "inertia/mass-slugs", "inertia/weight-lbs",
    "inertia/cg-x-in", "inertia/cg-y-in", "inertia/cg-z-in",
    "inertia/ixx-slugs_ft2", "inertia/iyy-slugs_ft2", "inertia/izz-slugs_ft2",
    "inertia/ixz-slugs_ft2",
    "fcs/elevator-pos-rad", "fcs/aileron-pos-rad", "fcs/rudder-pos-rad", "fcs/lef-pos-rad",
    "fcs/speedbrake-pos-rad", "fcs/tef-pos-rad", "fcs/flaperon-mix-rad",
    "fcs/left-aileron-pos-norm", "fcs/lef-pos-deg",
    "fcs/elevator-cmd-norm", "fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm",
    "aero/coefficient/CYDa", "aero/coefficient/CYdr",
)  # fmt: skip

# The moment axes of f16.xml's <aerodynamics>: their functions sum about the AERORP.
_MOMENT_AXES = {"ROLL": "Cl", "PITCH": "Cm", "YAW": "Cn"}


class PeerError(ValueError):
    """A peer case or option that cannot be flown or compared (names the problem)."""


class JSBSimUnavailableError(ImportError):
    """The ``jsbsim`` package is not importable (install the ``bench`` extra)."""


def import_jsbsim() -> Any:
    """The ``jsbsim`` module, or :class:`JSBSimUnavailableError` with the way to install it."""
    try:
        import jsbsim
    except ImportError as error:
        raise JSBSimUnavailableError(
            f"jsbsim is not importable ({error}); install it with the bench extra "
            "(pip install 'highalpha[bench]')"
        ) from None
    return jsbsim


# -- geometry ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class F16Layout:
    """Reference geometry and points of JSBSim's F-16, as JSBSim reads them.

    Points are in JSBSim's structural frame (inches; x aft, y right, z up).

    Attributes
    ----------
    wing_area, span, chord
        ``metrics/Sw-sqft``, ``metrics/bw-ft``, ``metrics/cbarw-ft`` (ft^2, ft, ft).
    aero_rp_in
        Aerodynamic reference point (``metrics/aero-rp-*-in``): the point the sums of the
        ``aero/coefficient/*`` moment functions act about.
    eyepoint_in
        Pilot eye point (``metrics/eyepoint-*-in``): where ``accelerations/a-pilot-*`` are.
    thruster_in
        Thruster location of the engine (f16.xml ``<thruster><location>``).
    thruster_orient_deg
        Thruster roll, pitch, yaw (deg); zero means thrust along body +x.
    moment_functions
        ``{"Cl": (...), "Cm": (...), "Cn": (...)}``: the ``aero/coefficient/*`` properties of
        the ROLL, PITCH and YAW axes.
    source
        The f16.xml file read.
    """

    wing_area: float
    span: float
    chord: float
    aero_rp_in: tuple[float, float, float]
    eyepoint_in: tuple[float, float, float]
    thruster_in: tuple[float, float, float]
    thruster_orient_deg: tuple[float, float, float]
    moment_functions: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    source: Path | None = None

    def body_from_rp(self, structural_in: Any) -> np.ndarray:
        """Structural points (in; (3,) or (n, 3)) as body-axis vectors from the AERORP (ft)."""
        d = np.asarray(structural_in, dtype=float) - np.asarray(self.aero_rp_in)
        return np.stack([-d[..., 0], d[..., 1], -d[..., 2]], axis=-1) * _IN_TO_FT

    def xcg_fraction(self, cg_x_in: Any) -> np.ndarray:
        """Structural c.g. x (in) as a fraction of cbar aft of the MAC leading edge."""
        aft = (np.asarray(cg_x_in, dtype=float) - self.aero_rp_in[0]) * _IN_TO_FT
        return MOMENT_REFERENCE_XCG + aft / self.chord


def _model_file(jsbsim: Any) -> Path:
    return Path(jsbsim.get_default_root_dir()) / "aircraft" / "f16" / "f16.xml"


def _read_model_xml(path: Path) -> tuple[tuple, tuple, dict[str, tuple[str, ...]]]:
    """Thruster location and orientation, and the moment functions by axis, from f16.xml."""
    from defusedxml import ElementTree

    root = ElementTree.parse(path).getroot()
    thruster = root.find("propulsion/engine/thruster")
    if thruster is None:
        raise PeerError(f"{path}: no <propulsion><engine><thruster>")
    location = thruster.find("location")
    if location is None or location.get("unit", "IN").upper() != "IN":
        raise PeerError(f"{path}: thruster location must be given in inches")
    position = tuple(float(location.findtext(axis)) for axis in ("x", "y", "z"))
    orient = thruster.find("orient")
    if orient is not None and orient.get("unit", "RAD").upper() not in ("DEG", "RAD"):
        raise PeerError(f"{path}: thruster orient unit {orient.get('unit')!r}")
    angles: tuple[float, ...] = (0.0, 0.0, 0.0)
    if orient is not None:
        scale = 1.0 if orient.get("unit", "RAD").upper() == "DEG" else math.degrees(1.0)
        angles = tuple(
            scale * float(orient.findtext(axis) or 0.0) for axis in ("roll", "pitch", "yaw")
        )
    functions: dict[str, tuple[str, ...]] = {}
    for axis in root.findall("aerodynamics/axis"):
        name = axis.get("name", "").upper()
        if name in _MOMENT_AXES:
            functions[_MOMENT_AXES[name]] = tuple(
                f.get("name") for f in axis.findall("function") if f.get("name")
            )
    if set(functions) != set(_MOMENT_AXES.values()):
        raise PeerError(f"{path}: expected ROLL, PITCH and YAW axes, found {sorted(functions)}")
    return position, angles, functions  # type: ignore[return-value]


def _layout(fdm: Any, path: Path) -> F16Layout:
    thruster, orient, functions = _read_model_xml(path)
    return F16Layout(
        wing_area=float(fdm["metrics/Sw-sqft"]),
        span=float(fdm["metrics/bw-ft"]),
        chord=float(fdm["metrics/cbarw-ft"]),
        aero_rp_in=tuple(float(fdm[f"metrics/aero-rp-{a}-in"]) for a in "xyz"),  # type: ignore[arg-type]
        eyepoint_in=tuple(float(fdm[f"metrics/eyepoint-{a}-in"]) for a in "xyz"),  # type: ignore[arg-type]
        thruster_in=thruster,
        thruster_orient_deg=orient,
        moment_functions=functions,
        source=path,
    )


def jsbsim_f16_aircraft(
    layout: F16Layout,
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
    if any(abs(a) > 1e-12 for a in layout.thruster_orient_deg):
        raise PeerError(
            f"thruster orientation {layout.thruster_orient_deg} deg: only thrust along body x "
            "is modelled (the extraction's nozzle angles would have to carry it)"
        )
    thruster = layout.body_from_rp(layout.thruster_in)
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


def mass_properties_at(flight: PeerFlight, index: int = 0) -> MassProperties:
    """JSBSim's mass properties at one sample, in the extraction's conventions.

    ``Ixz = -inertia/ixz-slugs_ft2`` (JSBSim's property is the tensor element ``-integral x z
    dm``; the test holds ``J omegadot + omega x J omega = M`` to round-off with this sign),
    weight ``= mass g0``, c.g. from the AERORP in body axes.
    """
    d = flight.data
    cg = flight.cg_ft[index]
    return MassProperties(
        weight=float(d["inertia/mass-slugs"][index] * STANDARD_GRAVITY_FT_S2),
        ixx=float(d["inertia/ixx-slugs_ft2"][index]),
        iyy=float(d["inertia/iyy-slugs_ft2"][index]),
        izz=float(d["inertia/izz-slugs_ft2"][index]),
        ixz=float(-d["inertia/ixz-slugs_ft2"][index]),
        xcg=float(flight.layout.xcg_fraction(d["inertia/cg-x-in"][index])),
        ycg=float(cg[1]),
        zcg=float(cg[2]),
    )


# -- manoeuvres ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Doublet:
    """A pilot doublet on one JSBSim command: +amplitude, -amplitude, back to zero.

    Each transition is a smoothstep of ``ramp_s`` (a pilot's stick is not a step; the aileron
    reaches the aero tables before its actuator, so a step command would step the rolling
    moment).

    Attributes
    ----------
    command
        JSBSim property (``fcs/elevator-cmd-norm``, ``fcs/aileron-cmd-norm``,
        ``fcs/rudder-cmd-norm``).
    start_s
        Start of the first transition (s).
    half_period_s
        Time from the start of one transition to the start of the next (s).
    amplitude
        Command amplitude (normalised stick/pedal).
    ramp_s
        Duration of each transition (s).
    """

    command: str
    start_s: float
    half_period_s: float
    amplitude: float
    ramp_s: float = 0.2

    def __post_init__(self) -> None:
        if not self.command.startswith("fcs/"):
            raise PeerError(f"doublet command {self.command!r} is not an fcs/ property")
        if not (0.0 < self.ramp_s <= self.half_period_s):
            raise PeerError(
                f"doublet on {self.command}: need 0 < ramp_s <= half_period_s, got "
                f"{self.ramp_s} and {self.half_period_s}"
            )

    def value(self, t: Any) -> Any:
        """Command at time(s) ``t`` (s)."""
        t = np.asarray(t, dtype=float)

        def step(start: float) -> np.ndarray:
            x = np.clip((t - start) / self.ramp_s, 0.0, 1.0)
            return x * x * (3.0 - 2.0 * x)

        t0, h = self.start_s, self.half_period_s
        return self.amplitude * (step(t0) - 2.0 * step(t0 + h) + step(t0 + 2.0 * h))

    @property
    def end_s(self) -> float:
        """Time the command is back at zero (s)."""
        return self.start_s + 2.0 * self.half_period_s + self.ramp_s


@dataclass(frozen=True)
class Case:
    """A JSBSim F-16 flight: trim, then doublets through the FCS.

    Attributes
    ----------
    name, description
        Identity.
    altitude_ft, true_airspeed_kts
        Trim condition (level flight, wings level, gear up).
    duration_s
        Length of the record after trim (s).
    doublets
        Pilot inputs.
    rate_hz
        JSBSim step rate = sample rate (Hz).
    rotational_integrator
        Key of :data:`ROTATIONAL_INTEGRATORS` for JSBSim's body-rate integration. JSBSim's
        default is ``"euler"``, whose sampled rates are piecewise linear with the previous
        step's slope; the cases use ``"ab2"`` (JSBSim's default for the translational rates):
        see the module findings.
    """

    name: str
    description: str
    altitude_ft: float
    true_airspeed_kts: float
    duration_s: float
    doublets: tuple[Doublet, ...]
    rate_hz: float = 120.0
    rotational_integrator: str = "ab2"

    def __post_init__(self) -> None:
        if self.rotational_integrator not in ROTATIONAL_INTEGRATORS:
            raise PeerError(
                f"case {self.name}: rotational_integrator {self.rotational_integrator!r}; use "
                f"{', '.join(ROTATIONAL_INTEGRATORS)}"
            )
        if not (20.0 <= self.rate_hz <= 1000.0):
            raise PeerError(f"case {self.name}: rate_hz {self.rate_hz} outside 20..1000 Hz")
        if self.duration_s <= 0.0:
            raise PeerError(f"case {self.name}: duration_s must be positive")

    def with_changes(self, **changes: Any) -> Case:
        """A copy with some fields replaced."""
        return dataclasses.replace(self, **changes)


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
CASES: dict[str, Case] = {
    case.name: case
    for case in (
        Case(
            "h10k_v300",
            "10,000 ft, 300 kt true (Mach 0.47), alpha 3.2 deg in trim",
            10_000.0, 300.0, 17.0, _three_axis((0.10, 0.25, 0.8)),
        ),
        Case(
            "h10k_v450",
            "10,000 ft, 450 kt true (Mach 0.70), alpha 0.5 deg in trim",
            10_000.0, 450.0, 17.0, _three_axis((0.05, 0.25, 0.8)),
        ),
        Case(
            "h10k_alpha19",
            "10,000 ft, 140 kt true (Mach 0.22), alpha 19 deg in trim (moderate alpha)",
            10_000.0, 140.0, 17.0, _three_axis((0.15, 0.25, 0.8)),
        ),
    )
}  # fmt: skip


# -- flying JSBSim -------------------------------------------------------------------------------
@dataclass(eq=False)
class PeerFlight:
    """What JSBSim computed along a case, one sample per step (JSBSim units).

    Attributes
    ----------
    case
        The case flown.
    layout
        JSBSim's geometry.
    data
        JSBSim property -> array (n,), plus ``aero_rp/Cl``, ``aero_rp/Cm``, ``aero_rp/Cn``: the
        sums of the ``aero/coefficient/*`` functions of each moment axis (lbf ft, about the
        AERORP).
    trim
        Trim results (alpha, throttle, elevator, fuel).
    """

    case: Case
    layout: F16Layout
    data: dict[str, np.ndarray]
    trim: dict[str, float]

    def __len__(self) -> int:
        return int(self.data["time"].size)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[name]

    @property
    def cg_in(self) -> np.ndarray:
        """C.g. per step, structural frame (n, 3) in inches."""
        return np.stack([self.data[f"inertia/cg-{a}-in"] for a in "xyz"], axis=1)

    @property
    def cg_ft(self) -> np.ndarray:
        """C.g. per step in the aircraft frame (from the AERORP, body axes, ft), (n, 3)."""
        return self.layout.body_from_rp(self.cg_in)


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Send the process's stdout (file descriptor 1, where C++ writes) to /dev/null."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no real stdout (embedded interpreter): nothing to silence
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def fly(case: Case) -> PeerFlight:
    """Trim JSBSim's F-16 and fly the case's doublets, recording every step.

    JSBSim runs Propagate first in each step and then every force model at the new state, so
    after ``run()`` all recorded properties describe one instant (the test holds this). The
    inputs for time ``t`` are set before the step that ends at ``t``.
    """
    jsbsim = import_jsbsim()
    path = _model_file(jsbsim)
    with _quiet_stdout():  # JSBSim prints its banner from C++ on creation
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        loaded = fdm.load_model("f16")
    if not loaded:
        raise PeerError("JSBSim could not load aircraft f16")
    dt = 1.0 / case.rate_hz
    fdm.set_dt(dt)
    fdm["simulation/integrator/rate/rotational"] = ROTATIONAL_INTEGRATORS[
        case.rotational_integrator
    ]
    fdm["ic/h-sl-ft"] = case.altitude_ft
    fdm["ic/vt-kts"] = case.true_airspeed_kts
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm["gear/gear-cmd-norm"] = 0.0
    fdm["gear/gear-pos-norm"] = 0.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    try:
        fdm["simulation/do_simple_trim"] = 1
    except Exception as error:  # JSBSim raises its own TrimFailureException
        raise PeerError(f"case {case.name}: JSBSim trim failed ({error})") from None
    layout = _layout(fdm, path)
    trim = {
        "alpha_deg": float(fdm["aero/alpha-deg"]),
        "throttle": float(fdm["fcs/throttle-cmd-norm"]),
        "elevator_rad": float(fdm["fcs/elevator-pos-rad"]),
        "fuel_lbs": float(fdm["propulsion/total-fuel-lbs"]),
        "weight_lbs": float(fdm["inertia/weight-lbs"]),
    }
    functions = dict(layout.moment_functions)
    steps = round(case.duration_s * case.rate_hz)
    names = list(_PROPERTIES)
    values = np.empty((steps + 1, len(names)))
    sums = np.empty((steps + 1, 3))
    getters = [fdm.get_property_manager().get_node(name) for name in names]
    if any(node is None for node in getters):
        missing = [n for n, node in zip(names, getters, strict=True) if node is None]
        raise PeerError(f"JSBSim has no property {missing[0]!r}")
    moment_nodes = [
        [fdm.get_property_manager().get_node(name) for name in functions[axis]]
        for axis in ("Cl", "Cm", "Cn")
    ]
    if any(node is None for nodes in moment_nodes for node in nodes):
        raise PeerError(f"{path}: a moment function of the ROLL/PITCH/YAW axes has no property")
    t0 = float(fdm["simulation/sim-time-sec"])
    for k in range(steps + 1):
        values[k] = [node.get_double_value() for node in getters]
        sums[k] = [sum(node.get_double_value() for node in nodes) for nodes in moment_nodes]
        if k == steps:
            break
        t_next = (k + 1) * dt
        for doublet in case.doublets:
            fdm[doublet.command] = float(doublet.value(t_next))
        fdm.run()
    data = {name: values[:, i].copy() for i, name in enumerate(names)}
    data["time"] = data["simulation/sim-time-sec"] - t0
    for i, axis in enumerate(("Cl", "Cm", "Cn")):
        data[f"aero_rp/{axis}"] = sums[:, i].copy()
    return PeerFlight(case=case, layout=layout, data=data, trim=trim)


# -- the flight-test record ----------------------------------------------------------------------
@dataclass(frozen=True)
class RecordOptions:
    """How a JSBSim flight is written as a flight-test record (defaults: the correct way).

    The non-default settings reproduce mistakes an analyst could make; the diagnostics use them
    to show how much each one costs.

    Attributes
    ----------
    accelerometer
        ``"eyepoint"``: specific force at the eye point at the sample instant
        (:func:`eyepoint_specific_force`; lever arm from the moving c.g.); ``"a_pilot"``:
        JSBSim's ``accelerations/a-pilot-*`` as they are (one step late); ``"cg"``: the
        non-gravitational force over mass at the c.g.
    boom_in
        Vanes and airspeed probe position (structural in; default the radome tip of f16.xml);
        ``None`` records alpha, beta, V and qbar at the c.g.
    mass_properties
        ``"per_step"`` (weight, c.g., inertias every step) or ``"initial"`` (held at their first
        value, ignoring fuel burn).
    ixz_sign
        +1: ``Ixz = -inertia/ixz-slugs_ft2`` (JSBSim's property is the tensor element, i.e.
        minus the integral of x z dm); -1 takes the property as Ixz.
    thrust
        ``"recorded"`` (JSBSim's thrust) or ``"none"`` (thrust left out).
    cg_in
        A fixed c.g. (structural in) recorded instead of JSBSim's ``inertia/cg-*-in``, e.g.
        f16.xml's empty-weight ``CG`` location (-193, 0, -5.1). ``None``: JSBSim's c.g.
    """

    accelerometer: str = "eyepoint"
    boom_in: tuple[float, float, float] | None = (-486.6, 0.0, -8.7)
    mass_properties: str = "per_step"
    ixz_sign: int = 1
    thrust: str = "recorded"
    cg_in: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        choices = {
            "accelerometer": ("eyepoint", "a_pilot", "cg"),
            "mass_properties": ("per_step", "initial"),
            "thrust": ("recorded", "none"),
        }
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise PeerError(f"record option {name}={getattr(self, name)!r}; use {allowed}")
        if self.ixz_sign not in (1, -1):
            raise PeerError(f"record option ixz_sign must be +1 or -1, got {self.ixz_sign!r}")


def _local_flow(flight: PeerFlight, position_in: Sequence[float]) -> tuple[np.ndarray, ...]:
    """Alpha vane, beta vane (deg), airspeed (ft/s) and qbar (psf) at a point on the airframe.

    The local air velocity is JSBSim's c.g. air velocity plus ``omega x r`` (``r`` from the
    moving c.g.; air-relative body rates).
    """
    d = flight.data
    velocity = np.stack([d["velocities/u-aero-fps"], d["velocities/v-aero-fps"],
                         d["velocities/w-aero-fps"]], axis=1)  # fmt: skip
    omega = np.stack([d["velocities/p-aero-rad_sec"], d["velocities/q-aero-rad_sec"],
                      d["velocities/r-aero-rad_sec"]], axis=1)  # fmt: skip
    arm = flight.layout.body_from_rp(position_in)[None, :] - flight.cg_ft
    local = velocity + np.cross(omega, arm)
    speed = np.linalg.norm(local, axis=1)
    alpha = np.degrees(np.arctan2(local[:, 2], local[:, 0]))
    beta = np.degrees(np.arcsin(local[:, 1] / speed))
    qbar = d["aero/qbar-psf"] * (speed / d["velocities/vt-fps"]) ** 2
    return alpha, beta, speed, qbar


def eyepoint_specific_force(flight: PeerFlight) -> np.ndarray:
    """Specific force at the eye point at each sample instant (n, 3), body axes, ft/s^2.

    ``a_e = F / m + omegadot x r + omega x (omega x r)``, with ``F`` JSBSim's non-gravitational
    force (``forces/fb*-total-lbs``), ``m`` its mass, inertial rates and their derivatives, and
    ``r`` the eye point from the current c.g. This is JSBSim's own ``a-pilot`` formula
    (FGAuxiliary) at the right instant: JSBSim's ``accelerations/a-pilot-*`` use the force and
    ``omegadot`` of the previous step (Auxiliary runs before Accelerations), one step late.
    """
    d = flight.data
    force = np.stack([d[f"forces/fb{a}-total-lbs"] for a in "xyz"], axis=1)
    omega = np.stack([d[f"velocities/{a}i-rad_sec"] for a in "pqr"], axis=1)
    omega_dot = np.stack([d[f"accelerations/{a}idot-rad_sec2"] for a in "pqr"], axis=1)
    arm = flight.layout.body_from_rp(flight.layout.eyepoint_in)[None, :] - flight.cg_ft
    return (
        force / d["inertia/mass-slugs"][:, None]
        + np.cross(omega_dot, arm)
        + np.cross(omega, np.cross(omega, arm))
    )


def peer_record(flight: PeerFlight, options: RecordOptions | None = None) -> FlightRecord:
    """The JSBSim flight as a :class:`~highalpha.flight.FlightRecord` (project units).

    Channels: inertial body rates (the gyros), specific force at the accelerometer, vanes and
    probe at the boom, altitude, Mach, surfaces as JSBSim's aero tables read them
    (``fcs/elevator-pos-rad``, ``fcs/aileron-pos-rad`` before the roll actuator,
    ``fcs/rudder-pos-rad``, the discrete ``fcs/lef-pos-rad``; signs turned to the TP-1538
    senses: dh and dr as JSBSim, ``da = -aileron`` since JSBSim's positive aileron rolls right),
    JSBSim's thrust (along body x at the thruster), weight, c.g. and inertias every step, and
    a zero engine angular momentum. Sensor positions are in the aircraft frame (origin at the
    AERORP), so the lever arms follow the c.g. as fuel burns.
    """
    options = options or RecordOptions()
    d = flight.data
    layout = flight.layout
    n = len(flight)
    g0 = STANDARD_GRAVITY_FT_S2
    mass = d["inertia/mass-slugs"]
    channels: dict[str, np.ndarray] = {
        "time": d["time"],
        "p": d["velocities/pi-rad_sec"],
        "q": d["velocities/qi-rad_sec"],
        "r": d["velocities/ri-rad_sec"],
        "altitude": d["position/h-sl-ft"],
        "phi": np.degrees(d["attitude/phi-rad"]),
        "theta": np.degrees(d["attitude/theta-rad"]),
        "dh": np.degrees(d["fcs/elevator-pos-rad"]),
        "da": -np.degrees(d["fcs/aileron-pos-rad"]),
        "dr": np.degrees(d["fcs/rudder-pos-rad"]),
        "dlef": np.degrees(d["fcs/lef-pos-rad"]),
        "dsb": np.degrees(d["fcs/speedbrake-pos-rad"]),
    }
    sensors: dict[str, Any] = {"unit": "ft", "reference": "aircraft"}
    if options.accelerometer == "eyepoint":
        specific_force = eyepoint_specific_force(flight)
        for i, axis in enumerate("xyz"):
            channels[f"a{axis}"] = specific_force[:, i]
        sensors["accelerometer"] = [float(v) for v in layout.body_from_rp(layout.eyepoint_in)]
    elif options.accelerometer == "a_pilot":
        for axis in "xyz":
            channels[f"a{axis}"] = d[f"accelerations/a-pilot-{axis}-ft_sec2"]
        sensors["accelerometer"] = [float(v) for v in layout.body_from_rp(layout.eyepoint_in)]
    else:
        for axis in "xyz":
            channels[f"a{axis}"] = d[f"forces/fb{axis}-total-lbs"] / mass
        sensors["accelerometer"] = [0.0, 0.0, 0.0]
        sensors["reference"] = "cg"
    if options.boom_in is None:
        if sensors["reference"] != "cg":
            raise PeerError("air data at the c.g. (boom_in=None) needs accelerometer='cg'")
        sensors |= {"alpha_vane": [0.0, 0.0, 0.0], "beta_vane": [0.0, 0.0, 0.0]}
        channels["alpha_vane"] = np.degrees(d["aero/alpha-rad"])
        channels["beta_vane"] = np.degrees(d["aero/beta-rad"])
        channels["V"] = d["velocities/vt-fps"]
        channels["qbar"] = d["aero/qbar-psf"]
        channels["mach"] = d["velocities/mach"]
    else:
        alpha, beta, speed, qbar = _local_flow(flight, options.boom_in)
        channels["alpha_vane"] = alpha
        channels["beta_vane"] = beta
        channels["V"] = speed
        channels["qbar"] = qbar
        channels["mach"] = d["velocities/mach"] * speed / d["velocities/vt-fps"]
        boom = [float(v) for v in layout.body_from_rp(options.boom_in)]
        if sensors["reference"] == "cg":
            raise PeerError("a boom needs the accelerometer off the c.g. ('eyepoint')")
        sensors |= {"alpha_vane": boom, "beta_vane": boom, "airspeed_probe": boom}
    if options.thrust == "recorded":
        channels["thrust"] = d["propulsion/engine/thrust-lbs"]
    if options.cg_in is None:
        cg = flight.cg_ft
        xcg = layout.xcg_fraction(d["inertia/cg-x-in"])
    else:
        cg = np.broadcast_to(layout.body_from_rp(options.cg_in), (n, 3))
        xcg = np.full(n, float(layout.xcg_fraction(options.cg_in[0])))
    mass_channels = {
        "weight": mass * g0,
        "xcg": xcg,
        "ycg": cg[:, 1],
        "zcg": cg[:, 2],
        "Ixx": d["inertia/ixx-slugs_ft2"],
        "Iyy": d["inertia/iyy-slugs_ft2"],
        "Izz": d["inertia/izz-slugs_ft2"],
        "Ixz": -options.ixz_sign * d["inertia/ixz-slugs_ft2"],
    }
    constants: dict[str, float] = {"engine_momentum": 0.0}
    if options.thrust == "none":
        constants["thrust"] = 0.0
    if options.mass_properties == "per_step":
        channels |= mass_channels
    else:
        constants |= {name: float(values[0]) for name, values in mass_channels.items()}
    if n < 10:
        raise PeerError(f"flight {flight.case.name}: {n} samples is too short to extract")
    return FlightRecord.from_arrays(
        channels,
        sensors=sensors,
        constants=constants,
        aircraft="jsbsim-f16",
        flight="JSBSim f16",
        test_point=flight.case.name,
        description=flight.case.description,
    )


# -- JSBSim's own coefficients -------------------------------------------------------------------
def transfer_moments(
    coefficients: Mapping[str, np.ndarray],
    offset_ft: np.ndarray,
    span: float,
    chord: float,
) -> dict[str, np.ndarray]:
    """Moment coefficients moved from point A to point B: ``M_B = M_A + (r_A - r_B) x F``.

    Parameters
    ----------
    coefficients
        ``CX, CY, CZ, Cl, Cm, Cn`` about A (body axes).
    offset_ft
        ``r_A - r_B`` in body axes (ft), (3,) or (n, 3).
    span, chord
        b and cbar (ft) of the coefficients.

    Returns
    -------
    dict
        The six coefficients about B (forces unchanged).
    """
    d = np.asarray(offset_ft, dtype=float)
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    cx, cy, cz = (np.asarray(coefficients[c]) for c in ("CX", "CY", "CZ"))
    return {
        "CX": cx,
        "CY": cy,
        "CZ": cz,
        "Cl": coefficients["Cl"] + (dy * cz - dz * cy) / span,
        "Cm": coefficients["Cm"] + (dz * cx - dx * cz) / chord,
        "Cn": coefficients["Cn"] + (dx * cy - dy * cx) / span,
    }


def reference_coefficients(flight: PeerFlight, about: str = "cg") -> dict[str, np.ndarray]:
    """JSBSim's aerodynamic coefficients, body axes, ``qbar = aero/qbar-psf`` and JSBSim's S, b,
    cbar.

    ``about="cg"``: moments ``moments/{l,m,n}-aero-lbsft`` (about the current c.g.);
    ``about="aero_rp"``: the sums of the ``aero/coefficient/*`` functions of the ROLL, PITCH and
    YAW axes (about the AERORP). Forces ``forces/fb{x,y,z}-aero-lbs`` either way.
    """
    d = flight.data
    layout = flight.layout
    force_scale = d["aero/qbar-psf"] * layout.wing_area
    out = {
        "CX": d["forces/fbx-aero-lbs"] / force_scale,
        "CY": d["forces/fby-aero-lbs"] / force_scale,
        "CZ": d["forces/fbz-aero-lbs"] / force_scale,
    }
    if about == "cg":
        moments = [d[f"moments/{a}-aero-lbsft"] for a in "lmn"]
    elif about == "aero_rp":
        moments = [d[f"aero_rp/{c}"] for c in ("Cl", "Cm", "Cn")]
    else:
        raise PeerError(f"moments about {about!r}: use 'cg' or 'aero_rp'")
    out["Cl"] = moments[0] / (force_scale * layout.span)
    out["Cm"] = moments[1] / (force_scale * layout.chord)
    out["Cn"] = moments[2] / (force_scale * layout.span)
    return out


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

    flight: PeerFlight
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
    case: Case | str,
    options: RecordOptions | None = None,
    smoothing: Smoothing | int | None = None,
    flight: PeerFlight | None = None,
    aircraft_changes: Mapping[str, Any] | None = None,
) -> CaseResult:
    """Fly a case (or reuse ``flight``), record it, extract, compare about the c.g. and AERORP.

    Parameters
    ----------
    case
        A :class:`Case` or a key of :data:`CASES`.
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


def x_only_transfer_error(flight: PeerFlight) -> dict[str, float]:
    """RMS/range of the design notes' x-only moment transfer on JSBSim's own moments.

    JSBSim's c.g. moments moved to the AERORP with ``Cm_ref = Cm_cg - CZ (xref - xcg)``,
    ``Cn_ref = Cn_cg + CY (xref - xcg) cbar / b`` (Cl unchanged), compared with JSBSim's AERORP
    sums, and the same with the full vector transfer (:func:`transfer_moments`). Keys
    ``"x_only_Cl"``, ..., ``"full_Cn"``.
    """
    layout = flight.layout
    at_cg = reference_coefficients(flight, "cg")
    at_rp = reference_coefficients(flight, "aero_rp")
    lever = MOMENT_REFERENCE_XCG - layout.xcg_fraction(flight.data["inertia/cg-x-in"])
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
        Fields of the :class:`Case` replaced (e.g. the integrator).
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


def _with_doublet(case: Case, index: int, **changes: Any) -> tuple[Doublet, ...]:
    doublets = list(case.doublets)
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


def run_diagnostic(diagnostic: Diagnostic | str, case: Case | str = "h10k_v300") -> CaseResult:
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
        changes["doublets"] = _with_doublet(case, index, **doublet_changes)
    if changes:
        case = case.with_changes(name=f"{case.name}+{diagnostic.name}", **changes)
    options = dataclasses.replace(RecordOptions(), **dict(diagnostic.options))
    result = run_case(case, options=options, aircraft_changes=diagnostic.aircraft_changes)
    if diagnostic.untransferred:
        result.errors["cg"] = compare_coefficients(
            result.extraction.coefficients,
            reference_coefficients(result.flight, "aero_rp"),
            result.extraction.valid,
        )
    return result
