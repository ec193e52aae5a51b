"""FlightRecord: a flight-test time history in project units, with what it is and how it was made.

A record is a :class:`~highalpha.timehistory.TimeHistory` whose

- **channels** are arrays of one length in the project units of
  :data:`~highalpha.flight.channels.QUANTITIES` (recorded ones, then derived ones),
- **metadata** is its identity (aircraft, flight, test point, description, source files;
  :attr:`FlightRecord.info`),

and which adds

- **constants**: quantities held constant over the record (typically the mass properties),
- **sensors**: body-axis positions of the accelerometer, vanes and airspeed probe,
- **noise**: 1-sigma white-noise figures per quantity (project units), for uncertainty estimates,
- **lag**: first-order time constants (s) declared for the sensors of recorded channels (the
  extraction removes them from the air data),
- **provenance**: for every quantity where it came from (``origin``), which ones were derived and
  how (``derived``, :mod:`~highalpha.flight.derivations`), which took a documented default
  (``defaulted``),
- **checks**: a per-channel validity mask (finite samples), a per-channel in-range mask and a
  :class:`~highalpha.flight.checks.CheckReport` (gaps, drop-outs, range flags).

Records are built by :func:`read_record` (a data file and its channel map) or
:meth:`FlightRecord.from_arrays` (arrays in memory, e.g. a simulation). Loading never writes;
:meth:`FlightRecord.write` writes the recorded channels in project units plus a channel map next to
the file (``<file>.yaml``), so that reading it back gives the same record.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from highalpha.aircraft import AircraftData, AircraftDataError, ReferenceGeometry, load_aircraft
from highalpha.flight import checks
from highalpha.flight.airdata import flow_at_cg
from highalpha.flight.assembly import assemble
from highalpha.flight.channels import (
    QUANTITIES,
    ChannelMap,
    ChannelSpec,
    ConstantSpec,
    SensorLayout,
    load_channel_map,
    parse_channel_map,
    parse_sensors,
)
from highalpha.flight.derivations import Derivation, Sigma, derivation_for
from highalpha.flight.errors import (
    ChannelMapError,
    FlightRecordError,
    MissingChannelError,
    OutputExistsError,
    RecordFileError,
)
from highalpha.flight.readers import (
    read_columns,
    read_embedded_metadata,
    write_columns,
)
from highalpha.safeyaml import load_yaml_text
from highalpha.state import AeroState
from highalpha.timehistory import TimeHistory

__all__ = [
    "FlightRecord",
    "RecordInfo",
    "read_record",
    "sidecar_path",
]


@dataclass(frozen=True)
class RecordInfo:
    """Identity of a record: aircraft, flight and test point, where it was read from."""

    aircraft: str = "f16"
    flight: str = ""
    test_point: str = ""
    description: str = ""
    source: Path | None = None
    channel_map: Path | None = None


# -- the record ----------------------------------------------------------------------------------
@dataclass(eq=False, kw_only=True)
class FlightRecord(TimeHistory):
    """A flight-test time history (see the module docstring).

    Attributes
    ----------
    channels
        Quantity -> array (n,) in project units, recorded and derived (``units`` says which).
    metadata
        ``aircraft``, ``flight``, ``test_point``, ``description``, ``source`` and ``channel_map``
        (the files read; :attr:`info`).
    constants
        Quantity -> value held over the record (project units).
    sensors
        Sensor positions (ft) and their reference.
    noise
        Quantity -> 1-sigma noise (float or array (n,)), project units.
    lag
        Recorded quantity -> first-order time constant of its sensor (s), where declared.
    origin
        Quantity -> where its values come from (column and unit, constant, derivation, default).
    recorded
        Names of the channels read from the data (in file order of the map).
    derived
        Quantity -> how it was derived.
    defaulted
        Optional quantity -> the default value taken (it is neither recorded nor derived).
    valid
        Quantity -> boolean mask (n,) of finite samples.
    in_range
        Quantity -> boolean mask (n,) of samples inside the physical range (NaN counts inside).
    report
        Findings of the load-time checks.
    """

    constants: dict[str, float]
    sensors: SensorLayout
    noise: dict[str, Sigma] = field(default_factory=dict)
    lag: dict[str, float] = field(default_factory=dict)
    origin: dict[str, str] = field(default_factory=dict)
    recorded: tuple[str, ...] = ()
    derived: dict[str, str] = field(default_factory=dict)
    defaulted: dict[str, float] = field(default_factory=dict)
    valid: dict[str, NDArray[np.bool_]] = field(default_factory=dict)
    in_range: dict[str, NDArray[np.bool_]] = field(default_factory=dict)
    report: checks.CheckReport = field(default_factory=checks.CheckReport)
    mass_properties_from: str | None = None

    Error = FlightRecordError

    # -- construction ----------------------------------------------------------------------
    @classmethod
    def from_arrays(
        cls,
        channels: Mapping[str, ArrayLike],
        sensors: SensorLayout | Mapping[str, object],
        constants: Mapping[str, float] | None = None,
        units: Mapping[str, str] | None = None,
        noise: Mapping[str, float | ArrayLike] | None = None,
        lag: Mapping[str, float] | None = None,
        aircraft: str = "f16",
        flight: str = "",
        test_point: str = "",
        description: str = "",
        mass_properties_from: str | None = None,
        gap_tolerance: float = checks.DEFAULT_GAP_TOLERANCE,
    ) -> FlightRecord:
        """A record from arrays in memory (a simulation, a synthetic flight test, a test case).

        Parameters
        ----------
        channels
            Quantity -> array (n,); ``time`` is required.
        sensors
            A :class:`SensorLayout` or the channel-map ``sensors`` mapping
            (``{"accelerometer": [x, y, z], ..., "unit": "ft", "reference": "aircraft"}``).
        constants
            Quantity -> value held over the record.
        units
            Quantity -> unit of the given channels, constants and noise (default: project units).
        noise
            Quantity -> 1-sigma noise figure (same unit as the channel).
        lag
            Channel -> first-order time constant of its sensor (s).
        aircraft, flight, test_point, description
            Identity.
        mass_properties_from
            ``"aircraft"`` to take absent mass properties from the aircraft data.
        gap_tolerance
            Relative deviation of a sample interval that counts as a gap.
        """
        units = dict(units or {})
        noise = dict(noise or {})
        lag = dict(lag or {})
        given = set(constants or {}) | (set(units) | set(noise) | set(lag)) - set(channels)
        unknown = sorted(given - set(QUANTITIES))
        if unknown:
            raise ChannelMapError(f"unknown quantity {unknown[0]!r} (see highalpha.flight)")
        passthrough = sorted(set(channels) - set(QUANTITIES) - set(units))
        if passthrough:
            raise ChannelMapError(
                f"channel {passthrough[0]!r} is not a quantity of the vocabulary: give its unit "
                "(a pass-through channel is kept in its own unit)"
            )
        for name, tau in lag.items():
            if name not in channels:
                raise ChannelMapError(f"lag of {name!r}: only a recorded channel has a sensor lag")
            if not (isinstance(tau, int | float) and math.isfinite(tau) and tau >= 0):
                raise ChannelMapError(f"lag of {name!r} must be a finite number >= 0 s")
        channel_specs = {
            name: ChannelSpec(
                quantity=name,
                column=name,
                unit=units[name] if name in units else QUANTITIES[name].unit,
                noise=None if noise.get(name) is None else float(np.max(noise[name])),
                lag=None if lag.get(name) is None else float(lag[name]),
            )
            for name in channels
        }
        constant_specs = {
            name: ConstantSpec(
                name,
                float(value),
                units.get(name, QUANTITIES[name].unit),
                None if noise.get(name) is None else float(noise[name]),
            )
            for name, value in (constants or {}).items()
        }
        layout = sensors if isinstance(sensors, SensorLayout) else parse_sensors(sensors)
        channel_map = ChannelMap(
            channels=channel_specs,
            constants=constant_specs,
            sensors=layout,
            aircraft=aircraft,
            flight=flight,
            test_point=test_point,
            description=description,
            mass_properties_from=mass_properties_from,
        )
        columns = {
            name: np.asarray(values, dtype=float).ravel() for name, values in channels.items()
        }
        # Per-sample noise arrays are kept as given (converted), not reduced to their maximum.
        array_noise = {
            name: np.asarray(sigma, dtype=float)
            for name, sigma in noise.items()
            if name in channels and np.ndim(sigma) > 0
        }
        return cls(**assemble(channel_map, columns, "arrays", gap_tolerance, array_noise))

    # -- access ----------------------------------------------------------------------------
    def __repr__(self) -> str:
        return (
            f"FlightRecord({self.label}, {len(self)} samples at {self.sample_rate:.6g} Hz, "
            f"recorded {list(self.recorded)}, derived {list(self.derived)})"
        )

    @property
    def info(self) -> RecordInfo:
        """Aircraft, flight and test-point identifiers, source files (from the metadata)."""
        m = self.metadata
        source, channel_map = m.get("source"), m.get("channel_map")
        return RecordInfo(
            aircraft=str(m.get("aircraft") or "f16"),
            flight=str(m.get("flight", "")),
            test_point=str(m.get("test_point", "")),
            description=str(m.get("description", "")),
            source=None if source is None else Path(str(source)),
            channel_map=None if channel_map is None else Path(str(channel_map)),
        )

    @property
    def sample_rate(self) -> float:
        """Nominal sample rate (Hz), from the median interval."""
        return self.report.sample_rate

    def has(self, name: str) -> bool:
        """True if the quantity is a channel, a constant or has a default."""
        return name in self.channels or name in self.constants or name in self.defaulted

    __contains__ = has

    def get(self, name: str) -> NDArray[np.float64]:
        """The quantity as an array (n,) in project units (constants and defaults broadcast)."""
        if name in self.channels:
            return self.channels[name]
        n = len(self)
        if name in self.constants:
            return np.full(n, self.constants[name])
        if name in self.defaulted:
            return np.full(n, self.defaulted[name])
        if name not in QUANTITIES:
            raise MissingChannelError(f"unknown quantity {name!r}")
        raise MissingChannelError(
            f"record {self.label}: {name} ({QUANTITIES[name].description}) is not available"
        )

    __getitem__ = get

    def unit(self, name: str) -> str:
        """The project unit of a quantity the record has (channel, constant or default); a
        pass-through channel's own unit."""
        if not self.has(name):
            self.get(name)  # says why it is not available
        return QUANTITIES[name].unit if name in QUANTITIES else self.units[name]

    @property
    def passthrough(self) -> dict[str, str]:
        """Channels outside the vocabulary (name -> unit), kept as recorded for the model."""
        return {name: self.units[name] for name in self.channels if name not in QUANTITIES}

    def compact(self, name: str) -> NDArray[np.float64]:
        """The quantity as (n,) for a channel, or (1,) for a constant or default (to broadcast)."""
        if name in self.channels:
            return self.channels[name]
        if name in self.constants:
            return np.array([self.constants[name]])
        if name in self.defaulted:
            return np.array([self.defaulted[name]])
        return self.get(name)

    def sigma(self, name: str) -> Sigma:
        """1-sigma noise of a quantity (project units): float, array (n,), or 0.0 if unknown."""
        return self.noise.get(name, 0.0)

    @property
    def label(self) -> str:
        """Short identifier for messages: file name or flight/test point."""
        if self.info.source is not None:
            return str(self.info.source)
        parts = [p for p in (self.info.flight, self.info.test_point) if p]
        return " ".join(parts) or "(in memory)"

    def channel_valid(self, *names: str) -> NDArray[np.bool_]:
        """True where every named quantity is finite (constants and defaults always are)."""
        mask = np.ones(len(self), bool)
        for name in names:
            if name in self.valid:
                mask &= self.valid[name]
        return mask

    def cg_position(self, geometry: ReferenceGeometry) -> NDArray[np.float64]:
        """C.g. position (n, 3) in the aircraft reference frame (ft), from xcg, ycg, zcg."""
        dx = (geometry.moment_reference_xcg - self.get("xcg")) * geometry.mean_aerodynamic_chord
        return np.stack([dx, self.get("ycg"), self.get("zcg")], axis=1)

    def lever_arm(
        self, sensor: str, geometry: ReferenceGeometry | None
    ) -> NDArray[np.float64] | None:
        """Vector from the c.g. to a sensor in ft, body axes: (3,) when the c.g. is constant,
        else (n, 3); None if the sensor's position is not given."""
        position = self.sensors.position(sensor)
        if position is None:
            return None
        if self.sensors.reference == "cg":
            return position
        if geometry is None:
            raise FlightRecordError(
                f"record {self.label}: sensor positions from the aircraft reference point need "
                "the aircraft's reference geometry"
            )
        if not any(name in self.channels for name in ("xcg", "ycg", "zcg")):
            xcg, ycg, zcg = (float(self.compact(name)[0]) for name in ("xcg", "ycg", "zcg"))
            dx = (geometry.moment_reference_xcg - xcg) * geometry.mean_aerodynamic_chord
            return position - np.array([dx, ycg, zcg])
        return position[None, :] - self.cg_position(geometry)

    def aircraft_data(
        self, aircraft: AircraftData | str | os.PathLike[str] | None = None
    ) -> AircraftData:
        """The aircraft data: ``aircraft`` itself, loaded from a name or path, or when None the
        record's own (``info.aircraft``)."""
        if aircraft is None:
            try:
                return load_aircraft(self.info.aircraft)
            except AircraftDataError as error:
                raise AircraftDataError(
                    f"record {self.label}: {error}; give the aircraft data (an aircraft file, or "
                    "an imported JSBSim aircraft's aircraft.yaml)"
                ) from None
        if isinstance(aircraft, str | os.PathLike):
            return load_aircraft(aircraft)
        return aircraft

    def derivation(self, name: str) -> Derivation | None:
        """The rule that derived a channel of this record (None: recorded or not derived)."""
        how = self.derived.get(name)
        return None if how is None else derivation_for(name, how)

    def aero_state(
        self,
        aircraft: AircraftData | str | os.PathLike[str] | None = None,
        rates: Mapping[str, NDArray[np.float64]] | None = None,
    ) -> AeroState:
        """The :class:`~highalpha.state.AeroState` of the record: flow angles moved to the c.g.

        Parameters
        ----------
        aircraft
            :class:`~highalpha.aircraft.AircraftData` (for the reference geometry); loaded from
            ``info.aircraft`` when omitted.
        rates
            ``{"p", "q", "r"}`` arrays to use for the lever-arm corrections (e.g. smoothed rates);
            the recorded rates when omitted.
        """

        geometry = self.aircraft_data(aircraft).geometry
        rates = rates or {name: self.get(name) for name in ("p", "q", "r")}
        V, alpha, beta, iterations = flow_at_cg(
            self.get("alpha_vane"),
            self.get("beta_vane"),
            self.get("V"),
            rates["p"],
            rates["q"],
            rates["r"],
            self.lever_arm("alpha_vane", geometry),
            self.lever_arm("beta_vane", geometry),
            self.lever_arm("airspeed_probe", geometry),
            self.sensors.beta_vane_kind,
        )
        ratio = V / self.get("V")
        valid = self.channel_valid(*self.channels) & (iterations > 0)
        thrust = self.get("thrust") if self.has("thrust") else np.full(len(self), np.nan)
        return AeroState(
            alpha=alpha,
            beta=beta,
            V=V,
            p=rates["p"],
            q=rates["q"],
            r=rates["r"],
            dh=self.get("dh"),
            da=self.get("da"),
            dr=self.get("dr"),
            dlef=self.get("dlef"),
            dsb=self.get("dsb"),
            nozzle_pitch=self.get("nozzle_pitch"),
            nozzle_yaw=self.get("nozzle_yaw"),
            thrust=thrust,
            xcg=self.get("xcg"),
            qbar=self.get("qbar") * ratio**2,
            mach=self.get("mach") * ratio if self.has("mach") else np.full(len(self), np.nan),
            time=self.time,
            valid=valid,
        )

    def summary(self) -> str:
        """What the record holds, where each quantity came from, and the check findings."""
        lines = [
            f"record {self.label}: aircraft {self.info.aircraft}, flight {self.info.flight!r}, "
            f"test point {self.info.test_point!r}"
        ]
        for name, where in self.origin.items():
            sigma = self.noise.get(name)
            noise = "" if sigma is None else f", noise {np.max(sigma):.3g} {self.unit(name)}"
            if self.lag.get(name):
                noise += f", lag {self.lag[name]:g} s"
            lines.append(f"  {name:16s} {where}{noise}")
        lines += ["  " + line for line in self.report.lines()]
        return "\n".join(lines)

    # -- selection -------------------------------------------------------------------------
    def _selected(self, rows: slice | NDArray[np.generic]) -> dict[str, object]:
        """Per-sample noise and masks of the rows; the checks found again on them (the nominal
        interval stays the record's)."""
        n = len(self)

        def cut(value: Sigma) -> Sigma:
            return value[rows] if isinstance(value, np.ndarray) and value.shape == (n,) else value

        valid = {name: mask[rows] for name, mask in self.valid.items()}
        in_range = {name: mask[rows] for name, mask in self.in_range.items()}
        time = self.time[rows]
        old = self.report
        report = checks.CheckReport(
            samples=int(time.size),
            nominal_interval=old.nominal_interval,
            declared_sample_rate=old.declared_sample_rate,
            gap_tolerance=old.gap_tolerance,
            gaps=checks.find_gaps(time, old.nominal_interval, old.gap_tolerance),
            notes=list(old.notes),
        )
        for name, values in self.channels.items():
            report.dropouts += checks.find_dropouts(name, values[rows])
            if name not in QUANTITIES:  # pass-through: no range known
                continue
            q = QUANTITIES[name]
            flag = checks.flag_range(name, values[rows], q.low, q.high, q.unit)[1]
            if flag is not None:
                report.range_flags.append(flag)
        return {
            "noise": {name: cut(sigma) for name, sigma in self.noise.items()},
            "valid": valid,
            "in_range": in_range,
            "report": report,
        }

    # -- files -----------------------------------------------------------------------------
    @classmethod
    def read(  # type: ignore[override]  # a record is read with its channel map
        cls,
        path: str | os.PathLike[str],
        channel_map: str | os.PathLike[str] | ChannelMap | None = None,
        gap_tolerance: float = checks.DEFAULT_GAP_TOLERANCE,
    ) -> FlightRecord:
        """Read a record: :func:`read_record`."""
        return read_record(path, channel_map, gap_tolerance)

    def channel_map(self) -> ChannelMap:
        """A channel map describing :meth:`write`'s output: recorded channels in project units."""
        channels = {
            name: ChannelSpec(
                quantity=name,
                column=name,
                unit=self.unit(name),
                noise=_scalar_noise(self.noise.get(name)),
                lag=self.lag.get(name),
            )
            for name in self.recorded
        }
        constants = {
            name: ConstantSpec(
                name, value, QUANTITIES[name].unit, _scalar_noise(self.noise.get(name))
            )
            for name, value in self.constants.items()
            if not self.origin.get(name, "").startswith("aircraft data")
        }
        return ChannelMap(
            channels=channels,
            constants=constants,
            sensors=self.sensors,
            aircraft=self.info.aircraft,
            flight=self.info.flight,
            test_point=self.info.test_point,
            description=self.info.description,
            mass_properties_from=self.mass_properties_from,
            corrections=dict(self.metadata.get("corrections") or {}),  # type: ignore[call-overload]
        )

    def write(
        self, path: str | os.PathLike[str], overwrite: bool = False, embed: bool = True
    ) -> Path:
        """Write the recorded channels (project units) and the channel map ``<path>.yaml``.

        The format follows the suffix (.csv, .parquet, .h5/.hdf5, .mat). Derived channels are not
        written: reading the file back derives them again, so the record round-trips. Per-sample
        noise arrays are written as their maximum. Returns the data file path.
        """
        path = Path(path)
        sidecar = sidecar_path(path)
        if not overwrite:
            for target in (path, sidecar):
                if target.exists():
                    raise OutputExistsError(
                        f"{target}: exists; not overwriting (pass overwrite=True)"
                    )
        text = self.channel_map().to_yaml()
        columns = {name: self.channels[name] for name in self.recorded}
        write_columns(path, columns, metadata=text if embed else None, overwrite=overwrite)
        temporary = sidecar.with_name(f".{sidecar.name}.tmp")
        temporary.write_text(text, encoding="utf-8")
        os.replace(temporary, sidecar)
        return path


