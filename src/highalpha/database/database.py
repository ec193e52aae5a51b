"""A versioned database of tables: a folder of readable text files with a manifest of hashes.

Layout of a database folder::

    manifest.json        name, version, parent, description, history, SHA-256 of every file
    breakpoints.json     the shared breakpoint sets, by name
    tables/<name>.json   one file per table: values, unit, axes, out-of-range policy, provenance
    buildup.yaml         (aerodynamic databases) how the coefficients are built from the tables

A database is never modified in place: :meth:`Database.derive` makes a new version that records
its parent, and :meth:`Database.save` writes it atomically to a new folder (a temporary folder
renamed into place), refusing to overwrite anything.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from glob import escape as glob_escape
from importlib import resources
from pathlib import Path

from highalpha.database.files import (
    DatabaseError,
    breakpoints_from_text,
    breakpoints_to_text,
    dump_json,
    dump_yaml,
    load_yaml,
    sha256,
    table_from_text,
    table_to_text,
)
from highalpha.jsonvalue import JsonValue
from highalpha.safeyaml import brief
from highalpha.tables import Breakpoints, Table

DATABASE_FORMAT = "highalpha-database/1"
_SAFE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$")
#: The only paths a manifest may list: nothing outside the folder, no sub-folders but tables/.
_MANIFEST_PATH = re.compile(
    r"^(breakpoints\.json|buildup\.yaml|tables/[A-Za-z0-9_][A-Za-z0-9_.\-]*\.json)$"
)
_PARTIAL = ".partial-"


def _check_name(name: str, what: str) -> None:
    if not _SAFE_NAME.match(name):
        raise DatabaseError(f"{what} name {name!r} must be letters, digits, '_', '.', '-'")


@dataclass
class Database:
    """Tables, shared breakpoint sets, the build-up definition and the version history.

    Attributes
    ----------
    name
        Name of the database (e.g. ``"f16"``).
    version
        Version label of this state of the database.
    description
        What this version is.
    tables
        Tables by name.
    buildup
        The build-up definition (parsed ``buildup.yaml``), or ``None`` for a plain table set.
    parent
        ``{"version": ..., "digest": ...}`` of the version this one was derived from.
    history
        Every version from the first to this one: version, parent, description, and the edits.
    """

    name: str
    version: str
    description: str
    tables: dict[str, Table]
    buildup: dict[str, JsonValue] | None = None
    parent: dict[str, str] | None = None
    history: list[dict[str, JsonValue]] = field(default_factory=list)
    source: Path | None = None

    def __post_init__(self) -> None:
        _check_name(self.name, "database")
        for name, table in self.tables.items():
            _check_name(name, "table")
            if name != table.name:
                raise DatabaseError(f"table stored as {name!r} is named {table.name!r}")
        self.breakpoints  # noqa: B018 - validates that shared sets are consistent

    # -- contents ----------------------------------------------------------------------------
    @property
    def breakpoints(self) -> dict[str, Breakpoints]:
        """Every breakpoint set the tables use, by name; a name means one set of values."""
        sets: dict[str, Breakpoints] = {}
        for table in self.tables.values():
            for axis in table.axes:
                known = sets.setdefault(axis.name, axis)
                if known != axis:
                    raise DatabaseError(
                        f"breakpoint set {axis.name!r} has different values or units in table "
                        f"{table.name!r} than in another table"
                    )
        return dict(sorted(sets.items()))

    def files(self) -> dict[str, str]:
        """Every file of the database (but the manifest) as relative path -> text."""
        texts = {"breakpoints.json": breakpoints_to_text(self.breakpoints)}
        for name in sorted(self.tables):
            texts[f"tables/{name}.json"] = table_to_text(self.tables[name])
        if self.buildup is not None:
            texts["buildup.yaml"] = dump_yaml(self.buildup)
        return texts

    def manifest(self, files: Mapping[str, str] | None = None) -> dict[str, JsonValue]:
        """The manifest document: identity, history and the hash of every file."""
        files = self.files() if files is None else files
        hashes = {path: sha256(text.encode()) for path, text in sorted(files.items())}
        return {
            "format": DATABASE_FORMAT,
            "name": self.name,
            "version": self.version,
            "parent": self.parent,
            "description": self.description,
            "digest": sha256(json.dumps(hashes, sort_keys=True).encode()),
            "files": hashes,
            "history": self.history,
        }

    @property
    def digest(self) -> str:
        """SHA-256 over the content hashes: one string that identifies this exact content."""
        return self.manifest()["digest"]

    # -- versions ----------------------------------------------------------------------------
    def derive(
        self,
        description: str,
        *,
        version: str | None = None,
        tables: Mapping[str, Table] | None = None,
        remove: Iterable[str] = (),
        buildup: dict[str, JsonValue] | None = None,
        edits: list[dict[str, JsonValue]] | None = None,
        name: str | None = None,
    ) -> Database:
        """A new version with some tables replaced or added (and the build-up, if given).

        The new version records this one as its parent (version and digest) and appends an
        entry to the history. This database is not changed.
        """
        new_tables = dict(self.tables)
        for table_name in remove:
            if table_name not in new_tables:
                raise DatabaseError(f"database {self.name!r} has no table {table_name!r} to remove")
            del new_tables[table_name]
        for table_name, table in (tables or {}).items():
            old = self.tables.get(table_name)
            if old is not None and old.axes != table.axes:
                raise DatabaseError(
                    f"table {table_name!r}: a replacement must keep the independent variables and "
                    f"breakpoints of the table it replaces"
                )
            new_tables[table_name] = table
        new_version = version or next_version(self.version)
        if new_version == self.version:
            raise DatabaseError(f"a derived database needs a new version, not {new_version!r}")
        parent = {"version": self.version, "digest": self.digest}
        entry = {
            "version": new_version,
            "parent": self.version,
            "description": description,
            "edits": edits or [],
        }
        return Database(
            name=name or self.name,
            version=new_version,
            description=description,
            tables=new_tables,
            buildup=self.buildup if buildup is None else buildup,
            parent=parent,
            history=[*self.history, entry],
        )

    # -- files -------------------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the database to a new folder ``path`` atomically; refuse an existing path."""
        target = Path(path)
        if target.exists() or target.is_symlink():
            raise DatabaseError(
                f"{target}: already exists; a database is never overwritten (save a new version "
                f"to a new folder)"
            )
        for folder in Path(os.path.abspath(target)).parents:
            if (folder / "manifest.json").is_file():
                raise DatabaseError(
                    f"{target}: inside the database folder {folder}; a database folder holds only "
                    "its own files (save beside it)"
                )
        target.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale_partials(target)
        files = self.files()
        manifest = self.manifest(files)
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name}{_PARTIAL}", dir=target.parent))
        try:
            (staging / "tables").mkdir()
            for relative, text in {**files, "manifest.json": dump_json(manifest)}.items():
                with open(staging / relative, "w", encoding="utf-8", newline="\n") as handle:
                    handle.write(text)
                    handle.flush()
                    os.fsync(handle.fileno())
            os.chmod(staging, 0o755)  # mkdtemp makes 0700; a database is readable like any folder
            # One rename puts the full folder in place; on POSIX, renaming a directory onto an
            # existing empty one would replace it, so refuse if the name appeared meanwhile
            # (no empty folder is ever made under the final name).
            if target.exists() or target.is_symlink():
                raise DatabaseError(f"{target}: appeared while saving; not overwritten")
            os.rename(staging, target)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
        with contextlib.suppress(OSError):
            fd = os.open(target.parent, os.O_RDONLY)
            os.fsync(fd)
            os.close(fd)
        return target

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Database:
        """Read a database folder, verifying every file against the manifest's hashes."""
        folder = Path(path)
        manifest_path = folder / "manifest.json"
        if not manifest_path.is_file():
            raise DatabaseError(f"{folder}: not a database (no manifest.json)")
        try:
            manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as error:
            raise DatabaseError(f"{manifest_path}: not valid JSON ({error})") from None
        if not isinstance(manifest, dict) or manifest.get("format") != DATABASE_FORMAT:
            raise DatabaseError(f"{manifest_path}: not a {DATABASE_FORMAT} manifest")
        _check_manifest(manifest, manifest_path)
        hashes = manifest.get("files", {})
        texts: dict[str, str] = {}
        root = folder.resolve()
        for relative, expected in hashes.items():
            file = folder / relative
            if file.is_symlink() or not file.resolve().is_relative_to(root):
                raise DatabaseError(f"{file}: a symbolic link or outside the database folder")
            if not file.is_file():
                raise DatabaseError(f"{file}: listed in the manifest but missing")
            data = file.read_bytes()
            if sha256(data) != expected:
                raise DatabaseError(
                    f"{file}: content does not match the manifest hash (changed outside the tools)"
                )
            try:
                texts[relative] = data.decode("utf-8")
            except UnicodeDecodeError:
                raise DatabaseError(f"{file}: not UTF-8 text") from None
        on_disk = {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()} - {
            "manifest.json"
        }
        extra = sorted(on_disk - set(hashes))
        if extra:
            raise DatabaseError(f"{folder / extra[0]}: file not listed in the manifest")
        if "breakpoints.json" not in texts:
            raise DatabaseError(f"{folder}: manifest lists no breakpoints.json")
        sets = breakpoints_from_text(texts["breakpoints.json"], str(folder / "breakpoints.json"))
        tables = {}
        for relative in sorted(texts):
            if relative.startswith("tables/") and relative.endswith(".json"):
                table = table_from_text(texts[relative], sets, str(folder / relative))
                if table.name != relative[len("tables/") : -len(".json")]:
                    raise DatabaseError(
                        f"{folder / relative}: holds table {brief(table.name)}; a table's file "
                        "is named after it"
                    )
                tables[table.name] = table
        buildup = None
        if "buildup.yaml" in texts:
            buildup = load_yaml(texts["buildup.yaml"], str(folder / "buildup.yaml"))
        if buildup is not None and not isinstance(buildup, dict):
            raise DatabaseError(f"{folder / 'buildup.yaml'}: must be a mapping")
        database = cls(
            name=manifest["name"],
            version=str(manifest["version"]),
            description=manifest.get("description", ""),
            tables=tables,
            buildup=buildup,
            parent=manifest.get("parent"),
            history=list(manifest.get("history", [])),
            source=folder,
        )
        if database.digest != manifest.get("digest"):
            raise DatabaseError(f"{manifest_path}: digest does not match the files")
        return database


