"""Aircraft data files: geometry, mass, engine installation and nozzle, each value with provenance.

A data file (``src/highalpha/data/aircraft/<name>.yaml``, format ``highalpha-aircraft/1``) has the
sections ``reference_geometry``, ``mass_properties`` and, for an aircraft whose thrust comes from
engine tables, ``engine`` and ``nozzle`` (an aircraft flown with recorded propulsion needs
neither: ``AircraftData.engine`` and ``.nozzle`` are then None); every entry is
``{value, unit, source, location, status, note}``. The loader checks that each unit is exactly
the one the field declares (no silent conversion), that every source is a listed reference and
that the values are physical, and keeps the provenance next to the values.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from highalpha.aircraft.engine import VARIANTS, F16Engine
from highalpha.aircraft.geometry import (
    AircraftDataError,
    MassProperties,
    ReferenceGeometry,
    _unit,
    field_units,
)
from highalpha.aircraft.surfaces import FcsDeclaration, Surface, parse_fcs, parse_surfaces
from highalpha.aircraft.thrust_vectoring import NozzleLimits, ThrustVectoringNozzle
from highalpha.database import Database, load_database
from highalpha.jsonvalue import JsonValue
from highalpha.safeyaml import load_yaml_text
from highalpha.units import FT_PER_IN

__all__ = [
    "AIRCRAFT_FORMAT",
    "JSBSIM_AIRCRAFT_FORMAT",
    "JSBSIM_MOMENT_REFERENCE_XCG",
    "AircraftData",
    "EngineInstallation",
    "bundled_aircraft",
    "load_aircraft",
]

AIRCRAFT_FORMAT = "highalpha-aircraft/1"
#: The ``aircraft.yaml`` of an imported JSBSim aircraft (:mod:`highalpha.jsbsim.importer`).
JSBSIM_AIRCRAFT_FORMAT = "highalpha-jsbsim-aircraft/1"
#: Where an imported JSBSim aircraft's moment reference point (its AERORP) is placed on the chord
#: (fraction of cbar): JSBSim does not place the mean aerodynamic chord; records flown in JSBSim
#: (:mod:`highalpha.jsbsim.record`) give the c.g. as a fraction of cbar with the same placing.
JSBSIM_MOMENT_REFERENCE_XCG = 0.25
_STATUSES = {"source", "assumed", "estimated", "public"}
_ENTRY_KEYS = {"value", "unit", "source", "location", "status", "note"}


@dataclass(frozen=True)
class EngineInstallation:
    """Which thrust data the aircraft uses and the engine's angular momentum.

    Attributes
    ----------
    thrust_database
        Name (bundled) or folder of the engine thrust database.
    thrust_variant
        Thrust-table variant (see :data:`highalpha.aircraft.engine.VARIANTS`).
    angular_momentum
        Engine angular momentum along +x body (slug ft^2/s).
    """

    thrust_database: str = _unit("", "engine thrust database (bundled name or folder)")
    thrust_variant: str = _unit("", "thrust-table variant")
    angular_momentum: float = _unit("slug*ft^2/s", "engine angular momentum along +x body")

    def __post_init__(self) -> None:
        if self.thrust_variant not in VARIANTS:
            raise AircraftDataError(
                f"engine: unknown thrust variant {self.thrust_variant!r}; use {sorted(VARIANTS)}"
            )
        if not (
            isinstance(self.angular_momentum, int | float) and math.isfinite(self.angular_momentum)
        ):
            raise AircraftDataError(
                f"engine: angular_momentum must be finite, got {self.angular_momentum!r}"
            )


@dataclass(frozen=True)
class AircraftData:
    """Everything about the airframe a 6-DOF simulation needs besides aerodynamics and FCS.

    Attributes
    ----------
    name, description
        Identity of the data set.
    geometry, mass, engine, nozzle
        The values, with units declared on their fields.
    surfaces
        Declared control surfaces (:class:`~highalpha.aircraft.surfaces.Surface`), may be empty.
    fcs
        The declared flight control system (``f16``, ``none`` or a callable).
    thrust_point_ft, thrust_axis
        Where the thrust acts (aircraft reference frame, ft) and its unit direction (body axes),
        for a trim that solves for a thrust magnitude; None: through the c.g. along +x body.
    provenance
        ``{section: {field: {unit, source, location, status, note}}}`` from the data file.
    references
        Full citations by key.
    source
        The file it was loaded from.
    """

    name: str
    description: str
    geometry: ReferenceGeometry
    mass: MassProperties
    engine: EngineInstallation | None
    nozzle: ThrustVectoringNozzle | None
    surfaces: tuple[Surface, ...] = ()
    fcs: FcsDeclaration = field(default_factory=lambda: FcsDeclaration("none", "none"))
    thrust_point_ft: tuple[float, float, float] | None = None
    thrust_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    provenance: dict[str, dict[str, dict[str, JsonValue]]] = field(
        default_factory=dict, compare=False
    )
    references: dict[str, str] = field(default_factory=dict, compare=False)
    source: Path | None = field(default=None, compare=False)

    def cg_position_ft(self) -> NDArray[np.float64]:
        """C.g. position in the aircraft reference frame (ft)."""
        return self.mass.cg_position_ft(self.geometry)

    def nozzle_arm_ft(self) -> NDArray[np.float64]:
        """Vector from the c.g. to the nozzle exit (ft), body axes."""
        if self.nozzle is None:
            raise AircraftDataError(f"aircraft {self.name}: has no nozzle")
        return self.nozzle.position_ft - self.cg_position_ft()

    def with_mass(self, **changes: float) -> AircraftData:
        """A copy with mass properties changed for one run (``xcg=0.30``, ``weight=...``)."""
        return dataclasses.replace(self, mass=self.mass.with_changes(**changes))

    def make_engine(self, database: Database | None = None) -> F16Engine:
        """The engine model this aircraft uses (database loaded unless given)."""
        if self.engine is None:
            raise AircraftDataError(f"aircraft {self.name}: has no engine thrust tables")
        if database is None:
            database = load_database(self.engine.thrust_database)
        return F16Engine(
            database,
            variant=self.engine.thrust_variant,
            angular_momentum=self.engine.angular_momentum,
        )

    def surface(self, name: str) -> Surface:
        """The declared surface ``name``."""
        for item in self.surfaces:
            if item.name == name:
                return item
        known = ", ".join(s.name for s in self.surfaces) or "none"
        raise AircraftDataError(f"aircraft {self.name}: no surface {name!r} (declared: {known})")

    def surface_for_role(self, role: str) -> Surface | None:
        """The surface declared with ``role`` (``pitch``, ``roll``, ``yaw``), or None."""
        return next((s for s in self.surfaces if s.role == role), None)

    def estimated_values(self) -> list[str]:
        """``section.field`` of every value whose status is not ``source``."""
        return [
            f"{section}.{name}"
            for section, entries in self.provenance.items()
            for name, entry in entries.items()
            if entry.get("status") != "source"
        ]


def _aircraft_root() -> Path:
    return Path(str(resources.files("highalpha") / "data" / "aircraft"))


def bundled_aircraft() -> dict[str, Path]:
    """Aircraft data files shipped in the package, by name."""
    root = _aircraft_root()
    if not root.is_dir():
        return {}
    return {p.stem: p for p in sorted(root.glob("*.yaml"))}


def _resolve(name_or_path: str | os.PathLike[str]) -> Path:
    path = Path(name_or_path)
    if path.is_file():
        return path
    if path.is_dir() and (path / "aircraft.yaml").is_file():
        return path / "aircraft.yaml"  # an imported aircraft's folder
    bundled = bundled_aircraft()
    if str(name_or_path) in bundled:
        return bundled[str(name_or_path)]
    names = ", ".join(bundled) or "none"
    raise AircraftDataError(f"{name_or_path}: no such aircraft data file or bundled name ({names})")


def _section(
    document: dict[str, JsonValue],
    section: str,
    units: dict[str, str],
    references: dict[str, str],
    where: Path,
) -> tuple[dict[str, JsonValue], dict[str, dict[str, JsonValue]]]:
    entries = document.get(section)
    if not isinstance(entries, dict):
        raise AircraftDataError(f"{where}: missing section {section!r}")
    unknown = sorted(set(entries) - set(units))
    if unknown:
        raise AircraftDataError(f"{where}: {section}.{unknown[0]} is not a known field")
    values: dict[str, JsonValue] = {}
    provenance: dict[str, dict[str, JsonValue]] = {}
    for name, unit in units.items():
        label = f"{where}: {section}.{name}"
        entry = entries.get(name)
        if not isinstance(entry, dict) or "value" not in entry:
            raise AircraftDataError(f"{label} is missing (need a mapping with 'value')")
        extra = sorted(set(entry) - _ENTRY_KEYS)
        if extra:
            raise AircraftDataError(f"{label}: unknown key {extra[0]!r}")
        if str(entry.get("unit", "")) != unit:
            raise AircraftDataError(
                f"{label}: unit {entry.get('unit')!r} but the field is in {unit!r}"
            )
        if entry.get("source") not in references:
            raise AircraftDataError(f"{label}: source {entry.get('source')!r} is not in references")
        if entry.get("status") not in _STATUSES:
            raise AircraftDataError(
                f"{label}: status {entry.get('status')!r} (use {', '.join(sorted(_STATUSES))})"
            )
        values[name] = entry["value"]
        provenance[name] = {k: v for k, v in entry.items() if k != "value"}
    return values, provenance


def _entry(section: dict[str, JsonValue], name: str, unit: str, where: str) -> JsonValue:
    """The value of ``section[name]`` (an entry ``{value, unit, ...}`` in ``unit``)."""
    entry = section.get(name)
    if not isinstance(entry, dict) or "value" not in entry:
        raise AircraftDataError(f"{where}.{name} is missing (need a mapping with 'value')")
    if str(entry.get("unit", "")) != unit:
        raise AircraftDataError(f"{where}.{name}: unit {entry.get('unit')!r}, expected {unit!r}")
    return entry["value"]


def _point(section: dict[str, JsonValue], name: str, where: str) -> NDArray[np.float64]:
    value = _entry(section, name, "in", where)
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise AircraftDataError(f"{where}.{name} must be [x, y, z] in, got {value!r}")
    return np.asarray([float(v) for v in value])


def _jsbsim_aircraft(document: dict[str, JsonValue], path: Path) -> AircraftData:
    """Aircraft data of an imported JSBSim aircraft (``aircraft.yaml`` of the import).

    Geometry: JSBSim's metrics (S, b, cbar), the moment reference point its AERORP placed at
    :data:`JSBSIM_MOMENT_REFERENCE_XCG` of the chord. Mass: the empty weight plus the point
    masses (no fuel), their c.g., and the empty aircraft's inertias (JSBSim adds the point masses'
    and the fuel's; a record flown in JSBSim carries its mass properties per slice). No engine
    thrust tables and no nozzle: the propulsion of such an aircraft is recorded.
    """
    where = str(path)
    try:
        metrics, balance = document["metrics"], document["mass_balance"]
        if not isinstance(metrics, dict) or not isinstance(balance, dict):
            raise TypeError("metrics and mass_balance must be mappings")
        chord = float(_entry(metrics, "chord", "ft", f"{where}: metrics"))
        geometry = ReferenceGeometry(
            wing_area=float(_entry(metrics, "wing_area", "ft^2", f"{where}: metrics")),
            span=float(_entry(metrics, "span", "ft", f"{where}: metrics")),
            mean_aerodynamic_chord=chord,
            moment_reference_xcg=JSBSIM_MOMENT_REFERENCE_XCG,
        )
        reference = _point(metrics, "aero_rp", f"{where}: metrics")
        weights = [float(_entry(balance, "empty_weight", "lbf", f"{where}: mass_balance"))]
        points = [_point(balance, "cg", f"{where}: mass_balance")]
        for k, item in enumerate(balance.get("point_masses") or []):
            label = f"{where}: mass_balance.point_masses[{k}]"
            weights.append(float(_entry(item, "weight", "lbf", label)))
            points.append(_point(item, "location", label))
        weight = float(np.sum(weights))
        cg = np.average(np.stack(points), axis=0, weights=weights)
        inertia = {
            name: float(_entry(balance, name, "slug*ft^2", f"{where}: mass_balance"))
            for name in ("ixx", "iyy", "izz", "ixz")
        }
        mass = MassProperties(
            weight=weight,
            **inertia,
            # structural frame (in; x aft, y right, z up) to body axes from the AERORP
            xcg=float(JSBSIM_MOMENT_REFERENCE_XCG + (cg[0] - reference[0]) * FT_PER_IN / chord),
            ycg=float((cg[1] - reference[1]) * FT_PER_IN),
            zcg=float(-(cg[2] - reference[2]) * FT_PER_IN),
        )
    except (KeyError, TypeError, ValueError) as error:
        if isinstance(error, AircraftDataError):
            raise
        raise AircraftDataError(f"{where}: not a complete imported aircraft ({error})") from None
    source = document.get("source") or {}
    surfaces = parse_surfaces(document.get("surfaces"), where)
    fcs = parse_fcs(document.get("fcs"), where, path.parent, "none")
    thrust_point, thrust_axis = _thrust_line(document.get("engines") or [], reference, where)
    return AircraftData(
        name=f"jsbsim-{document.get('name', path.parent.name)}",
        description=f"JSBSim aircraft {document.get('name', '')} as imported "
        f"({source.get('file', '') if isinstance(source, dict) else ''})",
        geometry=geometry,
        mass=mass,
        engine=None,
        nozzle=None,
        surfaces=surfaces,
        fcs=fcs,
        thrust_point_ft=thrust_point,
        thrust_axis=thrust_axis,
        source=path,
    )


def _thrust_line(
    engines: list[JsonValue], reference: NDArray[np.float64], where: str
) -> tuple[tuple[float, float, float] | None, tuple[float, float, float]]:
    """Mean thruster position (aircraft reference frame, ft) and mean thrust direction (body).

    JSBSim's structural frame (in; x aft, y right, z up) from the AERORP to body axes; a
    thruster's orientation (roll, pitch, yaw deg) turns +x body by pitch then yaw.
    """
    points, axes = [], []
    for k, engine in enumerate(engines):
        thruster = engine.get("thruster") if isinstance(engine, dict) else None
        if not isinstance(thruster, dict) or "location" not in thruster:
            continue
        label = f"{where}: engines[{k}].thruster"
        location = _point(thruster, "location", label)
        points.append(
            [
                -(location[0] - reference[0]) * FT_PER_IN,
                (location[1] - reference[1]) * FT_PER_IN,
                -(location[2] - reference[2]) * FT_PER_IN,
            ]
        )
        pitch = yaw = 0.0
        if "orient" in thruster:
            _, pitch_deg, yaw_deg = (float(v) for v in _entry(thruster, "orient", "deg", label))
            pitch, yaw = math.radians(pitch_deg), math.radians(yaw_deg)
        axes.append(
            [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), -math.sin(pitch)]
        )
    if not points:
        return None, (1.0, 0.0, 0.0)
    point = np.mean(points, axis=0)
    axis = np.mean(axes, axis=0)
    axis = axis / np.linalg.norm(axis)
    return (
        (float(point[0]), float(point[1]), float(point[2])),
        (float(axis[0]), float(axis[1]), float(axis[2])),
    )


@functools.lru_cache(maxsize=8)
def _parsed(text: str, where: str) -> object:
    # Parsing the YAML is nearly all of a load, and every record of a campaign loads its
    # aircraft again (reading and extracting it): the same text is parsed once.
    return load_yaml_text(text, where, AircraftDataError)


def load_aircraft(name_or_path: str | os.PathLike[str] = "f16") -> AircraftData:
    """Load an aircraft data file by bundled name (``"f16"``) or path, validated.

    Also reads the ``aircraft.yaml`` of an imported JSBSim aircraft
    (:data:`JSBSIM_AIRCRAFT_FORMAT`): JSBSim's S, b and cbar, its AERORP as the moment reference
    point at :data:`JSBSIM_MOMENT_REFERENCE_XCG` of the chord, the empty weight plus point masses
    (no fuel) with the empty aircraft's inertias, no engine tables and no nozzle.
    """
    path = _resolve(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise AircraftDataError(f"{path}: cannot read ({str(error)[:120]})") from None
    document = copy.deepcopy(_parsed(text, str(path)))  # a copy: the checks below pop keys
    if isinstance(document, dict) and document.get("format") == JSBSIM_AIRCRAFT_FORMAT:
        return _jsbsim_aircraft(document, path)
    if not isinstance(document, dict) or document.get("format") != AIRCRAFT_FORMAT:
        raise AircraftDataError(
            f"{path}: not a {AIRCRAFT_FORMAT} (or {JSBSIM_AIRCRAFT_FORMAT}) file"
        )
    references = document.get("references") or {}
    if not isinstance(references, dict) or not references:
        raise AircraftDataError(f"{path}: needs a 'references' mapping")
    provenance: dict[str, dict[str, dict[str, JsonValue]]] = {}

    geometry_values, provenance["reference_geometry"] = _section(
        document, "reference_geometry", field_units(ReferenceGeometry), references, path
    )
    mass_values, provenance["mass_properties"] = _section(
        document, "mass_properties", field_units(MassProperties), references, path
    )
    # An aircraft flown with recorded propulsion needs no engine or nozzle section.
    engine_values: dict[str, JsonValue] | None = None
    nozzle_values: dict[str, JsonValue] | None = None
    if "engine" in document:
        engine_values, provenance["engine"] = _section(
            document, "engine", field_units(EngineInstallation), references, path
        )
    if "nozzle" in document:
        nozzle_units = {"position": "ft", **field_units(NozzleLimits)}
        nozzle_values, provenance["nozzle"] = _section(
            document, "nozzle", nozzle_units, references, path
        )
    try:
        geometry = ReferenceGeometry(**{k: float(v) for k, v in geometry_values.items()})
        mass = MassProperties(**{k: float(v) for k, v in mass_values.items()})
        engine = None
        if engine_values is not None:
            # a relative folder is the aircraft file's neighbour, not the working directory's
            thrust_database = str(engine_values["thrust_database"])
            beside = path.parent / thrust_database
            if not Path(thrust_database).is_absolute() and beside.is_dir():
                thrust_database = str(beside)
            engine = EngineInstallation(
                thrust_database=thrust_database,
                thrust_variant=str(engine_values["thrust_variant"]),
                angular_momentum=float(engine_values["angular_momentum"]),
            )
        nozzle = None
        if nozzle_values is not None:
            position = nozzle_values.pop("position")
            if not isinstance(position, list | tuple):
                raise AircraftDataError(
                    f"nozzle.position must be a list [x, y, z], got {position!r}"
                )
            nozzle = ThrustVectoringNozzle(
                position=tuple(float(v) for v in position),  # type: ignore[arg-type]
                limits=NozzleLimits(**{k: float(v) for k, v in nozzle_values.items()}),
            )
    except (TypeError, ValueError) as error:
        raise AircraftDataError(f"{path}: {error}") from None
    surfaces = parse_surfaces(document.get("surfaces"), str(path), references)
    fcs = parse_fcs(document.get("fcs"), str(path), path.parent, "f16")
    return AircraftData(
        name=str(document.get("name", path.stem)),
        description=str(document.get("description", "")),
        geometry=geometry,
        mass=mass,
        engine=engine,
        nozzle=nozzle,
        surfaces=surfaces,
        fcs=fcs,
        provenance=provenance,
        references={str(k): str(v) for k, v in references.items()},
        source=path,
    )
