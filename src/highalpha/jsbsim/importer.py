"""Import a JSBSim aircraft: its aerodynamics as a database, the rest as ``aircraft.yaml``.

``import_aircraft(name_or_path, out)`` writes::

    out/database/        a highalpha database (highalpha.jsbsim.aerodynamics)
    out/aircraft.yaml    metrics, mass balance, control surfaces, engines
                         (highalpha.jsbsim.aircraft), the inputs and the JSBSim properties
                         they stand for, where the check data come from
    out/check_data.csv   JSBSim's own six coefficients at random states, with the inputs
                         (highalpha.jsbsim.check), so the import can be verified again later

A bare name is looked up in the aircraft folder of JSBSim's Python package; a path may be an
aircraft folder or its main XML file. Everything is converted and checked in memory first, then
written to a temporary folder renamed into place: a refused element or a failed check leaves
nothing behind.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import yaml

from highalpha.aircraft.aircraft_data import JSBSIM_AIRCRAFT_FORMAT
from highalpha.database import Database, load_database
from highalpha.jsbsim import aircraft as parts
from highalpha.jsbsim.aerodynamics import convert_aerodynamics
from highalpha.jsbsim.check import CheckResult, compare_with_jsbsim, jsbsim_check_data
from highalpha.jsbsim.functions import Context, InputUse, JSBSimImportError
from highalpha.jsbsim.package import aircraft_root, jsbsim_version
from highalpha.jsbsim.xmltree import XmlNode, read_xml, resolve_include
from highalpha.jsonvalue import JsonValue

__all__ = [
    "AIRCRAFT_FORMAT",
    "CHECK_FILE",
    "AircraftSource",
    "ConvertedAircraft",
    "ImportReport",
    "convert_aircraft",
    "import_aircraft",
    "locate_aircraft",
    "verify_import",
]

AIRCRAFT_FORMAT = JSBSIM_AIRCRAFT_FORMAT
CHECK_FILE = "check_data.csv"
DATABASE_FOLDER = "database"
AIRCRAFT_FILE = "aircraft.yaml"


@dataclass(frozen=True)
class AircraftSource:
    """Where a JSBSim aircraft is: its main file, folder and JSBSim root (for engines)."""

    name: str
    file: Path
    folder: Path
    jsbsim_root: Path | None

    @property
    def label(self) -> str:
        """The main file as provenance names it (``f16/f16.xml``)."""
        return f"{self.folder.name}/{self.file.name}"


def locate_aircraft(name_or_path: str | os.PathLike[str]) -> AircraftSource:
    """An aircraft by JSBSim name (its Python package's ``aircraft/`` folder), folder or file."""
    path = Path(name_or_path)
    if path.suffix == ".xml" and path.is_file():
        folder = path.parent
        return AircraftSource(folder.name, path, folder, _jsbsim_root_of(folder))
    if path.is_dir():
        main = path / f"{path.name}.xml"
        if not main.is_file():
            raise JSBSimImportError(f"{path}: no {path.name}.xml in the aircraft folder")
        return AircraftSource(path.name, main, path, _jsbsim_root_of(path))
    if os.sep in str(name_or_path) or "/" in str(name_or_path):
        raise JSBSimImportError(f"{name_or_path}: no such aircraft folder or file")
    root = aircraft_root()
    folder = root / "aircraft" / str(name_or_path)
    main = folder / f"{name_or_path}.xml"
    if not main.is_file():
        known = sorted(p.name for p in (root / "aircraft").iterdir() if p.is_dir())
        raise JSBSimImportError(
            f"{name_or_path}: not an aircraft of the jsbsim package ({len(known)} are: "
            f"{', '.join(known[:8])}, ...)"
        )
    return AircraftSource(str(name_or_path), main, folder, root)


def _jsbsim_root_of(folder: Path) -> Path | None:
    root = folder.parent.parent
    return root if (root / "engine").is_dir() else None


@dataclass
class ConvertedAircraft:
    """An aircraft converted in memory (nothing written yet)."""

    source: AircraftSource
    database: Database
    description: dict[str, JsonValue]
    inputs: dict[str, InputUse]
    notes: list[str] = field(default_factory=list)


def _functions(aero: XmlNode) -> dict[str, XmlNode]:
    found: dict[str, XmlNode] = {}
    for node in aero.iter():
        if node.tag == "function" and node.get("name"):
            found.setdefault(node.get("name").lstrip("/"), node)
    return found


def _declared(aero: XmlNode) -> dict[str, float]:
    declared = {}
    for node in aero.findall("property"):
        try:
            declared[node.data.lstrip("/")] = float(node.get("value", "0"))
        except ValueError:
            raise JSBSimImportError(
                f"{node.where}: <property value={node.get('value')!r}> is not a number"
            ) from None
    return declared


def convert_aircraft(name_or_path: str | os.PathLike[str]) -> ConvertedAircraft:
    """Convert an aircraft's aerodynamics and description (no JSBSim needed for a path)."""
    source = locate_aircraft(name_or_path)
    root = read_xml(source.file, source.label)
    if root.tag != "fdm_config":
        old = " (JSBSim's old text format)" if root.tag == "FDM_CONFIG" else ""
        raise JSBSimImportError(f"{root.where}: <{root.tag}> is not a JSBSim <fdm_config>{old}")
    aero_node = root.find("aerodynamics")
    if aero_node is None:
        raise JSBSimImportError(f"{root.where}: the aircraft has no <aerodynamics>")
    aero = resolve_include(aero_node, source.folder, label_root=source.folder.parent)
    metrics = parts.metrics(root)
    references = parts.reference_properties(metrics)
    for key, label in (("span", "wingspan"), ("chord", "chord"), ("wing_area", "wingarea")):
        if not metrics[key]["value"] > 0:
            raise JSBSimImportError(
                f"{root.where}: <metrics> {label} is {metrics[key]['value']:g}: the coefficients "
                f"are normalised by S, b and cbar, which must be positive"
            )
    context = Context(source.name, references, _functions(aero), _declared(aero))
    title = f"JSBSim aircraft {source.name} ({source.label}), aerodynamics imported by highalpha"
    header = root.find("fileheader")
    if header is not None and header.find("description") is not None:
        title += f": {header.find('description').data}"  # type: ignore[union-attr]
    converted = convert_aerodynamics(aero, context, title)
    database = Database(
        name=f"jsbsim-{source.name}",
        version="1",
        description=title,
        tables=dict(sorted(context.tables.items())),
        buildup=converted.buildup,
        history=[
            {
                "version": "1",
                "parent": None,
                "description": f"imported from JSBSim {source.label} by highalpha.jsbsim",
                "edits": [],
            }
        ],
    )
    surface_properties = sorted(
        alias
        for use in context.inputs.values()
        for alias in use.aliases
        if alias.startswith("fcs/")
    )
    control_surfaces = parts.surfaces(root, source.folder, surface_properties)
    description: dict[str, JsonValue] = {
        "format": AIRCRAFT_FORMAT,
        "name": source.name,
        "source": {"file": source.label, "root": root.get("name"), "release": root.get("release")},
        "frame": "JSBSim structural frame for locations: inches, x aft, y right, z up",
        "metrics": metrics,
        "mass_balance": parts.mass_balance(root, source.folder),
        "control_surfaces": control_surfaces,
        "fcs": "none",
        "surfaces": parts.surface_section(
            control_surfaces,
            {n: (u.spec.unit, sorted(u.aliases)) for n, u in context.inputs.items()},
        ),
        "engines": (
            parts.engines(root, source.folder, source.jsbsim_root) if source.jsbsim_root else []
        ),
        "aerodynamics": {
            "database": DATABASE_FOLDER,
            "force_axes": converted.force_system,
            "moment_axes": converted.moment_system,
            "components": sum(len(c) for c in converted.buildup["coefficients"].values()),
            "tables": len(context.tables),
            "moment_reference": "JSBSim's AERORP (metrics aero_rp)",
            "notes": converted.notes,
        },
        "inputs": {
            n: {
                "unit": u.spec.unit,
                "kind": u.spec.kind,
                "jsbsim": sorted(u.aliases) or [u.spec.readback],
                "readback": u.spec.readback,
            }
            for n, u in context.inputs.items()
        },
    }
    return ConvertedAircraft(source, database, description, dict(context.inputs), converted.notes)


@dataclass(frozen=True)
class ImportReport:
    """What an import wrote and how its database compares with JSBSim."""

    name: str
    out: Path
    tables: int
    components: int
    inputs: int
    check: CheckResult | None

    def to_dict(self) -> dict[str, JsonValue]:
        """Plain-JSON form."""
        return {
            "aircraft": self.name,
            "out": str(self.out),
            "tables": self.tables,
            "components": self.components,
            "inputs": self.inputs,
            "check": None
            if self.check is None
            else {"states": self.check.states, "worst_relative_error": self.check.errors},
        }


def import_aircraft(
    name_or_path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    states: int = 1000,
    seed: int = 0,
) -> ImportReport:
    """Convert, generate JSBSim check data (``states`` > 0), verify and write ``out/``."""
    target = Path(out)
    if target.exists():
        raise FileExistsError(f"{target}: already exists; an import is written to a new folder")
    converted = convert_aircraft(name_or_path)
    check = None
    result = None
    if states > 0:
        check = jsbsim_check_data(
            converted.source.file, converted.source.name, converted.inputs, states, seed
        )
        result = compare_with_jsbsim(converted.database, check)
        converted.description["check_data"] = {
            "file": CHECK_FILE,
            "states": len(check),
            "seed": seed,
            "jsbsim": jsbsim_version(),
            "method": "JSBSim evaluating its own aerodynamics at random states "
            "(highalpha.jsbsim.check): inputs as JSBSim holds them, then jsbsim_CX..jsbsim_Cn "
            "about the AERORP",
            "worst_relative_error": result.errors,
        }
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    try:
        converted.database.save(staging / DATABASE_FOLDER)
        text = yaml.safe_dump(converted.description, sort_keys=False, width=100)
        (staging / AIRCRAFT_FILE).write_text(text, encoding="utf-8")
        if check is not None:
            check.to_csv(staging / CHECK_FILE, index=False, float_format="%.17g")
        os.chmod(staging, 0o755)
        target.mkdir()
        os.rename(staging, target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    buildup = converted.database.buildup or {}
    return ImportReport(
        name=converted.source.name,
        out=target,
        tables=len(converted.database.tables),
        components=sum(len(c) for c in buildup["coefficients"].values()),
        inputs=len(converted.inputs),
        check=result,
    )


def verify_import(folder: str | os.PathLike[str]) -> CheckResult:
    """An imported aircraft folder's database against the JSBSim check data stored with it."""
    path = Path(folder)
    check_file = path / CHECK_FILE
    if not check_file.is_file():
        raise JSBSimImportError(f"{path}: no {CHECK_FILE} (imported with no check states)")
    return compare_with_jsbsim(load_database(path / DATABASE_FOLDER), pd.read_csv(check_file))
