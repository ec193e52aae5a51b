"""Record identity: the name a record goes by in a batch (reports, figures, fits, provenance).

A record's id is its flight and test point as its metadata (the channel map, or the map embedded
in the file) gives them, ``F04/TP01``; a record with neither is named by its path relative to
the folder the batch's files have in common, without the suffix (``run-3`` for one file,
``day2/run-3`` when another file of the batch lies under ``day1/``). In one batch every id is
unique: two records that claim the same flight and test point are refused, since their pages,
figures and the fit's provenance would otherwise silently name one flight twice.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from highalpha.flight.errors import DuplicateRecordError
from highalpha.flight.record import FlightRecord

__all__ = ["batch_ids", "common_folder", "record_id"]


def common_folder(paths: Sequence[str | os.PathLike[str]]) -> Path:
    """The deepest folder holding every path (the folder of a single file)."""
    if not paths:
        return Path(".")
    folders = [str(Path(p).absolute().parent) for p in paths]
    return Path(os.path.commonpath(folders))


def _path_id(path: Path, common: Path) -> str:
    absolute = path.absolute()
    try:
        relative = absolute.relative_to(common)
    except ValueError:  # not under it (a different drive): the path itself
        relative = absolute
    return relative.with_suffix("").as_posix()


def record_id(record: FlightRecord | None, path: str | os.PathLike[str], common: Path) -> str:
    """The id of one record (see the module docstring); ``record`` None: unreadable, by path."""
    if record is not None:
        info = record.info
        parts = [p.strip() for p in (info.flight, info.test_point) if p and p.strip()]
        if parts:
            return "/".join(parts)
    return _path_id(Path(path), common)


def batch_ids(
    records: Sequence[FlightRecord | None], paths: Sequence[str | os.PathLike[str]]
) -> list[str]:
    """The ids of a batch, one per record (None for an unreadable one, named by its path).

    Raises
    ------
    DuplicateRecordError
        Two records of the batch have the same id (the message names both files).
    """
    common = common_folder(paths)
    ids = [record_id(record, path, common) for record, path in zip(records, paths, strict=True)]
    seen: dict[str, str | os.PathLike[str]] = {}
    for name, path in zip(ids, paths, strict=True):
        if name in seen:
            raise DuplicateRecordError(
                f"record id {name!r} is given twice ({seen[name]} and {path}); each record of "
                "a batch needs its own flight/test point"
            )
        seen[name] = path
    return ids
