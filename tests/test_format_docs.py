"""The hand-written file formats of docs/formats/: each document's example, taken from the
markdown as it stands, loads with the project's own loader and gives back the values written
(read independently here with a plain YAML/JSON parser)."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from highalpha.aircraft import load_aircraft
from highalpha.aircraft.aircraft_data import (
    EngineInstallation,
    MassProperties,
    NozzleLimits,
    ReferenceGeometry,
    field_units,
)
from highalpha.database import apply_edits, load_database, load_edits
from highalpha.flight import QUANTITIES, load_channel_map
from highalpha.synthetic import MANOEUVRES, CampaignPlan
from highalpha.tables import Table
from highalpha.units import conversion

FORMATS = Path(__file__).resolve().parents[1] / "docs" / "formats"
_BLOCK = re.compile(r"^```(yaml|json)\n(.*?)^```", re.MULTILINE | re.DOTALL)


def _example(document: str, tmp_path: Path) -> tuple[Path, Any]:
    """The one example block of a document, written to a file, and its plain parse."""
    blocks = _BLOCK.findall((FORMATS / document).read_text(encoding="utf-8"))
    assert len(blocks) == 1, f"{document}: expected one yaml/json example, found {len(blocks)}"
    language, text = blocks[0]
    path = tmp_path / f"example.{language}"
    path.write_text(text, encoding="utf-8")
    return path, (json.loads(text) if language == "json" else yaml.safe_load(text))


def test_the_channel_map_example_loads_as_written(tmp_path: Path) -> None:
    path, written = _example("channel_map.md", tmp_path)
    loaded = load_channel_map(path)
    assert (loaded.aircraft, loaded.flight, loaded.test_point, loaded.description) == (
        written["aircraft"],
        written["flight"],
        written["test_point"],
        written["description"],
    )
    assert dict(loaded.file_options) == written["file"]
    assert loaded.sample_rate == written["sample_rate"]["value"]  # already in Hz
    assert list(loaded.channels) == list(written["channels"])
    for name, entry in written["channels"].items():
        spec = loaded.channels[name]
        assert spec.quantity == name and name in QUANTITIES
        assert (spec.column, spec.unit) == (entry["column"], entry["unit"]), name
        assert (spec.scale, spec.offset) == (entry.get("scale", 1.0), entry.get("offset", 0.0))
        assert (spec.noise, spec.lag) == (entry.get("noise"), entry.get("lag")), name
    assert list(loaded.constants) == list(written["constants"])
    for name, entry in written["constants"].items():
        constant = loaded.constants[name]
        assert (constant.value, constant.unit) == (entry["value"], entry["unit"]), name
        assert constant.noise == entry.get("noise"), name
    sensors = written["sensors"]
    assert loaded.sensors.reference == sensors["reference"]
    assert loaded.sensors.beta_vane_kind == sensors["beta_vane_kind"]
    inch = conversion("in", "ft").factor
    assert inch == pytest.approx(1.0 / 12.0, rel=1e-15)  # the positions are written in inches
    for name in ("accelerometer", "alpha_vane", "beta_vane", "airspeed_probe"):
        # feet from inches: one multiplication, so equal to the rounding of a double
        np.testing.assert_allclose(
            loaded.sensors.position(name), np.array(sensors[name]) / 12.0, rtol=1e-15
        )


def test_the_edit_file_example_loads_and_applies_as_written(tmp_path: Path) -> None:
    path, written = _example("edit_file.md", tmp_path)
    edits = load_edits(path)
    assert len(edits) == len(written)
    for edit, entry in zip(edits, written, strict=True):
        assert (edit.kind, edit.table) == (entry["kind"], entry["table"])
        assert edit.region == {k: tuple(v) for k, v in entry.get("region", {}).items()}
        assert edit.blend == entry.get("blend", {})
        assert edit.value == entry.get("value")
        assert edit.reason == entry["reason"]
        assert edit.flights == tuple(entry.get("flights", ()))
        if edit.kind == "mirror_sideslip":
            assert edit.parity == entry["parity"]
    # the {"edits": [...]} form is the same file
    wrapped = tmp_path / "wrapped.json"
    wrapped.write_text(json.dumps({"edits": written}))
    assert load_edits(wrapped) == edits
    # applied to f16, the values follow the formulas the document states
    base = load_database("f16")
    new = apply_edits(base, edits, "the documented example")
    for entry in written:
        _check_edit(base.tables[entry["table"]], new.tables[entry["table"]], entry)


def _check_edit(old_table: Table, new_table: Table, entry: dict[str, Any]) -> None:
    old, new = old_table.values, new_table.values
    axes = {a.variable: (i, a.values) for i, a in enumerate(old_table.axes)}
    region, blend = entry.get("region", {}), entry.get("blend", {})

    def mask(inside: bool) -> np.ndarray:
        """Cells inside every region range (or beyond every blend, for inside=False)."""
        selected = np.ones(old.shape, bool) if inside else np.zeros(old.shape, bool)
        for variable, (low, high) in region.items():
            if entry["kind"] == "mirror_sideslip" and variable == "beta":
                continue
            axis, values = axes[variable]
            width = blend.get(variable, 0.0)
            shape = [1] * old.ndim
            shape[axis] = -1
            if inside:
                selected &= ((values >= low) & (values <= high)).reshape(shape)
            else:
                far = (values < low - width) | (values > high + width)
                selected |= far.reshape(shape)
        return np.broadcast_to(selected, old.shape)

    inside, outside = mask(True), mask(False)
    assert inside.any() and outside.any(), entry["table"]
    # beyond the blend nothing moves, bit for bit
    np.testing.assert_array_equal(new[outside], old[outside])
    value = entry.get("value")
    if entry["kind"] == "scale":
        expected = old * value
    elif entry["kind"] == "add":
        expected = old + value
    elif entry["kind"] == "replace":
        expected = np.full(old.shape, float(value))
    else:  # mirror_sideslip, parity odd: C(b) = 2 C(0) - C(-b) on the replaced side
        axis, beta = axes["beta"]
        low, high = region["beta"]
        moved = np.moveaxis(old, axis, -1)
        zero = moved[..., [int(np.flatnonzero(beta == 0.0)[0])]]
        mirrored = np.moveaxis(2.0 * zero - moved[..., ::-1], -1, axis)
        side = ((beta >= low) & (beta <= high)).reshape([-1 if k == axis else 1 for k in range(3)])
        inside = inside & np.broadcast_to(side, old.shape)
        expected = mirrored
    # a few roundings per cell (the blend weight is exactly 1 inside): 4 ulp of the largest value
    atol = 4 * np.finfo(float).eps * max(1.0, float(np.abs(old).max()))
    np.testing.assert_allclose(new[inside], expected[inside], rtol=0, atol=atol)


def test_the_campaign_plan_example_loads_as_written(tmp_path: Path) -> None:
    path, written = _example("campaign_plan.md", tmp_path)
    plan = CampaignPlan.load(path)
    assert (plan.name, plan.description) == (written["name"], written["description"])
    assert (plan.rate_hz, plan.noise, plan.seed) == (
        written["rate_hz"],
        written["noise"],
        written["seed"],
    )
    assert len(plan.points) == len(written["points"])
    for point, entry in zip(plan.points, written["points"], strict=True):
        assert (point.flight, point.test_point, point.manoeuvre) == (
            entry["flight"],
            entry["test_point"],
            entry["manoeuvre"],
        )
        assert point.seed == entry.get("seed") and point.manoeuvre in MANOEUVRES
    # the plan round-trips through its own plain form
    assert CampaignPlan.from_dict(plan.to_dict()) == plan


def test_the_aircraft_example_loads_as_written_and_is_the_bundled_f16(tmp_path: Path) -> None:
    path, written = _example("aircraft.md", tmp_path)
    loaded = load_aircraft(path)
    assert (loaded.name, loaded.description) == (written["name"], written["description"])
    assert loaded.references == written["references"]
    sections = {
        "reference_geometry": loaded.geometry,
        "mass_properties": loaded.mass,
        "engine": loaded.engine,
        "nozzle": loaded.nozzle.limits,
    }
    for section, values in sections.items():
        for name, entry in written[section].items():
            if name == "position":
                assert loaded.nozzle.position_ft.tolist() == entry["value"]
            else:
                assert getattr(values, name) == entry["value"], f"{section}.{name}"
            provenance = loaded.provenance[section][name]
            assert provenance == {k: v for k, v in entry.items() if k != "value"}
    bundled = load_aircraft("f16")
    assert loaded.geometry == bundled.geometry and loaded.mass == bundled.mass
    assert loaded.engine == bundled.engine and loaded.nozzle == bundled.nozzle
    assert loaded.fcs == bundled.fcs and loaded.surfaces == bundled.surfaces


def test_the_aircraft_field_table_is_the_loaders() -> None:
    text = (FORMATS / "aircraft.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| `(\w+)\.(\w+)` \| `([^`]*)` \|", text, re.MULTILINE)
    documented = {(s, f): u.strip("'") for s, f, u in rows}
    expected = {("nozzle", "position"): "ft"}
    for section, kind in (
        ("reference_geometry", ReferenceGeometry),
        ("mass_properties", MassProperties),
        ("engine", EngineInstallation),
        ("nozzle", NozzleLimits),
    ):
        expected |= {(section, name): unit for name, unit in field_units(kind).items()}
    assert documented == expected