def _scalar_noise(sigma: Sigma | None) -> float | None:
    if sigma is None:
        return None
    return float(np.max(sigma))


def sidecar_path(path: str | os.PathLike[str]) -> Path:
    """The channel map written next to a data file: ``run.csv`` -> ``run.csv.yaml``."""
    path = Path(path)
    return path.with_name(path.name + ".yaml")


# -- reading -------------------------------------------------------------------------------------
def read_record(
    path: str | os.PathLike[str],
    channel_map: str | os.PathLike[str] | ChannelMap | None = None,
    gap_tolerance: float = checks.DEFAULT_GAP_TOLERANCE,
) -> FlightRecord:
    """Read a flight record: a data file and the channel map that describes it.

    Parameters
    ----------
    path
        Data file (.csv, .parquet, .h5/.hdf5, .mat).
    channel_map
        Channel-map file or object. Without one, ``<path>.yaml`` next to the file is used, else
        the map embedded in the file (Parquet, HDF5, MAT written by :meth:`FlightRecord.write`).
    gap_tolerance
        Relative deviation of a sample interval that counts as a gap.

    Raises
    ------
    FlightRecordError
        (a ``ValueError``) with a one-line message: malformed file or map, unknown or wrong unit,
        missing required channels, time not strictly increasing.
    """
    path = Path(path)
    if not path.is_file():
        raise RecordFileError(f"{path}: no such data file")
    if isinstance(channel_map, ChannelMap):
        mapping = channel_map
    elif channel_map is not None:
        mapping = load_channel_map(channel_map)
    elif sidecar_path(path).is_file():
        mapping = load_channel_map(sidecar_path(path))
    else:
        text = read_embedded_metadata(path)
        if text is None:
            raise ChannelMapError(
                f"{path}: no channel map given, none at {sidecar_path(path).name} and none "
                "embedded in the file"
            )
        where = f"{path} (embedded channel map)"
        mapping = parse_channel_map(load_yaml_text(text, where, ChannelMapError), where)
    columns_by_quantity = {name: spec.column for name, spec in mapping.channels.items()}
    raw = read_columns(path, columns_by_quantity.values(), mapping.file_options)
    columns = {name: raw[column] for name, column in columns_by_quantity.items()}
    return FlightRecord(**assemble(mapping, columns, str(path), gap_tolerance, {}, source=path))
