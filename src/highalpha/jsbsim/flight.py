"""Flying JSBSim: trim, pilot inputs through its flight control system, every step recorded.

JSBSim runs Propagate first in each step and every force model after it at the new state, so
after ``run()`` the recorded properties describe one instant, but for two lagged groups
(measured on the F-16 by the peer tests):

- ``accelerations/a-pilot-*`` and ``accelerations/N*`` (FGAuxiliary) are formed from the
  previous step's forces and angular accelerations (Auxiliary runs before Accelerations), one
  step late; :func:`eyepoint_specific_force` forms the same quantity at the sample instant from
  ``forces/fb*-total-lbs`` and ``accelerations/*idot-rad_sec2``;
- ``inertia/*`` (MassBalance runs before Propulsion) trails the tank contents by one step; it is
  the mass JSBSim's equations of motion use, so it is recorded as it is;
- ``aero/cl-squared`` (FGAerodynamics) is the square of the previous step's lift coefficient,
  which the aerodynamics of many aircraft read for their induced drag.

JSBSim's default body-rate integrator is rectangular Euler, under which the sampled rates are
piecewise linear with the previous step's slope; cases fly Adams-Bashforth 2 (JSBSim's default
for the translational rates) unless told otherwise (:data:`ROTATIONAL_INTEGRATORS`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from highalpha.jsbsim.importer import AircraftSource, locate_aircraft
from highalpha.jsbsim.manoeuvres import Signal
from highalpha.jsbsim.package import aircraft_root, import_jsbsim, quiet_output
from highalpha.jsbsim.xmltree import XmlNode, read_xml, resolve_include
from highalpha.units import FT_PER_IN

if TYPE_CHECKING:
    from jsbsim import FGFDMExec

__all__ = [
    "RECORDED_PROPERTIES",
    "ROTATIONAL_INTEGRATORS",
    "FlightCase",
    "FlightError",
    "JSBSimFlight",
    "JSBSimLayout",
    "fly",
    "read_aero_functions",
    "read_layout",
]

#: JSBSim's ``simulation/integrator/rate/rotational`` settings (FGPropagate::eIntegrateType).
ROTATIONAL_INTEGRATORS = {"euler": 1, "trapezoidal": 2, "ab2": 3, "ab3": 4, "ab4": 5}
MOMENT_AXES = {"ROLL": "Cl", "PITCH": "Cm", "YAW": "Cn"}

#: JSBSim properties recorded at every step (JSBSim units: ft, lbf, slug, rad, in for c.g.).
RECORDED_PROPERTIES = (
    "simulation/sim-time-sec",
    "velocities/pi-rad_sec",
    "velocities/qi-rad_sec",
    "velocities/ri-rad_sec",
    "velocities/p-aero-rad_sec",
    "velocities/q-aero-rad_sec",
    "velocities/r-aero-rad_sec",
    "accelerations/pidot-rad_sec2",
    "accelerations/qidot-rad_sec2",
    "accelerations/ridot-rad_sec2",
    "velocities/u-aero-fps",
    "velocities/v-aero-fps",
    "velocities/w-aero-fps",
    "velocities/vt-fps",
    "velocities/mach",
    "velocities/vc-kts",
    "aero/alpha-rad",
    "aero/beta-rad",
    "aero/qbar-psf",
    "position/h-sl-ft",
    "attitude/phi-rad",
    "attitude/theta-rad",
    "attitude/psi-rad",
    "accelerations/a-pilot-x-ft_sec2",
    "accelerations/a-pilot-y-ft_sec2",
    "accelerations/a-pilot-z-ft_sec2",
    "forces/fbx-aero-lbs",
    "forces/fby-aero-lbs",
    "forces/fbz-aero-lbs",
    "forces/fbx-prop-lbs",
    "forces/fby-prop-lbs",
    "forces/fbz-prop-lbs",
    "forces/fbx-total-lbs",
    "forces/fby-total-lbs",
    "forces/fbz-total-lbs",
    "moments/l-aero-lbsft",
    "moments/m-aero-lbsft",
    "moments/n-aero-lbsft",
    "moments/l-prop-lbsft",
    "moments/m-prop-lbsft",
    "moments/n-prop-lbsft",
    "moments/l-total-lbsft",
    "moments/m-total-lbsft",
    "moments/n-total-lbsft",
    "propulsion/total-fuel-lbs",
    "inertia/mass-slugs",
    "inertia/weight-lbs",
    "inertia/cg-x-in",
    "inertia/cg-y-in",
    "inertia/cg-z-in",
    "inertia/ixx-slugs_ft2",
    "inertia/iyy-slugs_ft2",
    "inertia/izz-slugs_ft2",
    "inertia/ixz-slugs_ft2",
    "fcs/elevator-cmd-norm",
    "fcs/aileron-cmd-norm",
    "fcs/rudder-cmd-norm",
    "fcs/throttle-cmd-norm",
    "fcs/throttle-pos-norm",
    "fcs/elevator-pos-rad",
    "fcs/left-aileron-pos-rad",
    "fcs/rudder-pos-rad",
    "gear/gear-pos-norm",
    "aero/cl-squared",
)


class FlightError(ValueError):
    """A flight that cannot be flown or recorded (names the problem)."""


@dataclass(frozen=True)
class FlightCase:
    """A JSBSim flight: trim in level flight, then pilot inputs through the FCS.

    Attributes
    ----------
    aircraft
        JSBSim aircraft name or folder.
    name, description
        Identity.
    altitude_ft, true_airspeed_kts
        Trim condition (level, wings level).
    duration_s
        Length of the record after trim (s).
    signals
        Pilot inputs (:mod:`highalpha.jsbsim.manoeuvres`), added to the trimmed commands.
    rate_hz
        JSBSim step rate = sample rate (Hz).
    rotational_integrator
        Key of :data:`ROTATIONAL_INTEGRATORS`.
    gear_down
        Landing gear down (1) or up (0) during the flight.
    """

    aircraft: str
    name: str
    description: str
    altitude_ft: float
    true_airspeed_kts: float
    duration_s: float
    signals: tuple[Signal, ...] = ()
    rate_hz: float = 120.0
    rotational_integrator: str = "ab2"
    gear_down: bool = False

    def __post_init__(self) -> None:
        if self.rotational_integrator not in ROTATIONAL_INTEGRATORS:
            raise FlightError(
                f"case {self.name}: rotational_integrator {self.rotational_integrator!r}; use "
                f"{', '.join(ROTATIONAL_INTEGRATORS)}"
            )
        if not (20.0 <= self.rate_hz <= 1000.0):
            raise FlightError(f"case {self.name}: rate_hz {self.rate_hz} outside 20..1000 Hz")
        if not (self.duration_s > 0.0 and math.isfinite(self.duration_s)):
            raise FlightError(f"case {self.name}: duration_s must be positive")
        if not (self.true_airspeed_kts > 0.0 and self.altitude_ft >= 0.0):
            raise FlightError(f"case {self.name}: need a positive airspeed and altitude >= 0")

    def with_changes(self, **changes: object) -> FlightCase:
        """A copy with some fields replaced."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class JSBSimLayout:
    """Reference geometry and points of a JSBSim aircraft, as JSBSim reads them.

    Points are in JSBSim's structural frame (inches; x aft, y right, z up).

    Attributes
    ----------
    wing_area, span, chord
        ``metrics/Sw-sqft``, ``metrics/bw-ft``, ``metrics/cbarw-ft`` (ft^2, ft, ft).
    aero_rp_in
        Aerodynamic reference point (``metrics/aero-rp-*-in``).
    eyepoint_in
        Pilot eye point (``metrics/eyepoint-*-in``): where ``accelerations/a-pilot-*`` are.
    thrusters
        Each engine's thruster location (in) and roll, pitch, yaw (deg).
    moment_functions
        ``{"Cl": (...), "Cm": (...), "Cn": (...)}``: the functions of the ROLL, PITCH and YAW
        axes (their sums act about the AERORP in the moment axes of ``moment_frame``).
    moment_frame
        ``""``/``"BODY"``, ``"STABILITY"`` or ``"WIND"``, as the aircraft's moment axes say.
    source
        The aircraft file read.
    """

    wing_area: float
    span: float
    chord: float
    aero_rp_in: tuple[float, float, float]
    eyepoint_in: tuple[float, float, float]
    thrusters: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = ()
    moment_functions: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    moment_frame: str = ""
    source: Path | None = None

    def body_from_rp(self, structural_in: ArrayLike) -> np.ndarray:
        """Structural points (in; (3,) or (n, 3)) as body-axis vectors from the AERORP (ft)."""
        d = np.asarray(structural_in, dtype=float) - np.asarray(self.aero_rp_in)
        return np.stack([-d[..., 0], d[..., 1], -d[..., 2]], axis=-1) * FT_PER_IN

    def xcg_fraction(self, cg_x_in: ArrayLike, moment_reference_xcg: float) -> np.ndarray:
        """Structural c.g. x (in) as a fraction of cbar aft of the MAC leading edge, with the
        AERORP placed at ``moment_reference_xcg`` of the chord (JSBSim does not place the MAC)."""
        aft = (np.asarray(cg_x_in, dtype=float) - self.aero_rp_in[0]) * FT_PER_IN
        return moment_reference_xcg + aft / self.chord


