"""A JSBSim flight as a highalpha flight record, with JSBSim's own aerodynamics as the truth.

:func:`flight_record` turns a :class:`~highalpha.jsbsim.flight.JSBSimFlight` into a
:class:`~highalpha.flight.FlightRecord` (project units):

- gyros: JSBSim's inertial body rates ``velocities/{p,q,r}i-rad_sec``;
- accelerometer at the eye point (``metrics/eyepoint``): the specific force at the sample
  instant (:func:`eyepoint_specific_force`), not JSBSim's one-step-late ``a-pilot``;
- alpha and beta vanes and the airspeed probe at one point (default the AERORP), from JSBSim's
  c.g. air velocity plus ``omega x r``; qbar and Mach there;
- surfaces as the aerodynamic tables read them (:class:`SurfaceMap`): ``dh`` the elevator,
  ``da`` minus the aileron (JSBSim's positive aileron rolls right, highalpha's left), ``dr`` the
  rudder, ``dlef`` and ``dsb`` where the aircraft has them, in degrees;
- thrust ``forces/fbx-prop-lbs`` (the propulsive force along body x) and the whole propulsive
  force and moment about the c.g. in body axes (``thrust_fx`` ... ``thrust_n``, from
  ``forces/fb*-prop-lbs`` and ``moments/*-prop-lbsft``: propeller torque, p-factor and
  gyroscopic moments included), throttle position;
- every input of the imported build-up that an extraction's state does not give (surfaces and
  flaps under the build-up's names, ``alpha_dot``, a stall-hysteresis state, the
  propeller-induced velocity, the height over the span ...), in build-up units, as pass-through
  channels (:func:`model_input_channels`);
- weight (``inertia/mass-slugs`` g0), c.g. and inertias every step, ``Ixz = -inertia/ixz``
  (JSBSim's property is the tensor element, the negative of the product of inertia).

Positions are in the aircraft frame, origin at JSBSim's AERORP (structural ``d`` in inches ->
body ``(-dx, dy, -dz) / 12`` ft), the AERORP placed at ``moment_reference_xcg`` of the chord, so
``xcg = moment_reference_xcg + (x_cg - x_rp) / (12 cbar)``.

:func:`truth_frame` holds what a flight test never has: JSBSim's aerodynamic forces and moments
and their coefficients about the c.g. and the AERORP, the value of every aerodynamic function,
every input of the imported build-up, and JSBSim's states. :func:`write_flight` writes
``record.parquet`` (+ its channel map), ``record.truth.parquet`` and ``record.inputs.parquet``
(the pilot's commands).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from highalpha.aero.axes import transfer_moments
from highalpha.aircraft import STANDARD_GRAVITY_FT_S2, MassProperties
from highalpha.aircraft.aircraft_data import JSBSIM_MOMENT_REFERENCE_XCG
from highalpha.flight import QUANTITIES, FlightRecord, sidecar_path
from highalpha.jsbsim.flight import FlightError, JSBSimFlight
from highalpha.jsbsim.functions import InputUse
from highalpha.jsonvalue import JsonValue
from highalpha.state import CHANNELS as STATE_CHANNELS
from highalpha.state import DERIVED_INPUTS

__all__ = [
    "PROPULSION_CHANNELS",
    "RecordOptions",
    "SurfaceMap",
    "eyepoint_specific_force",
    "flight_record",
    "input_values",
    "local_flow",
    "mass_properties_at",
    "model_input_channels",
    "output_paths",
    "reference_coefficients",
    "truth_frame",
    "write_flight",
]

#: Position given to JSBSim's AERORP on the mean aerodynamic chord (fraction of cbar aft of its
#: leading edge) when nothing better is known; JSBSim models put it near the quarter chord. The
#: imported aircraft's data (:func:`highalpha.aircraft.load_aircraft`) place it there too.
MOMENT_REFERENCE_XCG = JSBSIM_MOMENT_REFERENCE_XCG


#: Record channel -> JSBSim property of the propulsive force (body axes) and its moment about
#: the c.g. (the simulator's recorded-propulsion channels have the same names and units).
PROPULSION_CHANNELS: dict[str, str] = {
    "thrust_fx": "forces/fbx-prop-lbs",
    "thrust_fy": "forces/fby-prop-lbs",
    "thrust_fz": "forces/fbz-prop-lbs",
    "thrust_l": "moments/l-prop-lbsft",
    "thrust_m": "moments/m-prop-lbsft",
    "thrust_n": "moments/n-prop-lbsft",
}


@dataclass(frozen=True)
class SurfaceMap:
    """Which JSBSim properties the record's surface channels are, and their signs.

    Each entry is ``quantity -> (property, factor)``: ``quantity = factor * property`` (a
    ``-rad`` property is turned to degrees first).
    """

    channels: Mapping[str, tuple[str, float]]

    @classmethod
    def for_inputs(cls, inputs: Mapping[str, InputUse]) -> SurfaceMap:
        """The map for an imported aircraft: the surface properties its aerodynamics read."""
        read = {alias for use in inputs.values() for alias in use.aliases}

        def first(*candidates: str) -> str:
            return next((c for c in candidates if c in read), candidates[-1])

        channels = {
            "dh": (first("fcs/elevator-pos-rad", "fcs/elevator-pos-deg"), 1.0),
            "da": (
                first(
                    "fcs/aileron-pos-rad",
                    "fcs/aileron-pos-deg",
                    "fcs/left-aileron-pos-deg",
                    "fcs/left-aileron-pos-rad",
                ),
                -1.0,
            ),
            "dr": (first("fcs/rudder-pos-rad", "fcs/rudder-pos-deg"), 1.0),
        }
        for quantity, stem in (("dlef", "lef"), ("dsb", "speedbrake")):
            for unit in ("rad", "deg"):
                if f"fcs/{stem}-pos-{unit}" in read:
                    channels[quantity] = (f"fcs/{stem}-pos-{unit}", 1.0)
        return cls(channels)

    def properties(self) -> tuple[str, ...]:
        """The JSBSim properties the map reads."""
        return tuple(p for p, _ in self.channels.values())

    def values(self, data: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The surface channels (deg) from recorded JSBSim data."""
        out = {}
        for quantity, (prop, factor) in self.channels.items():
            if prop not in data:
                raise FlightError(f"surface {quantity}: JSBSim has no property {prop!r}")
            value = np.degrees(data[prop]) if prop.endswith("-rad") else data[prop]
            out[quantity] = factor * value
        return out