def _check_manifest(manifest: Mapping[str, JsonValue], where: Path) -> None:
    """The manifest's fields have their types, and its paths stay inside the folder."""
    for key in ("name", "version"):
        if not isinstance(manifest.get(key), str | int) or isinstance(manifest.get(key), bool):
            raise DatabaseError(f"{where}: {key!r} must be a string")
    files = manifest.get("files", {})
    if not isinstance(files, dict) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in files.items()
    ):
        raise DatabaseError(f"{where}: 'files' must map relative paths to SHA-256 strings")
    for relative in files:
        if not _MANIFEST_PATH.match(relative):
            raise DatabaseError(
                f"{where}: file {brief(relative)} is not breakpoints.json, buildup.yaml or "
                "tables/<name>.json (nothing outside the database folder)"
            )
    if not isinstance(manifest.get("history", []), list):
        raise DatabaseError(f"{where}: 'history' must be a list")
    parent = manifest.get("parent")
    if parent is not None and not isinstance(parent, dict):
        raise DatabaseError(f"{where}: 'parent' must be a mapping or null")
    if not isinstance(manifest.get("description", ""), str):
        raise DatabaseError(f"{where}: 'description' must be a string")


def _remove_stale_partials(target: Path) -> None:
    """Remove what a killed save of ``target`` left (``.NAME.partial-*`` staging folders)."""
    for stale in target.parent.glob(f".{glob_escape(target.name)}{_PARTIAL}*"):
        if stale.is_dir() and not stale.is_symlink():
            shutil.rmtree(stale, ignore_errors=True)


def next_version(version: str) -> str:
    """The version after ``version``: "1" -> "2", "1.4" -> "1.5", "vista" -> "vista.1"."""
    head, _, last = version.rpartition(".")
    if last.isdigit():
        return f"{head}.{int(last) + 1}" if head else str(int(last) + 1)
    return f"{version}.1"


def bundled_databases() -> dict[str, Path]:
    """Databases shipped inside the package, by name."""
    root = Path(str(resources.files("highalpha") / "data" / "databases"))
    if not root.is_dir():
        return {}
    return {p.name: p for p in sorted(root.iterdir()) if (p / "manifest.json").is_file()}


def resolve_database(name_or_path: str | os.PathLike[str]) -> Path:
    """The folder of a bundled database name or a path; a clear error otherwise."""
    path = Path(name_or_path)
    if path.is_dir():
        return path
    bundled = bundled_databases()
    if str(name_or_path) in bundled:
        return bundled[str(name_or_path)]
    names = ", ".join(bundled) or "none"
    raise DatabaseError(f"{name_or_path}: no such database folder or bundled name ({names})")


def load_database(name_or_path: str | os.PathLike[str]) -> Database:
    """Load a bundled database by name, or one from a folder."""
    return Database.load(resolve_database(name_or_path))