def _thrusters(root: XmlNode, folder: Path) -> tuple:
    propulsion = root.find("propulsion")
    if propulsion is None:
        return ()
    propulsion = resolve_include(propulsion, folder)
    out = []
    for engine in propulsion.findall("engine"):
        thruster = engine.find("thruster")
        if thruster is None:
            continue
        location = thruster.find("location")
        position = (0.0, 0.0, 0.0)
        if location is not None:
            if location.get("unit", "IN").upper() != "IN":
                raise FlightError(f"{location.where}: thruster location must be in inches")
            position = tuple(float(location.find(a).data) for a in "xyz")  # type: ignore[union-attr]
        angles = (0.0, 0.0, 0.0)
        orient = thruster.find("orient")
        if orient is not None:
            unit = orient.get("unit", "RAD").upper()
            if unit not in ("DEG", "RAD"):
                raise FlightError(f"{orient.where}: thruster orient unit {unit!r}")
            scale = 1.0 if unit == "DEG" else math.degrees(1.0)
            angles = tuple(
                scale * float(orient.find(a).data) if orient.find(a) is not None else 0.0  # type: ignore[union-attr]
                for a in ("roll", "pitch", "yaw")
            )
        out.append((position, angles))
    return tuple(out)


def _aerodynamics(source: AircraftSource) -> tuple[XmlNode, XmlNode]:
    root = read_xml(source.file, source.label)
    element = root.find("aerodynamics")
    if element is None:
        raise FlightError(f"{root.where}: the aircraft has no <aerodynamics>")
    return root, resolve_include(element, source.folder)