@dataclass(frozen=True)
class RecordOptions:
    """How a JSBSim flight is written as a flight-test record (defaults: the correct way).

    The other settings reproduce mistakes an analyst could make, to measure their cost.

    Attributes
    ----------
    accelerometer
        ``"eyepoint"``: specific force at the eye point at the sample instant; ``"a_pilot"``:
        JSBSim's ``accelerations/a-pilot-*`` as they are (one step late); ``"cg"``: the
        non-gravitational force over mass at the c.g.
    air_data_in
        Vanes and airspeed probe position (structural in); ``None``: at the AERORP.
    mass_properties
        ``"per_step"`` or ``"initial"`` (held at their first value, ignoring fuel burn).
    ixz_sign
        +1: ``Ixz = -inertia/ixz-slugs_ft2``; -1 takes the property as Ixz.
    thrust
        ``"recorded"``: JSBSim's propulsive force and moment (``thrust_fx`` ... ``thrust_n``)
        and the body-x force ``thrust``; ``"x_force"``: ``thrust`` only (the extraction puts it
        on the aircraft data's thrust line); ``"none"``: left out.
    cg_in
        A fixed c.g. (structural in) recorded instead of JSBSim's ``inertia/cg-*-in``.
    moment_reference_xcg
        Where the AERORP is taken to be on the chord (fraction of cbar).
    """

    accelerometer: str = "eyepoint"
    air_data_in: tuple[float, float, float] | None = None
    mass_properties: str = "per_step"
    ixz_sign: int = 1
    thrust: str = "recorded"
    cg_in: tuple[float, float, float] | None = None
    moment_reference_xcg: float = MOMENT_REFERENCE_XCG

    def __post_init__(self) -> None:
        choices = {
            "accelerometer": ("eyepoint", "a_pilot", "cg"),
            "mass_properties": ("per_step", "initial"),
            "thrust": ("recorded", "x_force", "none"),
        }
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise FlightError(f"record option {name}={getattr(self, name)!r}; use {allowed}")
        if self.ixz_sign not in (1, -1):
            raise FlightError(f"record option ixz_sign must be +1 or -1, got {self.ixz_sign!r}")
        if self.accelerometer == "cg" and self.air_data_in is not None:
            raise FlightError("record option accelerometer='cg' puts every sensor at the c.g.")


