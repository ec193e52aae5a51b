"""The quantity vocabulary of flight-test records, unit conversion and the channel-map file.

Quantities
----------
:data:`QUANTITIES` is the one place where every measured or derived quantity of a flight record is
named, with its project unit (from :data:`highalpha.units.UNITS`, the one table of project units),
whether a record must have it, a
physical range (values outside are flagged, never changed) and, for optional quantities, the value
assumed when absent. Conventions: body axes x forward, y right, z down; rates are inertial body
rates from the gyros; ``ax, ay, az`` are the specific force (what an accelerometer reads, gravity
excluded) at the accelerometer, so level 1-g flight reads ``az = -32.17 ft/s^2``.

Channel map
-----------
A small YAML file says which column of a data file is which quantity and in which unit::

    format: highalpha-channel-map/1
    aircraft: f16                      # name or path for highalpha.aircraft.load_aircraft
                                       #   (a relative path: from the map's folder)
    flight: FT-0421                    # identifiers (free text)
    test_point: TP-07 wind-up turn
    description: ...
    file: {format: csv}                # optional: csv | parquet | hdf5 | mat (else by suffix);
                                       #   hdf5: group / dataset, mat: variable (a struct)
    sample_rate: {value: 100, unit: Hz}            # optional; checked against the time channel
    channels:
      time:       {column: TIME, unit: s}
      alpha_vane: {column: AOA, unit: deg, noise: 0.1}      # noise: 1-sigma, in `unit`
      V:          {column: VT, unit: kts, lag: 0.05}        # lag: first-order time constant
                                                            #   of the sensor (s), compensated
      az:         {column: NZ, unit: g, scale: -1}          # value = scale * column + offset
      ...
    constants:                         # quantities held constant over the record
      weight: {value: 21000, unit: lbf}
    mass_properties_from: aircraft     # optional: absent mass properties from the aircraft data
    sensors:
      unit: ft
      reference: aircraft              # positions from the moment reference point (aircraft
                                       #   frame of highalpha.aircraft.geometry) | cg
      accelerometer: [x, y, z]         # body axes: x forward, y right, z down
      alpha_vane: [x, y, z]
      beta_vane: [x, y, z]
      airspeed_probe: [x, y, z]        # optional; without it V is the c.g. airspeed
      beta_vane_kind: sideslip         # sideslip: asin(v/V) (default) | flank: atan(v/u)

A channel whose name is not a quantity of the vocabulary is a *pass-through* channel: it is
kept as recorded, in its declared unit, with no range check, and reaches the aerodynamic model
when the model has an input of that name (an aircraft's own surfaces such as ``elevator`` or
``canard``, a flap, a recorded state such as ``alpha_dot``); its name must be an identifier.

Units are the unit strings of :mod:`highalpha.units` (pint expressions with the flight-test
spellings: ``g`` is standard gravity, ``cbar`` / ``%cbar`` / ``%MAC`` fractions / percent of the
mean aerodynamic chord, ``psf`` lbf/ft^2, ``kts`` knots). A mass unit given for ``weight`` is read
as a mass (W = m g0). An angle quantity needs an angle unit and a Mach number or throttle must not
have one (``1/s`` does not pass for a roll rate).
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from numpy.typing import ArrayLike

from highalpha import units
from highalpha.flight.errors import ChannelMapError, UnitError
from highalpha.jsonvalue import JsonValue
from highalpha.safeyaml import brief, load_yaml_text
from highalpha.units import Conversion

__all__ = [
    "CHANNEL_MAP_FORMAT",
    "CONSTANT_QUANTITIES",
    "DERIVABLE",
    "MASS_PROPERTY_QUANTITIES",
    "OPTIONAL",
    "QUANTITIES",
    "REQUIRED",
    "SENSORS",
    "ChannelMap",
    "ChannelSpec",
    "ConstantSpec",
    "Quantity",
    "SensorLayout",
    "channel_conversion",
    "conversion",
    "convert",
    "is_passthrough",
    "length_factor",
    "load_channel_map",
    "parse_channel_map",
    "parse_sensors",
    "quantity_table",
]

CHANNEL_MAP_FORMAT = "highalpha-channel-map/1"

#: A record must have the quantity (recorded, or held as a constant for mass properties).
REQUIRED = "required"
#: Needed, but derivable from other channels (e.g. Mach from V and altitude).
DERIVABLE = "derivable"
#: Optional: absent means the documented default (or "not available" when it has none).
OPTIONAL = "optional"

#: Sensors whose body-axis positions a channel map gives.
SENSORS = ("accelerometer", "alpha_vane", "beta_vane", "airspeed_probe")


@dataclass(frozen=True)
class Quantity:
    """One quantity of the vocabulary.

    Attributes
    ----------
    name
        Quantity name, as used in channel maps, records and the aerodynamic state.
    unit
        Project unit (pint spelling, ``cbar`` for fractions of the mean aerodynamic chord).
    requirement
        :data:`REQUIRED`, :data:`DERIVABLE` or :data:`OPTIONAL`.
    description
        Meaning and sign convention.
    low, high
        Physical range in the project unit: values outside are flagged, not changed.
    default
        Value taken when an optional quantity is absent (``None``: no default).
    """

    name: str
    unit: str
    requirement: str
    description: str
    low: float = -math.inf
    high: float = math.inf
    default: float | None = None


def _q(
    name: str,
    requirement: str,
    description: str,
    low: float = -math.inf,
    high: float = math.inf,
    default: float | None = None,
) -> Quantity:
    return Quantity(name, units.UNITS[name], requirement, description, low, high, default)


_VOCABULARY = (
    _q("time", REQUIRED, "time of the sample (any origin), strictly increasing"),
    _q("alpha_vane", REQUIRED,
       "angle of attack at the alpha vane, atan2(w, u) of the local flow (calibrated)", -90, 90),
    _q("beta_vane", REQUIRED,
       "sideslip at the beta vane: asin(v/V) of the local flow, or atan2(v, u) for a flank vane",
       -90, 90),
    _q("V", DERIVABLE, "true airspeed at the airspeed probe", 0, 3000),
    _q("mach", OPTIONAL, "Mach number (derived from V and altitude when possible)", 0, 3),
    _q("qbar", DERIVABLE, "dynamic pressure (compressible form not assumed)", 0, 3000),
    _q("altitude", OPTIONAL,
       "geometric altitude above mean sea level (US 1976 standard day for derivations)",
       -2000, 100_000),
    _q("p", REQUIRED, "body-axis roll rate (gyro), inertial", -10, 10),
    _q("q", REQUIRED, "body-axis pitch rate (gyro), inertial", -10, 10),
    _q("r", REQUIRED, "body-axis yaw rate (gyro), inertial", -10, 10),
    _q("ax", REQUIRED, "specific force along body x at the accelerometer", -650, 650),
    _q("ay", REQUIRED, "specific force along body y at the accelerometer", -650, 650),
    _q("az", REQUIRED,
       "specific force along body z at the accelerometer (-g0 in level flight)", -650, 650),
    _q("phi", OPTIONAL, "bank angle", -180, 180),
    _q("theta", OPTIONAL, "pitch attitude", -90, 90),
    _q("psi", OPTIONAL, "heading", -360, 360),
    _q("dh", REQUIRED, "symmetric stabilator, positive trailing edge down", -30, 30),
    _q("da", REQUIRED, "aileron (flaperon), positive for left roll", -25, 25),
    _q("dr", REQUIRED, "rudder, positive for left yaw", -35, 35),
    _q("dlef", OPTIONAL, "leading-edge flap, positive down", -5, 30, 0.0),
    _q("dsb", OPTIONAL, "speed brake", -5, 65, 0.0),
    _q("nozzle_pitch", OPTIONAL,
       "thrust-vectoring pitch deflection dp, positive jet down (nose-down moment)", -30, 30, 0.0),
    _q("nozzle_yaw", OPTIONAL,
       "thrust-vectoring yaw deflection dy, positive jet left (nose-left moment)", -30, 30, 0.0),
    _q("pitch_force", OPTIONAL, "longitudinal stick force, positive aft (pull)", -200, 200),
    _q("roll_force", OPTIONAL, "lateral stick force, positive right", -100, 100),
    _q("pedal_force", OPTIONAL, "pedal force, positive right pedal (nose right)", -500, 500),
    _q("pitch_stick", OPTIONAL, "longitudinal stick position, positive aft", -10, 10),
    _q("roll_stick", OPTIONAL, "lateral stick position, positive right", -10, 10),
    _q("pedal_position", OPTIONAL, "pedal position, positive right pedal", -10, 10),
    _q("nozzle_pitch_command", OPTIONAL,
       "pilot thrust-vectoring pitch command (through the FCS), positive jet down", -30, 30),
    _q("nozzle_yaw_command", OPTIONAL,
       "pilot thrust-vectoring yaw command (through the FCS), positive jet left", -30, 30),
    _q("speed_brake_command", OPTIONAL, "speed-brake command (through the FCS)", -5, 65),
    _q("tv_switch", OPTIONAL, "thrust-vectoring mode switch, 1 engaged, 0 off", 0, 1),
    _q("throttle", OPTIONAL, "throttle position 0..1 (engine model input)", 0, 1),
    _q("power", OPTIONAL,
       "engine power level 0..100 % (50 military; engine model input)", 0, 100),
    _q("thrust", OPTIONAL, "net thrust turned by the nozzle", -5_000, 40_000),
    _q("ram_drag", OPTIONAL, "ram drag along -x (when thrust is gross thrust)", 0, 20_000,
       0.0),
    _q("engine_momentum", OPTIONAL,
       "engine angular momentum along +x body (default: the aircraft data)", -2_000, 2_000),
    _q("thrust_fx", OPTIONAL, "propulsive force along body x (all engines, recorded)",
       -200_000, 400_000),
    _q("thrust_fy", OPTIONAL, "propulsive force along body y", -100_000, 100_000),
    _q("thrust_fz", OPTIONAL, "propulsive force along body z", -200_000, 200_000),
    _q("thrust_l", OPTIONAL,
       "propulsive rolling moment about the c.g. (propeller torque, gyroscopic, offset thrust)",
       -1e7, 1e7),
    _q("thrust_m", OPTIONAL, "propulsive pitching moment about the c.g.", -1e7, 1e7),
    _q("thrust_n", OPTIONAL,
       "propulsive yawing moment about the c.g. (p-factor, engine out)", -1e7, 1e7),
    _q("weight", REQUIRED, "gross weight at standard gravity", 100, 2_000_000),
    _q("xcg", REQUIRED, "c.g., fraction of cbar aft of the MAC leading edge", 0, 1),
    _q("ycg", OPTIONAL, "c.g. lateral offset from the reference point, right", -5, 5, 0.0),
    _q("zcg", OPTIONAL, "c.g. vertical offset from the reference point, down", -5, 5, 0.0),
    _q("Ixx", REQUIRED, "roll moment of inertia about the c.g.", 10, 1e8),
    _q("Iyy", REQUIRED, "pitch moment of inertia about the c.g.", 10, 1e8),
    _q("Izz", REQUIRED, "yaw moment of inertia about the c.g.", 10, 1e8),
    _q("Ixz", REQUIRED, "product of inertia, integral of x z dm", -1e7, 1e7),
)  # fmt: skip

#: Every quantity by name, in a stable order.
QUANTITIES: dict[str, Quantity] = {q.name: q for q in _VOCABULARY}
#: Mass-property quantities (may be held constant; may come from the aircraft data on request).
MASS_PROPERTY_QUANTITIES = ("weight", "xcg", "ycg", "zcg", "Ixx", "Iyy", "Izz", "Ixz")
#: Quantities that may be given as constants in a channel map.
CONSTANT_QUANTITIES = (*MASS_PROPERTY_QUANTITIES, "engine_momentum", "ram_drag", "dlef", "dsb",
                       "nozzle_pitch", "nozzle_yaw", "altitude", "thrust")  # fmt: skip


def quantity_table() -> str:
    """The vocabulary as a plain-text table (name, unit, requirement, range, default)."""
    rows = [f"{'name':16s} {'unit':12s} {'need':9s} {'range':>22s}  default  description"]
    for q in QUANTITIES.values():
        span = f"{q.low:g}..{q.high:g}"
        default = "" if q.default is None else f"{q.default:g}"
        rows.append(
            f"{q.name:16s} {q.unit:12s} {q.requirement:9s} {span:>22s}  {default:7s}  "
            f"{q.description}"
        )
    return "\n".join(rows)


# -- units ---------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=512)
def _conversion(unit: str, target: str, quantity_name: str) -> Conversion:
    try:
        if quantity_name == "weight" and str(units.parse(unit).dimensionality) == "[mass]":
            # A weight recorded as a mass: W = m g0 (the project's weight is at standard gravity).
            mass = units.conversion(unit, "lb", quantity_name)
            return Conversion(mass.factor, mass.offset)
        return units.conversion(unit, target, quantity_name)
    except units.UnitError as error:
        raise UnitError(str(error)) from None


def convert(values: ArrayLike, unit: str, quantity: str) -> ArrayLike:
    """``values`` in ``unit`` converted to the project unit of ``quantity`` (numpy in, numpy out).

    Raises
    ------
    UnitError
        Unknown unit, or a unit of the wrong kind for the quantity.
    """
    return conversion(unit, quantity)(values)


def conversion(unit: str, quantity: str) -> Conversion:
    """The linear map from ``unit`` to the project unit of ``quantity`` (see :func:`convert`)."""
    if quantity not in QUANTITIES:
        raise ChannelMapError(f"unknown quantity {brief(quantity)}")
    return _conversion(str(unit), QUANTITIES[quantity].unit, quantity)


def is_passthrough(name: str) -> bool:
    """True for a channel name outside the vocabulary (kept as recorded, in its own unit)."""
    return name not in QUANTITIES


def channel_conversion(unit: str, name: str) -> Conversion:
    """The map a channel's values go through: to the project unit for a quantity of the
    vocabulary, none for a pass-through channel (kept in its declared ``unit``)."""
    if name in QUANTITIES:
        return conversion(unit, name)
    if not str(name).isidentifier():
        raise ChannelMapError(
            f"channel {brief(name)}: not a quantity of the vocabulary, nor a name a model input "
            "can have (letters, digits, underscores)"
        )
    try:
        units.parse(str(unit))
    except units.UnitError as error:
        raise UnitError(str(error)) from None
    return Conversion(1.0, 0.0)


def length_factor(unit: str) -> float:
    """Feet per ``unit`` for sensor positions."""
    return _conversion(str(unit), "ft", "sensor position").factor


# -- channel map ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class ChannelSpec:
    """Where one quantity is in the data file and how to read it.

    ``value = scale * column + offset`` in ``unit``, then converted to the project unit.
    ``noise`` is the 1-sigma white-noise figure of the channel in ``unit`` (None: unknown);
    ``lag`` the first-order time constant of its sensor in s (None: none declared), which the
    extraction removes from the air-data channels.
    """

    quantity: str
    column: str
    unit: str
    scale: float = 1.0
    offset: float = 0.0
    noise: float | None = None
    lag: float | None = None


@dataclass(frozen=True)
class ConstantSpec:
    """A quantity held constant over the record (``value`` in ``unit``; ``noise`` 1-sigma)."""

    quantity: str
    value: float
    unit: str
    noise: float | None = None


@dataclass(frozen=True)
class SensorLayout:
    """Body-axis positions of the sensors (ft) and what they are measured from.

    Attributes
    ----------
    positions
        Sensor name -> (x, y, z) in ft, body axes (x forward, y right, z down).
    reference
        ``"aircraft"``: from the moment reference point (the aircraft reference frame of
        :mod:`highalpha.aircraft.geometry`, so the lever arm is ``position - cg_position``);
        ``"cg"``: from the flight c.g. (the lever arm is the position itself).
    beta_vane_kind
        ``"sideslip"``: the beta vane reads asin(v/V) of its local flow; ``"flank"``: atan2(v, u).
    """

    positions: Mapping[str, tuple[float, float, float]]
    reference: str = "aircraft"
    beta_vane_kind: str = "sideslip"

    def position(self, sensor: str) -> np.ndarray | None:
        """Position of a sensor (ft), or None when the map does not give it."""
        value = self.positions.get(sensor)
        return None if value is None else np.asarray(value, dtype=float)

    def to_dict(self) -> dict[str, JsonValue]:
        """Channel-map form (ft)."""
        out: dict[str, JsonValue] = {"unit": "ft", "reference": self.reference}
        out |= {name: [float(v) for v in pos] for name, pos in self.positions.items()}
        out["beta_vane_kind"] = self.beta_vane_kind
        return out


@dataclass(frozen=True)
class ChannelMap:
    """A parsed channel-map file (see the module docstring for the format)."""

    channels: Mapping[str, ChannelSpec]
    constants: Mapping[str, ConstantSpec]
    sensors: SensorLayout
    aircraft: str = "f16"
    flight: str = ""
    test_point: str = ""
    description: str = ""
    file_options: Mapping[str, str] = field(default_factory=dict)
    sample_rate: float | None = None
    mass_properties_from: str | None = None
    source: Path | None = None
    corrections: Mapping[str, JsonValue] = field(default_factory=dict)

    def to_dict(self) -> dict[str, JsonValue]:
        """The YAML document of this map."""
        document: dict[str, JsonValue] = {
            "format": CHANNEL_MAP_FORMAT,
            "aircraft": self.aircraft,
            "flight": self.flight,
            "test_point": self.test_point,
            "description": self.description,
        }
        if self.file_options:
            document["file"] = dict(self.file_options)
        if self.sample_rate is not None:
            document["sample_rate"] = {"value": float(self.sample_rate), "unit": "Hz"}
        channels: dict[str, JsonValue] = {}
        for name, spec in self.channels.items():
            entry: dict[str, JsonValue] = {"column": spec.column, "unit": spec.unit}
            if spec.scale != 1.0:
                entry["scale"] = spec.scale
            if spec.offset != 0.0:
                entry["offset"] = spec.offset
            if spec.noise is not None:
                entry["noise"] = spec.noise
            if spec.lag is not None:
                entry["lag"] = spec.lag
            channels[name] = entry
        document["channels"] = channels
        if self.constants:
            document["constants"] = {
                name: {"value": c.value, "unit": c.unit}
                | ({} if c.noise is None else {"noise": c.noise})
                for name, c in self.constants.items()
            }
        if self.mass_properties_from:
            document["mass_properties_from"] = self.mass_properties_from
        document["sensors"] = self.sensors.to_dict()
        if self.corrections:
            document["corrections"] = dict(self.corrections)
        return document

    def to_yaml(self) -> str:
        """YAML text of :meth:`to_dict`."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None)