def read_aero_functions(aircraft: str) -> list[str]:
    """The property names of every named function of an aircraft's ``<aerodynamics>``."""
    _, aero = _aerodynamics(locate_aircraft(aircraft))
    return [n.get("name") for n in aero.iter() if n.tag == "function" and n.get("name")]


def read_layout(fdm: FGFDMExec, source: AircraftSource) -> JSBSimLayout:
    """The layout of a loaded aircraft: JSBSim's metrics, its file's thrusters and moment axes."""
    root, aero = _aerodynamics(source)
    functions: dict[str, tuple[str, ...]] = {}
    frame = ""
    for axis in aero.findall("axis"):
        name = axis.get("name").upper()
        if name in MOMENT_AXES:
            frame = frame or axis.get("frame")
            functions[MOMENT_AXES[name]] = tuple(
                f.get("name") for f in axis.findall("function") if f.get("name")
            )
    return JSBSimLayout(
        wing_area=float(fdm["metrics/Sw-sqft"]),
        span=float(fdm["metrics/bw-ft"]),
        chord=float(fdm["metrics/cbarw-ft"]),
        aero_rp_in=tuple(float(fdm[f"metrics/aero-rp-{a}-in"]) for a in "xyz"),  # type: ignore[arg-type]
        eyepoint_in=tuple(float(fdm[f"metrics/eyepoint-{a}-in"]) for a in "xyz"),  # type: ignore[arg-type]
        thrusters=_thrusters(root, source.folder),
        moment_functions=functions,
        moment_frame=frame,
        source=source.file,
    )


@dataclass(eq=False)
class JSBSimFlight:
    """What JSBSim computed along a case, one sample per step (JSBSim units).

    Attributes
    ----------
    case
        The case flown.
    layout
        JSBSim's geometry.
    data
        JSBSim property -> array (n,), plus ``time`` (from the end of the trim) and
        ``aero_rp/Cl``, ``aero_rp/Cm``, ``aero_rp/Cn``: the sums of the functions of each
        moment axis (lbf ft, about the AERORP).
    trim
        Trim results (alpha, throttle, elevator, fuel, weight).
    """

    case: FlightCase
    layout: JSBSimLayout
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