def local_flow(flight: JSBSimFlight, position_in: Sequence[float]) -> tuple[np.ndarray, ...]:
    """Alpha vane, beta vane (deg), airspeed (ft/s) and qbar (psf) at a point on the airframe.

    The local air velocity is JSBSim's c.g. air velocity plus ``omega x r`` (``r`` from the
    moving c.g.; air-relative body rates).
    """
    d = flight.data
    velocity = np.stack([d[f"velocities/{a}-aero-fps"] for a in "uvw"], axis=1)
    omega = np.stack([d[f"velocities/{a}-aero-rad_sec"] for a in "pqr"], axis=1)
    arm = flight.layout.body_from_rp(position_in)[None, :] - flight.cg_ft
    local = velocity + np.cross(omega, arm)
    speed = np.linalg.norm(local, axis=1)
    alpha = np.degrees(np.arctan2(local[:, 2], local[:, 0]))
    beta = np.degrees(np.arcsin(local[:, 1] / speed))
    qbar = d["aero/qbar-psf"] * (speed / d["velocities/vt-fps"]) ** 2
    return alpha, beta, speed, qbar


def eyepoint_specific_force(flight: JSBSimFlight) -> np.ndarray:
    """Specific force at the eye point at each sample instant (n, 3), body axes, ft/s^2.

    ``a_e = F / m + omegadot x r + omega x (omega x r)``, with ``F`` JSBSim's non-gravitational
    force (``forces/fb*-total-lbs``), ``m`` its mass, inertial rates and their derivatives, and
    ``r`` the eye point from the current c.g.: JSBSim's own ``a-pilot`` formula (FGAuxiliary) at
    the right instant.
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


def mass_properties_at(
    flight: JSBSimFlight, index: int = 0, moment_reference_xcg: float = MOMENT_REFERENCE_XCG
) -> MassProperties:
    """JSBSim's mass properties at one sample, in highalpha's conventions (``Ixz = -property``,
    weight ``= mass g0``, c.g. from the AERORP in body axes)."""
    d = flight.data
    cg = flight.cg_ft[index]
    return MassProperties(
        weight=float(d["inertia/mass-slugs"][index] * STANDARD_GRAVITY_FT_S2),
        ixx=float(d["inertia/ixx-slugs_ft2"][index]),
        iyy=float(d["inertia/iyy-slugs_ft2"][index]),
        izz=float(d["inertia/izz-slugs_ft2"][index]),
        ixz=float(-d["inertia/ixz-slugs_ft2"][index]),
        xcg=float(flight.layout.xcg_fraction(d["inertia/cg-x-in"][index], moment_reference_xcg)),
        ycg=float(cg[1]),
        zcg=float(cg[2]),
    )


def input_values(flight: JSBSimFlight, inputs: Mapping[str, InputUse]) -> dict[str, np.ndarray]:
    """Each build-up input along the flight in build-up units, where JSBSim recorded it."""
    d = flight.data
    out = {}
    for use_name, use in inputs.items():
        readback = use.spec.readback
        if readback in d:
            out[use_name] = d[readback] * use.spec.readback_scale
            continue
        alias = next((a for a in use.aliases.values() if a.property in d and not a.absolute), None)
        if alias is not None:
            out[use_name] = d[alias.property] / alias.factor
    return out


def model_input_channels(
    flight: JSBSimFlight, inputs: Mapping[str, InputUse]
) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The build-up inputs a record carries as channels, and their units.

    Every input except those an extraction's aerodynamic state gives (flow angles, rates,
    airspeed, qbar, Mach; the density from qbar and V) and those that are quantities of the
    record vocabulary.

    Raises
    ------
    FlightError
        JSBSim did not record an input (fly with the import's input properties).
    """
    values = input_values(flight, inputs)
    channels: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for name, use in inputs.items():
        if name in STATE_CHANNELS or name in DERIVED_INPUTS or name in QUANTITIES:
            continue
        if name not in values:
            raise FlightError(
                f"flight {flight.case.name}: JSBSim recorded none of {use.spec.readback!r}, "
                f"{sorted(use.aliases)} for model input {name!r}"
            )
        channels[name] = values[name]
        units[name] = use.spec.unit
    return channels, units