_TOP_KEYS = {
    "format", "aircraft", "flight", "test_point", "description", "file", "sample_rate",
    "channels", "constants", "sensors", "mass_properties_from", "corrections",
}  # fmt: skip
_CHANNEL_KEYS = {"column", "unit", "scale", "offset", "noise", "lag"}
_CONSTANT_KEYS = {"value", "unit", "noise"}


def _number(where: str, value: object, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ChannelMapError(f"{where} must be a finite number, got {brief(value)}")
    if positive and value < 0:
        raise ChannelMapError(f"{where} must not be negative, got {brief(value)}")
    return float(value)


def _check_unit(where: str, unit: object, quantity: str) -> str:
    if not isinstance(unit, str | int | float):
        raise ChannelMapError(f"{where}: unit must be a string, got {brief(unit)}")
    try:
        channel_conversion(str(unit), quantity)
    except UnitError as error:
        raise UnitError(f"{where}: {error}") from None
    return str(unit)


def parse_channel_map(document: object, source: str | os.PathLike[str] | None = None) -> ChannelMap:
    """A :class:`ChannelMap` from a loaded YAML document; ``source`` names it in errors."""
    label = str(source) if source is not None else "channel map"
    if not isinstance(document, dict):
        raise ChannelMapError(f"{label}: not a mapping (a channel map is a YAML mapping)")
    if document.get("format") != CHANNEL_MAP_FORMAT:
        raise ChannelMapError(
            f"{label}: format is {brief(document.get('format'))}, expected {CHANNEL_MAP_FORMAT!r}"
        )
    unknown = sorted(set(document) - _TOP_KEYS)
    if unknown:
        raise ChannelMapError(f"{label}: unknown key {brief(unknown[0])}")

    raw_channels = document.get("channels")
    if not isinstance(raw_channels, dict) or not raw_channels:
        raise ChannelMapError(f"{label}: needs a 'channels' mapping")
    channels: dict[str, ChannelSpec] = {}
    columns: dict[str, str] = {}
    for name, entry in raw_channels.items():
        where = f"{label}: channels.{name}"
        if not isinstance(name, str) or not (name in QUANTITIES or name.isidentifier()):
            raise ChannelMapError(
                f"{where}: not a quantity of the vocabulary (highalpha.flight.QUANTITIES), nor a "
                "pass-through name (letters, digits, underscores)"
            )
        if not isinstance(entry, dict):
            raise ChannelMapError(f"{where}: must be a mapping with 'column' and 'unit'")
        extra = sorted(set(entry) - _CHANNEL_KEYS)
        if extra:
            raise ChannelMapError(f"{where}: unknown key {brief(extra[0])}")
        column = entry.get("column")
        if not isinstance(column, str | int) or str(column) == "":
            raise ChannelMapError(f"{where}: needs a 'column' name")
        if "unit" not in entry:
            example = f" (e.g. {QUANTITIES[name].unit!r})" if name in QUANTITIES else ""
            raise ChannelMapError(f"{where}: needs a 'unit'{example}")
        if str(column) in columns:
            raise ChannelMapError(
                f"{where}: column {brief(column)} is already mapped to {columns[str(column)]}"
            )
        columns[str(column)] = name
        unit = _check_unit(where, entry["unit"], name)
        channels[name] = ChannelSpec(
            quantity=name,
            column=str(column),
            unit=unit,
            scale=_number(f"{where}.scale", entry.get("scale", 1.0)),
            offset=_number(f"{where}.offset", entry.get("offset", 0.0)),
            noise=None
            if entry.get("noise") is None
            else _number(f"{where}.noise", entry["noise"], positive=True),
            lag=None
            if entry.get("lag") is None
            else _number(f"{where}.lag", entry["lag"], positive=True),
        )

    raw_constants = document.get("constants") or {}
    if not isinstance(raw_constants, dict):
        raise ChannelMapError(f"{label}: 'constants' must be a mapping")
    constants: dict[str, ConstantSpec] = {}
    for name, entry in raw_constants.items():
        where = f"{label}: constants.{name}"
        if name not in CONSTANT_QUANTITIES:
            raise ChannelMapError(
                f"{where}: not a quantity that can be held constant "
                f"({', '.join(CONSTANT_QUANTITIES)})"
            )
        if name in channels:
            raise ChannelMapError(f"{where}: also mapped as a channel; give one or the other")
        if not isinstance(entry, dict) or "value" not in entry or "unit" not in entry:
            raise ChannelMapError(f"{where}: must be a mapping with 'value' and 'unit'")
        extra = sorted(set(entry) - _CONSTANT_KEYS)
        if extra:
            raise ChannelMapError(f"{where}: unknown key {brief(extra[0])}")
        constants[name] = ConstantSpec(
            quantity=name,
            value=_number(f"{where}.value", entry["value"]),
            unit=_check_unit(where, entry["unit"], name),
            noise=None
            if entry.get("noise") is None
            else _number(f"{where}.noise", entry["noise"], positive=True),
        )

    sensors = parse_sensors(document.get("sensors"), label)

    file_options = document.get("file") or {}
    if not isinstance(file_options, dict):
        raise ChannelMapError(f"{label}: 'file' must be a mapping")
    file_format = file_options.get("format")
    if file_format is not None and file_format not in ("csv", "parquet", "hdf5", "mat"):
        raise ChannelMapError(
            f"{label}: file.format {brief(file_format)} (use csv, parquet, hdf5, mat)"
        )

    sample_rate = None
    if document.get("sample_rate") is not None:
        entry = document["sample_rate"]
        if not isinstance(entry, dict) or "value" not in entry:
            raise ChannelMapError(f"{label}: sample_rate must be {{value: ..., unit: Hz}}")
        sample_rate = _number(f"{label}: sample_rate.value", entry["value"], positive=True)
        unit = str(entry.get("unit", "Hz"))
        try:
            sample_rate *= units.conversion(unit, "Hz", "sample_rate").factor
        except units.UnitError as error:
            raise UnitError(f"{label}: sample_rate: {error}") from None
        if sample_rate <= 0:
            raise ChannelMapError(f"{label}: sample_rate must be positive")

    mass_from = document.get("mass_properties_from")
    if mass_from is not None and mass_from != "aircraft":
        raise ChannelMapError(
            f"{label}: mass_properties_from must be 'aircraft', got {brief(mass_from)}"
        )

    corrections = document.get("corrections") or {}
    if not isinstance(corrections, dict):
        raise ChannelMapError(f"{label}: corrections must be a mapping of channel -> estimates")

    def text(key: str) -> str:
        value = document.get(key, "")
        return "" if value is None else str(value)

    aircraft = text("aircraft") or "f16"
    if source is not None and not Path(aircraft).is_absolute():
        # a relative aircraft file is the map's neighbour, not the working directory's
        beside = Path(source).parent / aircraft
        if beside.is_file():
            aircraft = str(beside)
    return ChannelMap(
        channels=channels,
        constants=constants,
        sensors=sensors,
        aircraft=aircraft,
        flight=text("flight"),
        test_point=text("test_point"),
        description=text("description"),
        file_options=dict(file_options),
        sample_rate=sample_rate,
        mass_properties_from=mass_from,
        source=Path(source) if source is not None else None,
        corrections=corrections,
    )


def parse_sensors(raw: object, label: str = "sensors") -> SensorLayout:
    """A :class:`SensorLayout` from the channel-map ``sensors`` mapping."""
    if not isinstance(raw, dict):
        raise ChannelMapError(
            f"{label}: needs a 'sensors' mapping with accelerometer, alpha_vane and beta_vane "
            "positions (use [0, 0, 0] with reference: cg for sensors at the c.g.)"
        )
    allowed = {*SENSORS, "unit", "reference", "beta_vane_kind"}
    extra = sorted(set(raw) - allowed)
    if extra:
        raise ChannelMapError(f"{label}: sensors.{extra[0]} is not a known sensor or key")
    unit = str(raw.get("unit", "ft"))
    try:
        factor = length_factor(unit)
    except UnitError as error:
        raise UnitError(f"{label}: sensors.unit: {error}") from None
    reference = raw.get("reference", "aircraft")
    if reference not in ("aircraft", "cg"):
        raise ChannelMapError(f"{label}: sensors.reference must be 'aircraft' or 'cg'")
    kind = raw.get("beta_vane_kind", "sideslip")
    if kind not in ("sideslip", "flank"):
        raise ChannelMapError(f"{label}: sensors.beta_vane_kind must be 'sideslip' or 'flank'")
    positions: dict[str, tuple[float, float, float]] = {}
    for sensor in SENSORS:
        value = raw.get(sensor)
        if value is None:
            if sensor == "airspeed_probe":
                continue
            raise ChannelMapError(f"{label}: sensors.{sensor} position is missing")
        if not isinstance(value, list | tuple) or len(value) != 3:
            raise ChannelMapError(
                f"{label}: sensors.{sensor} must be [x, y, z], got {brief(value)}"
            )
        coords = [_number(f"{label}: sensors.{sensor}", v) * factor for v in value]
        positions[sensor] = (coords[0], coords[1], coords[2])
    return SensorLayout(positions=positions, reference=reference, beta_vane_kind=kind)


def load_channel_map(path: str | os.PathLike[str]) -> ChannelMap:
    """Read and validate a channel-map YAML file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise ChannelMapError(f"{path}: cannot read ({error.strerror or error})") from None
    except UnicodeDecodeError as error:
        raise ChannelMapError(f"{path}: not UTF-8 text (byte {error.start})") from None
    document = load_yaml_text(text, str(path), ChannelMapError)
    return parse_channel_map(document, path)