def fly(case: FlightCase, properties: Sequence[str] = ()) -> JSBSimFlight:
    """Trim the aircraft and fly the case's inputs, recording every step.

    Records :data:`RECORDED_PROPERTIES`, the moment-axis functions and ``properties`` (those
    JSBSim does not have are left out). The inputs for time ``t`` are set before the step that
    ends at ``t``.
    """
    jsbsim = import_jsbsim()
    source = locate_aircraft(case.aircraft)
    root = source.jsbsim_root or aircraft_root()
    with quiet_output():  # JSBSim prints its banner from C++ on creation
        fdm = jsbsim.FGFDMExec(str(root))
        fdm.set_debug_level(0)
        if source.folder.parent != root / "aircraft":
            fdm.set_aircraft_path(str(source.folder.parent))
        loaded = fdm.load_model(source.name)
    if not loaded:
        raise FlightError(f"JSBSim could not load aircraft {source.name}")
    dt = 1.0 / case.rate_hz
    fdm.set_dt(dt)
    fdm["simulation/integrator/rate/rotational"] = ROTATIONAL_INTEGRATORS[
        case.rotational_integrator
    ]
    gear = 1.0 if case.gear_down else 0.0
    for key, value in (("ic/h-sl-ft", case.altitude_ft), ("ic/vt-kts", case.true_airspeed_kts),
                       ("ic/gamma-deg", 0.0), ("ic/psi-true-deg", 0.0),
                       ("gear/gear-cmd-norm", gear), ("gear/gear-pos-norm", gear)):  # fmt: skip
        fdm[key] = value
    with quiet_output():
        fdm.run_ic()
        fdm["propulsion/set-running"] = -1
        try:
            fdm["simulation/do_simple_trim"] = 1
        except Exception as error:  # JSBSim raises its own TrimFailureException
            raise FlightError(f"case {case.name}: JSBSim trim failed ({error})") from None
    layout = read_layout(fdm, source)
    trim = {
        "alpha_deg": float(fdm["aero/alpha-deg"]),
        "throttle": float(fdm["fcs/throttle-cmd-norm"]),
        "elevator_rad": float(fdm["fcs/elevator-pos-rad"]),
        "fuel_lbs": float(fdm["propulsion/total-fuel-lbs"]),
        "weight_lbs": float(fdm["inertia/weight-lbs"]),
    }
    trimmed = {s.command: float(fdm[s.command]) for s in case.signals}
    manager = fdm.get_property_manager()
    names = list(dict.fromkeys([*RECORDED_PROPERTIES, *properties]))
    names = [n for n in names if manager.hasNode(n)]
    nodes = [manager.get_node(n) for n in names]
    moment_nodes = [
        [manager.get_node(n) for n in layout.moment_functions.get(axis, ()) if manager.hasNode(n)]
        for axis in ("Cl", "Cm", "Cn")
    ]
    steps = round(case.duration_s * case.rate_hz)
    values = np.empty((steps + 1, len(names)))
    sums = np.empty((steps + 1, 3))
    t0 = float(fdm["simulation/sim-time-sec"])
    with quiet_output():
        for k in range(steps + 1):
            values[k] = [node.get_double_value() for node in nodes]
            sums[k] = [sum(n.get_double_value() for n in axis) for axis in moment_nodes]
            if k == steps:
                break
            t_next = (k + 1) * dt
            for command, base in trimmed.items():
                signals = (s for s in case.signals if s.command == command)
                fdm[command] = base + sum(float(s.value(t_next)) for s in signals)
            fdm.run()
    data = {name: values[:, i].copy() for i, name in enumerate(names)}
    data["time"] = data["simulation/sim-time-sec"] - t0
    for i, axis in enumerate(("Cl", "Cm", "Cn")):
        data[f"aero_rp/{axis}"] = sums[:, i].copy()
    if not np.all(np.isfinite(values)):
        raise FlightError(f"case {case.name}: JSBSim's state became NaN or infinite")
    return JSBSimFlight(case=case, layout=layout, data=data, trim=trim)