def flight_record(
    flight: JSBSimFlight,
    options: RecordOptions | None = None,
    surfaces: SurfaceMap | None = None,
    aircraft: str | None = None,
    inputs: Mapping[str, InputUse] | None = None,
) -> FlightRecord:
    """The JSBSim flight as a :class:`~highalpha.flight.FlightRecord` (module docstring);
    ``inputs``: the imported build-up's, recorded as pass-through channels."""
    options = options or RecordOptions()
    surfaces = surfaces or SurfaceMap(
        {
            "dh": ("fcs/elevator-pos-rad", 1.0),
            "da": ("fcs/left-aileron-pos-rad", -1.0),
            "dr": ("fcs/rudder-pos-rad", 1.0),
        }
    )
    d = flight.data
    layout = flight.layout
    n = len(flight)
    if n < 10:
        raise FlightError(f"flight {flight.case.name}: {n} samples is too short to record")
    mass = d["inertia/mass-slugs"]
    channels: dict[str, np.ndarray] = {
        "time": d["time"],
        "p": d["velocities/pi-rad_sec"],
        "q": d["velocities/qi-rad_sec"],
        "r": d["velocities/ri-rad_sec"],
        "altitude": d["position/h-sl-ft"],
        "phi": np.degrees(d["attitude/phi-rad"]),
        "theta": np.degrees(d["attitude/theta-rad"]),
        "psi": np.degrees(d["attitude/psi-rad"]),
        **surfaces.values(d),
    }
    if "fcs/throttle-pos-norm" in d:
        channels["throttle"] = d["fcs/throttle-pos-norm"]
    sensors: dict[str, JsonValue] = {"unit": "ft", "reference": "aircraft"}
    eyepoint = [float(v) for v in layout.body_from_rp(layout.eyepoint_in)]
    if options.accelerometer == "eyepoint":
        specific_force = eyepoint_specific_force(flight)
        channels |= {f"a{a}": specific_force[:, i] for i, a in enumerate("xyz")}
        sensors["accelerometer"] = eyepoint
    elif options.accelerometer == "a_pilot":
        channels |= {f"a{a}": d[f"accelerations/a-pilot-{a}-ft_sec2"] for a in "xyz"}
        sensors["accelerometer"] = eyepoint
    else:
        channels |= {f"a{a}": d[f"forces/fb{a}-total-lbs"] / mass for a in "xyz"}
        sensors |= {"reference": "cg", "accelerometer": [0.0, 0.0, 0.0]}
    if options.accelerometer == "cg":
        sensors |= {"alpha_vane": [0.0, 0.0, 0.0], "beta_vane": [0.0, 0.0, 0.0]}
        channels |= {
            "alpha_vane": np.degrees(d["aero/alpha-rad"]),
            "beta_vane": np.degrees(d["aero/beta-rad"]),
            "V": d["velocities/vt-fps"],
            "qbar": d["aero/qbar-psf"],
            "mach": d["velocities/mach"],
        }
    else:
        point = options.air_data_in if options.air_data_in is not None else layout.aero_rp_in
        alpha, beta, speed, qbar = local_flow(flight, point)
        channels |= {
            "alpha_vane": alpha,
            "beta_vane": beta,
            "V": speed,
            "qbar": qbar,
            "mach": d["velocities/mach"] * speed / d["velocities/vt-fps"],
        }
        boom = [float(v) for v in layout.body_from_rp(point)]
        sensors |= {"alpha_vane": boom, "beta_vane": boom, "airspeed_probe": boom}
    constants: dict[str, float] = {"engine_momentum": 0.0}
    if options.thrust in ("recorded", "x_force"):
        channels["thrust"] = d["forces/fbx-prop-lbs"]
    if options.thrust == "recorded":
        channels |= {name: d[prop] for name, prop in PROPULSION_CHANNELS.items()}
    elif options.thrust == "none":
        constants["thrust"] = 0.0
    model_channels, units = model_input_channels(flight, inputs or {})
    channels |= model_channels
    if options.cg_in is None:
        cg = flight.cg_ft
        xcg = layout.xcg_fraction(d["inertia/cg-x-in"], options.moment_reference_xcg)
    else:
        cg = np.broadcast_to(layout.body_from_rp(options.cg_in), (n, 3))
        xcg = np.full(n, float(layout.xcg_fraction(options.cg_in[0], options.moment_reference_xcg)))
    mass_channels = {
        "weight": mass * STANDARD_GRAVITY_FT_S2,
        "xcg": xcg,
        "ycg": cg[:, 1],
        "zcg": cg[:, 2],
        "Ixx": d["inertia/ixx-slugs_ft2"],
        "Iyy": d["inertia/iyy-slugs_ft2"],
        "Izz": d["inertia/izz-slugs_ft2"],
        "Ixz": -options.ixz_sign * d["inertia/ixz-slugs_ft2"],
    }
    if options.mass_properties == "per_step":
        channels |= mass_channels
    else:
        constants |= {name: float(values[0]) for name, values in mass_channels.items()}
    return FlightRecord.from_arrays(
        channels,
        sensors=sensors,
        constants=constants,
        units=units,
        aircraft=aircraft or f"jsbsim-{Path(flight.case.aircraft).name}",
        flight=f"JSBSim {flight.case.aircraft}",
        test_point=flight.case.name,
        description=flight.case.description,
    )


