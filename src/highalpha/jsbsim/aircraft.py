"""The non-aerodynamic description of a JSBSim aircraft: metrics, mass balance, surfaces, engines.

Values are converted with JSBSim's own factors (``FGXMLElement``'s table: 1 m = 3.2808399 ft,
1 lb = 0.45359237 kg, 1 slug ft^2 = 1.35594 kg m^2), so that they equal what JSBSim computes.
Locations stay in JSBSim's structural frame (inches; x aft, y right, z up), as in the file.

Products of inertia are given in highalpha's rigid-body convention, ``Ixz = integral of x z dm``
in body axes (x forward, z down). JSBSim's file gives them negated unless the mass balance says
``negated_crossproduct_inertia="false"``, and its ``inertia/ixz-slugs_ft2`` property is the
tensor element, ``-Ixz``: with the default, ``Ixz = -<ixz>`` of the file, ``Ixy = <ixy>``,
``Iyz = <iyz>``; with ``"false"``, ``Ixz = <ixz>``, ``Ixy = -<ixy>``, ``Iyz = -<iyz>`` (the
structural-to-body turn x -> -x, z -> -z changes the sign of the x-y and y-z products only).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from highalpha.jsbsim.functions import JSBSimImportError
from highalpha.jsbsim.tables import JSBSimTableError, read_table_data
from highalpha.jsbsim.xmltree import JSBSimXMLError, XmlNode, read_xml, resolve_include
from highalpha.jsonvalue import JsonValue
from highalpha.units import DEG_PER_RAD, KG_PER_LB, RAD_PER_DEG

__all__ = [
    "DEFAULT_SURFACE_LIMIT_DEG",
    "convert",
    "engines",
    "mass_balance",
    "metrics",
    "reference_properties",
    "surface_section",
    "surfaces",
]

#: Position limit (+-, deg) of a surface whose JSBSim FCS gives no fixed range.
DEFAULT_SURFACE_LIMIT_DEG = 30.0
_ROLE_WORDS = (
    ("pitch", ("elevator", "stabilator", "stab")),
    ("roll", ("aileron", "elevon")),
    ("yaw", ("rudder",)),
)

_M_FT = 3.2808399
_FACTORS: dict[str, dict[str, float]] = {
    "FT": {"FT": 1.0, "IN": 1.0 / 12.0, "M": _M_FT, "CM": 0.032808399, "KM": 3280.8399},
    "IN": {"IN": 1.0, "FT": 12.0, "M": _M_FT * 12.0, "CM": 0.032808399 * 12.0},
    "FT2": {"FT2": 1.0, "M2": _M_FT**2, "IN2": 1.0 / 144.0, "CM2": 0.032808399**2},
    "RAD": {"RAD": 1.0, "DEG": RAD_PER_DEG},
    "LBS": {"LBS": 1.0, "KG": 1.0 / KG_PER_LB, "N": 0.22482},
    "SLUG*FT2": {"SLUG*FT2": 1.0, "KG*M2": 1.0 / 1.35594},
}


def convert(node: XmlNode, target: str) -> float:
    """The number in ``node`` in JSBSim unit ``target`` (no ``unit`` attribute: already in it)."""
    try:
        value = float(node.data)
    except ValueError:
        raise JSBSimImportError(
            f"{node.where}: <{node.tag}> {node.data!r} is not a number"
        ) from None
    unit = node.get("unit", target).upper()
    factor = _FACTORS[target].get(unit)
    if factor is None:
        raise JSBSimImportError(
            f"{node.where}: <{node.tag} unit={node.get('unit')!r}>: unit not known for "
            f"{target} (use {', '.join(_FACTORS[target])})"
        )
    return value * factor


def _triplet(node: XmlNode, names: Sequence[str] = ("x", "y", "z"), target: str = "IN") -> list:
    unit = node.get("unit", target).upper()
    factor = _FACTORS[target].get(unit)
    if factor is None:
        raise JSBSimImportError(f"{node.where}: <{node.tag} unit={unit!r}>: unit not known")
    values = []
    for axis in names:
        child = node.find(axis)
        try:
            values.append(0.0 if child is None else float(child.data) * factor)
        except ValueError:
            raise JSBSimImportError(f"{child.where}: <{axis}> is not a number") from None
    return values


def _entry(
    value: JsonValue, unit: str, node: XmlNode | None, note: str = ""
) -> dict[str, JsonValue]:
    entry: dict[str, JsonValue] = {"value": value, "unit": unit}
    if node is not None:
        entry["source"] = f"{node.label}:{node.line} <{node.tag}>"
    if note:
        entry["note"] = note
    return entry


def _locations(node: XmlNode) -> dict[str, XmlNode]:
    return {loc.get("name"): loc for loc in node.findall("location")}


def metrics(root: XmlNode) -> dict[str, JsonValue]:
    """The ``<metrics>`` of an aircraft: areas (ft^2), lengths (ft), locations (in)."""
    node = root.find("metrics")
    if node is None:
        raise JSBSimImportError(f"{root.where}: no <metrics> element")
    doc: dict[str, JsonValue] = {}
    fields = (
        ("wingarea", "wing_area", "FT2", "ft^2"),
        ("wingspan", "span", "FT", "ft"),
        ("chord", "chord", "FT", "ft"),
        ("wing_incidence", "wing_incidence", "RAD", "rad"),
        ("htailarea", "htail_area", "FT2", "ft^2"),
        ("htailarm", "htail_arm", "FT", "ft"),
        ("vtailarea", "vtail_area", "FT2", "ft^2"),
        ("vtailarm", "vtail_arm", "FT", "ft"),
    )
    for tag, key, target, unit in fields:
        child = node.find(tag)
        doc[key] = _entry(0.0 if child is None else convert(child, target), unit, child)
    for jsbsim_name, key in (("AERORP", "aero_rp"), ("EYEPOINT", "eyepoint"), ("VRP", "vrp")):
        location = _locations(node).get(jsbsim_name)
        value = [0.0, 0.0, 0.0] if location is None else _triplet(location)
        doc[key] = _entry(value, "in", location, "structural frame: x aft, y right, z up")
    return doc


def reference_properties(doc: dict[str, JsonValue]) -> dict[str, tuple[str, float, str]]:
    """JSBSim ``metrics/*`` properties -> (build-up reference name, value, unit)."""
    v = {k: e["value"] for k, e in doc.items()}
    chord, area, span = v["chord"], v["wing_area"], v["span"]
    lh = v["htail_arm"] / chord if chord else 0.0
    lv = v["vtail_arm"] / chord if chord else 0.0  # JSBSim divides the fin arm by cbar too
    vbarh = v["htail_arm"] * v["htail_area"] / (chord * area) if chord and area else 0.0
    vbarv = v["vtail_arm"] * v["vtail_area"] / (span * area) if chord and area and span else 0.0
    table = {
        "metrics/Sw-sqft": ("S", area, "ft^2"),
        "metrics/bw-ft": ("b", span, "ft"),
        "metrics/cbarw-ft": ("cbar", chord, "ft"),
        "metrics/iw-rad": ("iw", v["wing_incidence"], "rad"),
        "metrics/iw-deg": ("iw_deg", v["wing_incidence"] * DEG_PER_RAD, "deg"),
        "metrics/Sh-sqft": ("Sh", v["htail_area"], "ft^2"),
        "metrics/lh-ft": ("lh", v["htail_arm"], "ft"),
        "metrics/Sv-sqft": ("Sv", v["vtail_area"], "ft^2"),
        "metrics/lv-ft": ("lv", v["vtail_arm"], "ft"),
        "metrics/lh-norm": ("lh_norm", lh, "1"),
        "metrics/lv-norm": ("lv_norm", lv, "1"),
        "metrics/vbarh-norm": ("vbarh", vbarh, "1"),
        "metrics/vbarv-norm": ("vbarv", vbarv, "1"),
    }
    for axis, k in zip("xyz", range(3), strict=True):
        table[f"metrics/aero-rp-{axis}-in"] = (f"aero_rp_{axis}", v["aero_rp"][k], "in")
        table[f"metrics/eyepoint-{axis}-in"] = (f"eyepoint_{axis}", v["eyepoint"][k], "in")
        table[f"metrics/visualrefpoint-{axis}-in"] = (f"vrp_{axis}", v["vrp"][k], "in")
    return table


def mass_balance(root: XmlNode, folder: Path) -> dict[str, JsonValue]:
    """Empty weight (lbf), inertias (slug ft^2, highalpha's signs), c.g. and point masses (in)."""
    node = root.find("mass_balance")
    if node is None:
        raise JSBSimImportError(f"{root.where}: no <mass_balance> element")
    node = resolve_include(node, folder)
    negated = node.get("negated_crossproduct_inertia") != "false"
    raw = {}
    for tag in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
        child = node.find(tag)
        raw[tag] = (0.0 if child is None else convert(child, "SLUG*FT2"), child)
    sign = {"ixy": 1.0, "ixz": -1.0, "iyz": 1.0} if negated else {
        "ixy": -1.0, "ixz": 1.0, "iyz": -1.0}  # fmt: skip
    doc: dict[str, JsonValue] = {}
    weight = node.find("emptywt")
    doc["empty_weight"] = _entry(0.0 if weight is None else convert(weight, "LBS"), "lbf", weight)
    for tag in ("ixx", "iyy", "izz"):
        value, child = raw[tag]
        doc[tag] = _entry(value, "slug*ft^2", child)
    for tag in ("ixy", "ixz", "iyz"):
        value, child = raw[tag]
        doc[tag] = _entry(
            sign[tag] * value + 0.0,
            "slug*ft^2",
            child,
            f"integral of {tag[1]}{tag[2]} dm in body axes (x forward, z down); the file's "
            f"value times {sign[tag]:+g} (negated_crossproduct_inertia="
            f"{'true' if negated else 'false'})",
        )
    cg = _locations(node).get("CG")
    doc["cg"] = _entry(
        [0.0, 0.0, 0.0] if cg is None else _triplet(cg),
        "in",
        cg,
        "empty-weight c.g., structural frame",
    )
    points = []
    for point in node.findall("pointmass"):
        weight_node = point.find("weight")
        location = point.find("location")
        points.append(
            {
                "name": point.get("name"),
                "weight": _entry(
                    0.0 if weight_node is None else convert(weight_node, "LBS"), "lbf", weight_node
                ),
                "location": _entry(
                    [0.0, 0.0, 0.0] if location is None else _triplet(location), "in", location
                ),
            }
        )
    doc["point_masses"] = points
    doc["jsbsim_ixz_property"] = (
        "JSBSim's inertia/ixz-slugs_ft2 is the tensor element, -Ixz in this file's convention"
    )
    return doc


_SURFACE_OUTPUTS = ("-pos-rad", "-pos-deg", "-pos-norm")


def surfaces(root: XmlNode, folder: Path, aero_inputs: Sequence[str]) -> list[dict[str, JsonValue]]:
    """Control-surface positions: FCS components writing ``fcs/*-pos-*``, and what the
    aerodynamics reads (``aero_inputs``: the JSBSim properties of the surface inputs)."""
    found: dict[str, dict[str, JsonValue]] = {}
    nodes: list[XmlNode] = []
    for tag in ("flight_control", "system", "autopilot"):
        for element in root.findall(tag):
            try:
                nodes.append(resolve_include(element, folder, (folder / "Systems",)))
            except JSBSimXMLError:
                continue  # a system file JSBSim would also miss: no surface from it
    for system in nodes:
        for node in system.iter():
            output = node.find("output")
            if output is None or not output.data.startswith("fcs/"):
                continue
            if not output.data.endswith(_SURFACE_OUTPUTS):
                continue
            entry: dict[str, JsonValue] = {
                "property": output.data,
                "component": node.get("name"),
                "type": node.tag,
                "source": f"{node.label}:{node.line}",
            }
            limits = node.find("range") or node.find("clipto")
            if limits is not None and limits.find("min") is not None:
                try:
                    entry["range"] = [
                        float(limits.find("min").data),  # type: ignore[union-attr]
                        float(limits.find("max").data),  # type: ignore[union-attr]
                    ]
                except (ValueError, AttributeError):
                    pass  # a range given by a property: JSBSim's, not a number to report
            traverse = node.find("traverse")
            if "range" not in entry and traverse is not None:
                try:
                    positions = [
                        float(p.find("position").data)  # type: ignore[union-attr]
                        for p in traverse.findall("setting")
                    ]
                    entry["range"] = [min(positions), max(positions)]
                except (ValueError, AttributeError):
                    pass  # a traverse without plain positions: no fixed range
            for tag in ("gain", "rate_limit", "lag"):
                child = node.find(tag)
                if child is not None:
                    try:
                        entry[tag] = float(child.data)
                    except ValueError:
                        pass  # given by a property or per direction: no fixed number
            found.setdefault(output.data, entry)
    for prop in aero_inputs:
        found.setdefault(prop, {"property": prop, "component": None, "type": "read by the aero"})
    return [found[k] for k in sorted(found)]


def _engine_file(name: str, folder: Path, root: Path) -> Path | None:
    for base in (folder / "Engines", folder, root / "engine"):
        for candidate in (base / name, base / f"{name}.xml"):
            if candidate.is_file():
                return candidate
    return None


def _thrust_tables(engine: XmlNode) -> dict[str, JsonValue]:
    tables = {}
    for function in engine.findall("function"):
        table = function.find("table")
        if table is None:
            continue
        try:
            data = read_table_data(table)
        except JSBSimTableError:
            continue  # not a plain table: JSBSim's own concern, nothing to report
        variables = [v.data for v in table.findall("independentVar")]
        tables[function.get("name")] = {
            "source": f"{function.label}:{function.line}",
            "independent_variables": variables,
            "breakpoints": [axis.tolist() for axis in data.axes],
            "values": data.values.tolist(),
        }
    return tables


def engines(root: XmlNode, folder: Path, jsbsim_root: Path) -> list[dict[str, JsonValue]]:
    """Engines and thrusters of ``<propulsion>``: files, type, location (in), orientation (deg),
    rated thrusts (lbf) and the thrust tables the engine file has (turbines: idle, military and
    augmented thrust over Mach and density altitude, normalised by the rated thrusts)."""
    propulsion = root.find("propulsion")
    if propulsion is None:
        return []
    propulsion = resolve_include(propulsion, folder)
    out = []
    for engine in propulsion.findall("engine"):
        entry: dict[str, JsonValue] = {"file": engine.get("file"), "source": engine.where}
        location = engine.find("location")
        if location is not None:
            entry["location"] = _entry(_triplet(location), "in", location)
        path = _engine_file(engine.get("file"), folder, jsbsim_root)
        if path is not None:
            try:
                model = read_xml(path, f"engine/{path.name}")
            except JSBSimXMLError as error:
                entry["note"] = str(error)
            else:
                entry["type"] = model.tag
                for tag in ("milthrust", "maxthrust"):
                    child = model.find(tag)
                    if child is not None:
                        entry[tag] = _entry(convert(child, "LBS"), "lbf", child)
                tables = _thrust_tables(model)
                if tables:
                    entry["thrust_tables"] = tables
        thruster = engine.find("thruster")
        if thruster is not None:
            data: dict[str, JsonValue] = {"file": thruster.get("file")}
            if thruster.find("location") is not None:
                data["location"] = _entry(_triplet(thruster.find("location")), "in", thruster)
            orient = thruster.find("orient")
            if orient is not None:
                angles = _triplet(orient, ("roll", "pitch", "yaw"), "RAD")
                data["orient"] = _entry([a * DEG_PER_RAD for a in angles], "deg", orient)
            entry["thruster"] = data
        out.append(entry)
    return out


def _base(prop: str) -> str:
    for suffix in _SURFACE_OUTPUTS:
        if prop.endswith(suffix):
            return prop[: -len(suffix)]
    return prop


def surface_section(
    control_surfaces: Sequence[dict[str, JsonValue]], inputs: dict[str, tuple[str, Sequence[str]]]
) -> dict[str, JsonValue]:
    """The ``surfaces:`` of an imported aircraft: one per build-up input read from ``fcs/*-pos-*``.

    ``inputs`` maps a build-up input to (its unit, the JSBSim properties that carry it). Limits:
    the ``<range>`` (times ``<gain>``) or ``<clipto>`` of the FCS component writing the
    ``-pos-rad``/``-pos-deg`` property; without one, +-:data:`DEFAULT_SURFACE_LIMIT_DEG` deg.
    Rate limit: an ``<actuator>``'s ``<rate_limit>``, else none. Actuator: an ``<actuator>``'s
    ``<lag>`` (JSBSim's ``C/(s+C)``: time constant 1/C), else none. Sign +1 (the build-up input
    is the JSBSim position). Role: from the name (elevator, aileron, rudder), first one only.
    """
    by_property = {entry["property"]: entry for entry in control_surfaces}
    out: dict[str, JsonValue] = {}
    taken: set[str] = set()
    for name, (unit, properties) in inputs.items():
        fcs = [p for p in properties if p.startswith("fcs/") and p.endswith(_SURFACE_OUTPUTS[:2])]
        if not fcs or unit not in ("deg", "rad"):
            continue
        prop = fcs[0]
        entry = by_property.get(prop) or by_property.get(_base(prop) + "-pos-rad") or {}
        to_unit = 1.0 if unit == "rad" else DEG_PER_RAD
        location = entry.get("source", "")
        limits = entry.get("range")
        if limits is not None:
            in_deg = entry["property"].endswith("-deg")
            convert_unit = (
                1.0 if in_deg == (unit == "deg") else (RAD_PER_DEG if in_deg else to_unit)
            )
            scale = entry.get("gain", 1.0) * convert_unit
            low, high = sorted(v * scale for v in limits)
            note = f"range of FCS component {entry.get('component')!r} ({entry.get('type')})"
        else:
            low, high = -DEFAULT_SURFACE_LIMIT_DEG, DEFAULT_SURFACE_LIMIT_DEG
            if unit == "rad":
                low, high = low * RAD_PER_DEG, high * RAD_PER_DEG
            note = (
                f"no fixed range in the JSBSim FCS for {prop}: +-{DEFAULT_SURFACE_LIMIT_DEG:g} deg "
                "assumed"
            )
        limit = {"unit": unit, "source": location or "default", "note": note}
        surface: dict[str, JsonValue] = {
            "unit": unit,
            "feeds": [name],
            "sign": 1,
            "min": {"value": float(low), **limit},
            "max": {"value": float(high), **limit},
        }
        rate = entry.get("rate_limit")
        surface["rate"] = (
            {
                "value": float(rate) * to_unit,
                "unit": f"{unit}/s",
                "source": location,
                "note": "rate_limit of the JSBSim actuator",
            }
            if rate
            else {
                "value": "inf",
                "unit": f"{unit}/s",
                "source": "default",
                "note": "no rate limit in the JSBSim FCS",
            }
        )
        lag = entry.get("lag")
        surface["actuator"] = (
            {
                "value": 1.0 / float(lag),
                "unit": "s",
                "source": location,
                "note": "lag C of the JSBSim actuator, time constant 1/C",
            }
            if lag
            else "none"
        )
        lowered = name.lower()
        for role, words in _ROLE_WORDS:
            if role not in taken and any(word in lowered for word in words):
                surface["role"] = role
                taken.add(role)
                break
        out[name] = surface
    return out
