"""Hostile database folders (``model eval --db``, ``db log``) and output folders of a save."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import pytest

from highalpha.database import load_database, resolve_database

F16 = resolve_database("f16")
EVAL = ["model", "eval", "alpha=10", "V=300", "dlef=0", "--db"]


def _copy(hostile) -> Path:
    return hostile.copy(F16, "db")


def _manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text(encoding="utf-8"))


def _write_manifest(folder: Path, manifest: dict) -> None:
    (folder / "manifest.json").write_text(json.dumps(manifest), encoding="utf-8")


def _rehash(folder: Path, manifest: dict | None = None) -> None:
    """Recompute every hash of the manifest (so only the damage itself is wrong)."""
    from highalpha.database.files import sha256

    manifest = manifest or _manifest(folder)
    for relative in list(manifest.get("files", {})):
        file = folder / relative
        if file.is_file() and not file.is_symlink():
            manifest["files"][relative] = sha256(file.read_bytes())
    hashes = manifest.get("files", {})
    manifest["digest"] = sha256(json.dumps(hashes, sort_keys=True).encode())
    _write_manifest(folder, manifest)


def _edit_file(relative: str, change: Callable[[str], str]) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        path = folder / relative
        path.write_text(change(path.read_text(encoding="utf-8")), encoding="utf-8")
        _rehash(folder)

    return damage


def _edit_manifest(change: Callable[[dict], None]) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        manifest = _manifest(folder)
        change(manifest)
        _write_manifest(folder, manifest)

    return damage


def _escape(folder: Path) -> None:
    """A table moved outside the folder, listed with a correct hash through '..'."""
    outside = folder.parent / "elsewhere"
    outside.mkdir()
    os.replace(folder / "tables" / "CX_basic.json", outside / "x.json")
    manifest = _manifest(folder)
    manifest["files"]["tables/../../elsewhere/x.json"] = manifest["files"].pop(
        "tables/CX_basic.json"
    )
    _rehash(folder, manifest)


def _symlink(folder: Path) -> None:
    outside = folder.parent / "outside.json"
    os.replace(folder / "tables" / "CX_basic.json", outside)
    (folder / "tables" / "CX_basic.json").symlink_to(outside)


def _absolute(folder: Path) -> None:
    manifest = _manifest(folder)
    target = str(folder / "tables" / "CX_basic.json")
    manifest["files"][target] = manifest["files"].pop("tables/CX_basic.json")
    _write_manifest(folder, manifest)


def _table_json(name: str, change: Callable[[dict], None]) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        path = folder / "tables" / f"{name}.json"
        document = json.loads(path.read_text(encoding="utf-8"))
        change(document)
        path.write_text(json.dumps(document), encoding="utf-8")
        _rehash(folder)

    return damage


def _breakpoints(change: Callable[[dict], None]) -> Callable[[Path], None]:
    def damage(folder: Path) -> None:
        path = folder / "breakpoints.json"
        document = json.loads(path.read_text(encoding="utf-8"))
        change(document)
        path.write_text(json.dumps(document), encoding="utf-8")
        _rehash(folder)

    return damage


def _set_key(key: str, value: object) -> Callable[[dict], None]:
    return lambda document: document.__setitem__(key, value)


def _first_set(change: Callable[[dict], None]) -> Callable[[dict], None]:
    return lambda document: change(document["sets"][sorted(document["sets"])[0]])


DATABASE_CASES: dict[str, tuple[Callable[[Path], None], str]] = {
    "no manifest": (lambda f: (f / "manifest.json").unlink(), "no manifest.json"),
    "manifest not JSON": (lambda f: (f / "manifest.json").write_text("{"), "not valid JSON"),
    "manifest binary": (lambda f: (f / "manifest.json").write_bytes(b"\xff\xfe\x00"), "manifest"),
    "manifest a list": (lambda f: (f / "manifest.json").write_text("[]"), "manifest"),
    "manifest format": (_edit_manifest(_set_key("format", "other/1")), "manifest"),
    "files a list": (_edit_manifest(_set_key("files", [])), "'files' must map"),
    "files hash a number": (
        _edit_manifest(lambda m: m["files"].__setitem__("breakpoints.json", 5)),
        "'files' must map",
    ),
    "path escaping with ..": (_escape, "nothing outside the database folder"),
    "absolute path": (_absolute, "nothing outside the database folder"),
    "backslash path": (
        _edit_manifest(
            lambda m: m["files"].__setitem__(
                "tables\\CX_basic.json", m["files"].pop("tables/CX_basic.json")
            )
        ),
        "nothing outside",
    ),
    "symbolic link to outside": (_symlink, "symbolic link"),
    "hash mismatch": (
        lambda f: (f / "tables" / "CX_basic.json").write_text("{}"),
        "does not match the manifest hash",
    ),
    "file missing": (lambda f: (f / "tables" / "CX_basic.json").unlink(), "missing"),
    "extra file": (lambda f: (f / "tables" / "extra.json").write_text("{}"), "not listed"),
    "name missing": (_edit_manifest(lambda m: m.pop("name")), "'name' must be a string"),
    "version a list": (_edit_manifest(_set_key("version", [1])), "'version' must be a string"),
    "version boolean": (_edit_manifest(_set_key("version", True)), "'version' must be"),
    "history a mapping": (_edit_manifest(_set_key("history", {})), "'history' must be a list"),
    "parent a string": (_edit_manifest(_set_key("parent", "1")), "'parent' must be"),
    "description a number": (_edit_manifest(_set_key("description", 3)), "'description'"),
    "digest wrong": (_edit_manifest(_set_key("digest", "0" * 64)), "digest does not match"),
    "name unsafe": (_edit_manifest(_set_key("name", "../x")), "database name"),
    "breakpoints not JSON": (_edit_file("breakpoints.json", lambda t: t[:-5]), "not valid JSON"),
    "breakpoints sets a list": (_breakpoints(_set_key("sets", [])), "'sets' must be a mapping"),
    "breakpoint set a list": (
        _breakpoints(lambda d: d["sets"].__setitem__("alpha", [1, 2])),
        "must be a mapping",
    ),
    "breakpoint values text": (_breakpoints(_first_set(_set_key("values", "abc"))), "breakpoint"),
    "breakpoint values missing": (_breakpoints(_first_set(lambda s: s.pop("values"))), "malformed"),
    "breakpoints decreasing": (
        _breakpoints(_first_set(lambda s: s.__setitem__("values", s["values"][::-1]))),
        "breakpoints.json",
    ),
    "breakpoints with NaN": (
        _breakpoints(_first_set(lambda s: s["values"].__setitem__(1, float("nan")))),
        "breakpoints.json",
    ),
    "table not JSON": (_edit_file("tables/CX_basic.json", lambda t: t + "}"), "not valid JSON"),
    "table a list": (_edit_file("tables/CX_basic.json", lambda t: "[]"), "not a highalpha-table"),
    "table axes a mapping": (_table_json("CX_basic", _set_key("axes", {})), "'axes' must be"),
    "table axes strings": (_table_json("CX_basic", _set_key("axes", ["alpha"])), "'axes' must be"),
    "table unknown breakpoints": (
        _table_json("CX_basic", lambda d: d["axes"][0].__setitem__("breakpoints", "nope")),
        "unknown breakpoint set 'nope'",
    ),
    "table breakpoints a list": (
        _table_json("CX_basic", lambda d: d["axes"][0].__setitem__("breakpoints", [1])),
        "unknown breakpoint set",
    ),
    "table values wrong shape": (
        _table_json("CX_basic", lambda d: d.__setitem__("values", d["values"][:-1])),
        "CX_basic.json",
    ),
    "table values text": (_table_json("CX_basic", _set_key("values", "many")), "CX_basic.json"),
    "table values with null": (
        _table_json("CX_basic", lambda d: d["values"][0].__setitem__(0, None)),
        "CX_basic.json",
    ),
    "table name a number": (_table_json("CX_basic", _set_key("name", 3)), "must be strings"),
    "table unit a list": (_table_json("CX_basic", _set_key("unit", [])), "must be strings"),
    "table name mismatch": (_table_json("CX_basic", _set_key("name", "CY_basic")), "CY_basic"),
    "table provenance a list": (
        _table_json("CX_basic", _set_key("provenance", [])),
        "'provenance' must be",
    ),
    "table out_of_range unknown": (
        _table_json("CX_basic", _set_key("out_of_range", "wrap")),
        "CX_basic.json",
    ),
    "table missing values": (_table_json("CX_basic", lambda d: d.pop("values")), "'values'"),
    "table not UTF-8": (
        lambda f: ((f / "tables" / "CX_basic.json").write_bytes(b"\xff" * 10), _rehash(f)),
        "not UTF-8",
    ),
    "build-up not YAML": (_edit_file("buildup.yaml", lambda t: t + "\n  - ]["), "not valid YAML"),
    "build-up a list": (_edit_file("buildup.yaml", lambda t: "- 1\n"), "buildup.yaml"),
    "build-up alias bomb": (
        _edit_file(
            "buildup.yaml",
            lambda t: (
                'a: &a ["x","x","x","x","x","x","x","x","x"]\n'
                + "".join(
                    f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n"
                    for p, c in zip("abcdefgh", "bcdefghi", strict=True)
                )
                + t
            ),
        ),
        "alias bomb",
    ),
}


SPEED_BRAKE = "factor: dsb/60"  # the factor of CX.speed_brake in the f16 build-up
BUILDUP_CASES: dict[str, tuple[str, str, tuple[str, ...]]] = {
    # name: (text replaced, its replacement, fragments of the error line)
    "factor syntax error": (SPEED_BRAKE, "factor: dsb/*60", ("CX.speed_brake", "cannot parse")),
    "factor 5000 nested parentheses": (
        SPEED_BRAKE,
        "factor: " + "(" * 5000 + "dsb" + ")" * 5000,
        ("CX.speed_brake", "too many nested parentheses"),
    ),
    "factor 1000 unary minus": (
        SPEED_BRAKE,
        "factor: '" + "-" * 1000 + "dsb'",  # quoted, as the database writes it
        ("CX.speed_brake", "nested too deeply"),
    ),
    "factor sum of 30000 terms": (
        SPEED_BRAKE,
        "factor: " + "+".join(["dsb"] * 30_000),
        ("CX.speed_brake", "nested too deeply"),
    ),
    "factor 9**9**9**9": (
        SPEED_BRAKE,
        "factor: 9**9**9**9",
        ("CX.speed_brake", "'9 ** 9 ** 9' in '9**9**9**9' is not a finite number"),
    ),
    "factor times an overflow": (
        SPEED_BRAKE,
        "factor: dsb*9**9**9**9",
        ("CX.speed_brake", "is not a finite number"),
    ),
    "factor dividing by zero": (SPEED_BRAKE, "factor: 1/0", ("CX.speed_brake", "'1 / 0'")),
    "factor square root of -1": (
        SPEED_BRAKE,
        "factor: dsb*sqrt(-1)",
        ("CX.speed_brake", "not a finite number"),
    ),
    "factor unknown name": (SPEED_BRAKE, "factor: dsb/sixty", ("CX.speed_brake", "'sixty'")),
    "factor unknown function": (
        SPEED_BRAKE,
        "factor: erf(dsb)",
        ("CX.speed_brake", "unknown function or table 'erf'"),
    ),
    "factor inverse sine outside its domain": (
        SPEED_BRAKE,
        "factor: dsb*asin(2)",
        ("CX.speed_brake", "not a finite number"),
    ),
    "factor calling code": (
        SPEED_BRAKE,
        "factor: __import__('os').getcwd()",
        ("CX.speed_brake", "not allowed"),
    ),
    "factor overflowing in flight": (
        SPEED_BRAKE,
        "factor: dsb**1000",
        ("non-finite CX (CX.speed_brake)",),
    ),
    "table argument syntax error": (
        "args: [alpha, beta, dh]",
        "args: [alpha, beta, dh+]",
        ("CX.basic", "cannot parse"),
    ),
    "variable syntax error": (
        "expression: 1 - dlef/25",
        "expression: 1 - dlef/",
        ("variable 'lef_factor'", "cannot parse"),
    ),
}


@pytest.mark.parametrize("case", list(BUILDUP_CASES))
def test_a_bad_buildup_expression_is_named(hostile, case):
    old, new, fragments = BUILDUP_CASES[case]
    folder = _copy(hostile)
    text = (folder / "buildup.yaml").read_text(encoding="utf-8")
    assert old in text
    _edit_file("buildup.yaml", lambda t: t.replace(old, new, 1))(folder)
    # dsb = 30: the speed-brake factor is evaluated where it is not zero
    hostile.refused(
        ["model", "eval", "alpha=10", "V=300", "dlef=0", "dsb=30", "--db", folder], *fragments
    )


@pytest.mark.parametrize("case", list(DATABASE_CASES))
def test_a_damaged_database_is_refused(hostile, case):
    damage, fragment = DATABASE_CASES[case]
    folder = _copy(hostile)
    damage(folder)
    hostile.refused([*EVAL, folder], fragment)


@pytest.mark.parametrize("command", [["db", "log"], ["model", "info", "--db"]])
def test_every_command_reading_a_database_refuses_an_escaping_path(hostile, command):
    folder = _copy(hostile)
    _escape(folder)
    hostile.refused([*command, folder], "nothing outside the database folder")


def _edits(hostile, edits: object) -> Path:
    return hostile.write("edit.json", json.dumps(edits))


def test_saving_inside_a_database_folder_is_refused(hostile):
    folder = _copy(hostile)
    edit = _edits(hostile, [{"kind": "add", "table": "CX_basic", "value": 0.01}])
    hostile.refused(
        ["update", "apply", edit, "--db", folder, "--out", folder / "v2"],
        "inside the database folder",
    )
    load_database(folder)  # the parent still loads


def test_saving_over_an_existing_folder_is_refused(hostile):
    folder = _copy(hostile)
    (hostile.path("taken")).mkdir()
    edit = _edits(hostile, [{"kind": "add", "table": "CX_basic", "value": 0.01}])
    hostile.refused(["update", "apply", edit, "--db", folder, "--out", "taken"], "already exists")


def test_saving_under_a_file_is_refused(hostile):
    folder = _copy(hostile)
    hostile.write("afile", "x")
    edit = _edits(hostile, [{"kind": "add", "table": "CX_basic", "value": 0.01}])
    hostile.refused(["update", "apply", edit, "--db", folder, "--out", "afile/v2"], "afile")


def test_a_killed_save_leaves_nothing_after_the_next_save(hostile):
    """What a kill -9 during a save leaves (a staging folder) is cleaned by the next save."""
    folder = _copy(hostile)
    stale = hostile.path(".v2.partial-deadbeef")
    (stale / "tables").mkdir(parents=True)
    (stale / "tables" / "CX_basic.json").write_text("{half")
    edit = _edits(hostile, [{"kind": "add", "table": "CX_basic", "value": 0.01}])
    hostile.flagged(
        ["update", "apply", edit, "--db", folder, "--out", "v2"],
        lambda out: None,
        ("v2",),
    )
    assert not stale.exists()
    assert not any(".partial-" in p.name for p in hostile.folder.iterdir())
    assert load_database(hostile.path("v2")).parent["version"] == load_database(folder).version