def reference_coefficients(flight: JSBSimFlight, about: str = "cg") -> dict[str, np.ndarray]:
    """JSBSim's aerodynamic coefficients in body axes (``qbar = aero/qbar-psf``, JSBSim's S, b,
    cbar).

    ``about="cg"``: moments ``moments/{l,m,n}-aero-lbsft`` (about the current c.g.);
    ``"aero_rp"``: the sums of the functions of the ROLL, PITCH and YAW axes (about the AERORP;
    body axes when the aircraft's moment axes are); ``"aero_rp_transfer"``: the c.g. moments
    moved to the AERORP (``M_rp = M_cg - r x F``, ``r`` the AERORP from the c.g.).
    """
    d = flight.data
    layout = flight.layout
    scale = d["aero/qbar-psf"] * layout.wing_area
    out = {f"C{a.upper()}": d[f"forces/fb{a}-aero-lbs"] / scale for a in "xyz"}
    if about in ("cg", "aero_rp_transfer"):
        moments = [d[f"moments/{a}-aero-lbsft"] for a in "lmn"]
    elif about == "aero_rp":
        moments = [d[f"aero_rp/{c}"] for c in ("Cl", "Cm", "Cn")]
    else:
        raise FlightError(f"moments about {about!r}: use 'cg', 'aero_rp' or 'aero_rp_transfer'")
    out["Cl"] = moments[0] / (scale * layout.span)
    out["Cm"] = moments[1] / (scale * layout.chord)
    out["Cn"] = moments[2] / (scale * layout.span)
    if about == "aero_rp_transfer":
        out = transfer_moments(out, flight.cg_ft, layout.span, layout.chord)
    return out


def truth_frame(flight: JSBSimFlight, inputs: Mapping[str, InputUse] | None = None) -> pd.DataFrame:
    """JSBSim's truth along the flight, one row per record sample.

    Columns: ``time``; ``CX`` ... ``Cn`` about the AERORP (``Cl_cg``, ``Cm_cg``, ``Cn_cg``: about
    the c.g.); every recorded JSBSim property under its own name (forces in lbf, moments about
    the c.g. in lbf ft, each aerodynamic function's value); and, given the imported aircraft's
    ``inputs``, each input of its build-up in build-up units (``input:alpha`` ...), so the
    database can be evaluated along the flight.
    """
    d = flight.data
    columns: dict[str, np.ndarray] = {"time": d["time"]}
    columns |= reference_coefficients(flight, "aero_rp_transfer")
    about_cg = reference_coefficients(flight, "cg")
    columns |= {f"{k}_cg": about_cg[k] for k in ("Cl", "Cm", "Cn")}
    columns |= {f"input:{k}": v for k, v in input_values(flight, inputs or {}).items()}
    columns |= {name: values for name, values in d.items() if name != "time"}
    return pd.DataFrame(columns)


def output_paths(out: str | os.PathLike[str]) -> dict[str, Path]:
    """The files :func:`write_flight` writes for ``out``; an error if any of them exists."""
    target = Path(out)
    stem = target.name.rsplit(".", 1)[0]
    paths = {
        "record": target,
        "channel_map": sidecar_path(target),
        "truth": target.with_name(f"{stem}.truth.parquet"),
        "inputs": target.with_name(f"{stem}.inputs.parquet"),
    }
    for path in paths.values():
        if path.exists():
            raise FileExistsError(f"{path}: exists; not overwriting")
    return paths


def write_flight(
    flight: JSBSimFlight,
    out: str | os.PathLike[str],
    options: RecordOptions | None = None,
    surfaces: SurfaceMap | None = None,
    inputs: Mapping[str, InputUse] | None = None,
) -> dict[str, Path]:
    """Write ``out`` (record + channel map), ``<stem>.truth.parquet``, ``<stem>.inputs.parquet``.

    Nothing is written if any of them exists; the files are written to a temporary folder first.
    """
    paths = output_paths(out)
    target = paths["record"]
    record = flight_record(flight, options, surfaces, inputs=inputs)
    truth = truth_frame(flight, inputs)
    commands = sorted({s.command for s in flight.case.signals})
    pilot = pd.DataFrame(
        {"time": flight.data["time"]} | {c: flight.data[c] for c in commands if c in flight.data}
    )
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    try:
        record.write(staging / target.name)
        truth.to_parquet(staging / paths["truth"].name, index=False)
        pilot.to_parquet(staging / paths["inputs"].name, index=False)
        for path in paths.values():
            os.replace(staging / path.name, path)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return paths
