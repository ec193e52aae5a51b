"""Read and write the columns of flight-test data files: CSV, Parquet, HDF5 and MATLAB .mat.

Readers open files read-only and return float64 columns by name; they never change the file.
Layouts:

- **CSV**: one header row of column names, one row per sample, ``,`` separated, LF or CRLF line
  endings (a lone CR, as classic Mac OS wrote, is refused). Empty cells (and ``nan``, ``NA``,
  ``null``) are drop-outs (NaN). A row with the wrong number of fields, a blank line, a
  non-numeric cell or binary content (a NUL byte) is an error naming the file and the line.
- **Parquet**: one column per channel (pyarrow); only the named columns are read.
- **HDF5**: 1-D datasets named by the column, in the group ``file.group`` (default ``/``); or one
  compound dataset ``file.dataset`` whose fields are the columns (h5py). Datasets stored outside
  the file (external storage, virtual datasets, external links) are refused: a record file must
  not read other files of the machine.
- **MAT** (v4 to v7.2, scipy.io): top-level 1-D variables named by the column, or the fields of the
  struct ``file.variable``; other variables are skipped unread. A v7.3 file is HDF5 and is read
  with h5py (``file.variable`` is then its group).

No column may hold more than :data:`MAX_SAMPLES` values (checked from the file's headers before
anything is decompressed), so a small compressed file cannot claim unbounded memory.

Writers (:func:`write_columns`) produce the same layouts and embed an optional metadata text (the
channel map) where the format has room for it: Parquet key-value metadata, an HDF5 attribute, a
MAT char variable. They refuse to replace an existing file unless ``overwrite=True`` and write
through a temporary file in the same folder, so a failed write leaves no partial file.
"""

from __future__ import annotations

import csv
import io
import os
import struct
import tempfile
import zlib
from collections.abc import Iterable, Mapping
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
import scipy.io
from numpy.typing import ArrayLike

from highalpha.flight.errors import OutputExistsError, RecordFileError

__all__ = [
    "FORMATS",
    "MAX_SAMPLES",
    "METADATA_KEY",
    "file_format",
    "read_columns",
    "read_embedded_metadata",
    "write_columns",
]

#: File formats by suffix.
FORMATS = {
    ".csv": "csv",
    ".txt": "csv",
    ".parquet": "parquet",
    ".pq": "parquet",
    ".h5": "hdf5",
    ".hdf5": "hdf5",
    ".hdf": "hdf5",
    ".mat": "mat",
}
#: Name of the embedded channel-map text (Parquet metadata key, HDF5 attribute, MAT variable).
METADATA_KEY = "highalpha_channel_map"
#: Largest column a reader accepts (10 h at 1 kHz is 3.6e7 samples; 1e8 float64 is 800 MB).
MAX_SAMPLES = 100_000_000
#: CSV cells read as a drop-out (NaN).
_MISSING_CELLS = frozenset({"", "nan", "NaN", "NAN", "-nan", "NA", "N/A", "null", "NULL"})


def file_format(path: str | os.PathLike[str], declared: str | None = None) -> str:
    """The format of a data file: ``declared`` if given, else by suffix."""
    if declared:
        return declared
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise RecordFileError(
            f"{path}: unknown data file type {suffix!r} (use {', '.join(sorted(FORMATS))})"
        )
    return FORMATS[suffix]


# -- reading -------------------------------------------------------------------------------------
def read_columns(
    path: str | os.PathLike[str],
    columns: Iterable[str],
    options: Mapping[str, str] | None = None,
) -> dict[str, np.ndarray]:
    """The named columns of a data file as float64 arrays of one length.

    Parameters
    ----------
    path
        Data file.
    columns
        Column names to read (each must exist).
    options
        ``format``, and ``group`` / ``dataset`` (HDF5) or ``variable`` (MAT).

    Raises
    ------
    RecordFileError
        Unreadable or malformed file, missing column, non-numeric values, unequal lengths.
    """
    path = Path(path)
    options = dict(options or {})
    wanted = list(dict.fromkeys(str(c) for c in columns))
    if not path.is_file():
        raise RecordFileError(f"{path}: no such data file")
    kind = file_format(path, options.get("format"))
    reader = {"csv": _read_csv, "parquet": _read_parquet, "hdf5": _read_hdf5, "mat": _read_mat}
    raw = reader[kind](path, wanted, options)
    out: dict[str, np.ndarray] = {}
    length = None
    for name in wanted:
        values = _numeric(path, name, raw[name])
        if length is None:
            length = values.size
        elif values.size != length:
            raise RecordFileError(
                f"{path}: column {name!r} has {values.size} samples, others have {length}"
            )
        out[name] = values
    if not length:
        raise RecordFileError(f"{path}: no samples")
    return out


def _numeric(path: Path, name: str, values: ArrayLike) -> np.ndarray:
    array = np.asarray(values)
    if array.ndim != 1:
        array = np.squeeze(array)
    if array.ndim != 1:
        raise RecordFileError(f"{path}: column {name!r} is not 1-D (shape {np.shape(values)})")
    if array.dtype.kind in "biuf":
        return np.asarray(array, dtype=np.float64)  # no copy when it is float64 already
    raise RecordFileError(f"{path}: column {name!r} is not numeric (dtype {array.dtype})")


def _missing(path: Path, wanted: list[str], available: Iterable[str]) -> None:
    have = set(available)
    absent = [c for c in wanted if c not in have]
    if absent:
        listing = ", ".join(sorted(have)[:12])
        raise RecordFileError(
            f"{path}: column {absent[0]!r} not found"
            + (f" (and {len(absent) - 1} more)" if len(absent) > 1 else "")
            + f"; the file has {listing}"
            + (" ..." if len(have) > 12 else "")
        )


def _read_csv(path: Path, wanted: list[str], options: Mapping[str, str]) -> dict[str, ArrayLike]:

    try:
        raw = path.read_bytes()
    except OSError as error:
        raise RecordFileError(f"{path}: cannot read ({error.strerror or error})") from None
    nul = raw.find(b"\x00")
    if nul >= 0:
        line = raw.count(b"\n", 0, nul) + 1
        raise RecordFileError(f"{path}: binary content (NUL byte on line {line}); not a CSV file")
    lone_cr = raw.replace(b"\r\n", b"\n").find(b"\r")
    if lone_cr >= 0:
        line = raw.replace(b"\r\n", b"\n").count(b"\n", 0, lone_cr) + 1
        raise RecordFileError(
            f"{path}: malformed CSV (CR-only line ending on line {line}; use LF or CRLF)"
        )
    lines = _Lines(raw)
    if lines.count == 0 or not lines.text(0).strip():
        raise RecordFileError(f"{path}: empty file (no header line)")
    header = [c.strip() for c in _csv_fields(path, lines.text(0), 1)]
    seen: set[str] = set()
    for name in header:
        if name in seen:
            raise RecordFileError(f"{path}: column {name!r} appears more than once in the header")
        seen.add(name)
    _check_field_counts(path, lines, len(header))
    _missing(path, wanted, header)
    positions = [header.index(name) for name in wanted]
    order = [header[i] for i in sorted(positions)]
    common = {
        "usecols": positions,
        "keep_default_na": False,
        "skipinitialspace": True,
    }
    try:
        # Fast path: the C parser reads floats exactly (shortest round-trip form).
        frame = pd.read_csv(
            io.BytesIO(raw), dtype=np.float64, na_values=sorted(_MISSING_CELLS), **common
        )
        frame.columns = order
        return {name: frame[name].to_numpy(dtype=np.float64) for name in wanted}
    except (ValueError, pd.errors.ParserError) as error:
        failure = _first_line(error)
    # Slow path, only to say which cell is wrong.
    try:
        frame = pd.read_csv(io.BytesIO(raw), dtype=str, **common)
    except (pd.errors.ParserError, ValueError) as error:
        raise RecordFileError(f"{path}: malformed CSV ({_first_line(error)})") from None
    frame.columns = order
    for name in wanted:
        cells = frame[name].str.strip()
        empty = cells.isin(_MISSING_CELLS)
        numbers = pd.to_numeric(cells.where(~empty, "nan"), errors="coerce")
        bad = numbers.isna() & ~empty
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise RecordFileError(
                f"{path}: column {name!r}, line {row + 2}: {cells.iloc[row]!r} is not a number"
            )
    raise RecordFileError(f"{path}: malformed CSV ({failure})")


class _Lines:
    """Line boundaries of a CSV file's bytes, found with numpy (no Python loop over lines)."""

    def __init__(self, raw: bytes) -> None:
        self.raw = raw
        data = np.frombuffer(raw, dtype=np.uint8)
        end = data.size
        while end > 0 and data[end - 1] in (10, 13):  # trailing newlines are not lines
            end -= 1
        self.data = data[:end]
        newlines = np.flatnonzero(self.data == 10)
        self.starts = np.concatenate(([0], newlines + 1)) if end else np.zeros(0, np.int64)
        self.ends = np.concatenate((newlines, [end])) if end else np.zeros(0, np.int64)
        self.count = int(self.starts.size)

    def text(self, index: int) -> str:
        """Line ``index`` (0-based) without its line ending."""
        chunk = self.raw[int(self.starts[index]) : int(self.ends[index])]
        return chunk.decode("utf-8", errors="replace").rstrip("\r")

    def separators(self) -> np.ndarray:
        """Commas on each line."""
        commas = np.flatnonzero(self.data == 44)
        return np.searchsorted(commas, self.ends) - np.searchsorted(commas, self.starts)


def _csv_fields(path: Path, line: str, number: int) -> list[str]:
    """The fields of one CSV line (quoted fields may hold commas)."""
    try:
        return next(csv.reader([line]))
    except csv.Error as error:
        raise RecordFileError(f"{path}: malformed CSV (line {number}: {error})") from None


def _check_field_counts(path: Path, lines: _Lines, expected: int) -> None:
    """Every data line has as many fields as the header (pandas pads short rows silently)."""
    suspects = np.flatnonzero(lines.separators() != expected - 1)
    for index in suspects:
        line = lines.text(int(index))
        if not line.strip():
            raise RecordFileError(f"{path}: malformed CSV (line {index + 1} is blank)")
        fields = _csv_fields(path, line, int(index) + 1)  # quoted fields may hold commas
        if len(fields) != expected:
            raise RecordFileError(
                f"{path}: malformed CSV (line {index + 1} has {len(fields)} fields, "
                f"the header has {expected})"
            )


def _read_parquet(
    path: Path, wanted: list[str], options: Mapping[str, str]
) -> dict[str, ArrayLike]:

    try:
        parquet = pq.ParquetFile(path)
        _missing(path, wanted, parquet.schema_arrow.names)
        rows = parquet.metadata.num_rows
        if rows > MAX_SAMPLES:
            raise RecordFileError(f"{path}: {rows} rows, more than {MAX_SAMPLES} samples")
        table = parquet.read(columns=wanted)
    except RecordFileError:
        raise
    except Exception as error:  # pyarrow raises ArrowInvalid, OSError, ...
        raise RecordFileError(
            f"{path}: not a readable Parquet file ({_first_line(error)})"
        ) from None
    return {name: table.column(name).to_numpy(zero_copy_only=False) for name in wanted}


def _read_hdf5(path: Path, wanted: list[str], options: Mapping[str, str]) -> dict[str, ArrayLike]:

    try:
        handle = h5py.File(path, "r")
    except OSError as error:
        raise RecordFileError(f"{path}: not a readable HDF5 file ({_first_line(error)})") from None
    with handle:
        return _columns_from_h5(
            path, handle, wanted, options.get("group", "/"), options.get("dataset")
        )


def _columns_from_h5(
    path: Path,
    handle: h5py.File | h5py.Group,
    wanted: list[str],
    group_name: str,
    dataset_name: str | None,
) -> dict[str, ArrayLike]:

    _local_link(path, handle, group_name)
    if group_name not in handle:
        raise RecordFileError(f"{path}: HDF5 group {group_name!r} not found")
    group = handle[group_name]
    if dataset_name is not None:
        if not isinstance(group, h5py.Group):
            raise RecordFileError(f"{path}: {group_name!r} is not an HDF5 group")
        _local_link(path, group, dataset_name)
        if dataset_name not in group or not isinstance(group[dataset_name], h5py.Dataset):
            raise RecordFileError(f"{path}: HDF5 dataset {dataset_name!r} not found")
        dataset = group[dataset_name]
        _stored_here(path, dataset, dataset_name)
        names = dataset.dtype.names or ()
        _missing(path, wanted, names)
        table = dataset[()]
        return {name: table[name] for name in wanted}
    if not isinstance(group, h5py.Group):
        raise RecordFileError(f"{path}: {group_name!r} is not an HDF5 group")
    available = [
        k
        for k in group
        if not isinstance(group.get(k, getlink=True), h5py.ExternalLink)
        and isinstance(group.get(k), h5py.Dataset)
    ]
    for name in wanted:
        _local_link(path, group, name)
    _missing(path, wanted, available)
    for name in wanted:
        _stored_here(path, group[name], name)
    return {name: group[name][()] for name in wanted}


def _local_link(path: Path, group: h5py.File | h5py.Group, name: str) -> None:
    """Refuse an HDF5 external link (it would open another file)."""
    if name in ("/", "") or not isinstance(group, h5py.Group):
        return
    link = group.get(name, getlink=True)
    if isinstance(link, h5py.ExternalLink):
        raise RecordFileError(
            f"{path}: HDF5 {name!r} is an external link to {link.filename!r}; refused"
        )


def _stored_here(path: Path, dataset: h5py.Dataset, name: str) -> None:
    """Refuse data kept outside the file, and columns larger than :data:`MAX_SAMPLES`."""
    if dataset.external:
        raise RecordFileError(
            f"{path}: HDF5 dataset {name!r} uses external storage "
            f"({dataset.external[0][0]!r}); refused"
        )
    if dataset.is_virtual:
        raise RecordFileError(f"{path}: HDF5 dataset {name!r} is a virtual dataset; refused")
    if dataset.size > MAX_SAMPLES:
        raise RecordFileError(
            f"{path}: HDF5 dataset {name!r} holds {dataset.size} values, more than {MAX_SAMPLES}"
        )


def _read_mat(path: Path, wanted: list[str], options: Mapping[str, str]) -> dict[str, ArrayLike]:

    variable = options.get("variable")
    names = [variable] if variable is not None else wanted
    try:
        # The headers say each variable's size before anything is decompressed.
        for name, shape in _mat5_shapes(path):
            if name in names and int(np.prod(shape, dtype=np.float64)) > MAX_SAMPLES:
                raise RecordFileError(
                    f"{path}: MAT variable {name!r} has shape {shape}, more than "
                    f"{MAX_SAMPLES} values"
                )
        contents = scipy.io.loadmat(
            path, squeeze_me=True, struct_as_record=False, variable_names=names
        )
    except RecordFileError:
        raise
    except NotImplementedError:
        # MATLAB v7.3 files are HDF5 files.

        with h5py.File(path, "r") as handle:
            return _columns_from_h5(path, handle, wanted, variable or "/", None)
    except Exception as error:  # scipy raises ValueError, TypeError, MatReadError...
        raise RecordFileError(f"{path}: not a readable MAT file ({_first_line(error)})") from None
    if variable is not None:
        if variable not in contents:
            raise RecordFileError(f"{path}: MAT variable {variable!r} not found")
        struct = contents[variable]
        names = getattr(struct, "_fieldnames", None)
        if names is None:
            raise RecordFileError(f"{path}: MAT variable {variable!r} is not a struct")
        _missing(path, wanted, names)
        return {name: getattr(struct, name) for name in wanted}
    available = [k for k in contents if not k.startswith("__")]
    if any(name not in contents for name in wanted):
        available = [n for n, _ in _mat5_shapes(path)] or available  # what the file holds
    _missing(path, wanted, available)
    return {name: contents[name] for name in wanted}


def _mat5_shapes(path: Path) -> list[tuple[str, tuple[int, ...]]]:
    """Name and shape of each variable of a MAT v5 file, from the headers alone.

    A compressed variable is inflated only as far as its header (a few hundred bytes), so a
    small file claiming a huge variable costs nothing to inspect. Other versions give ``[]``
    (v4 is never compressed; v7.3 is HDF5 and checked there).
    """
    with open(path, "rb") as stream:
        head = stream.read(128)
        if len(head) < 128 or head[126:128] not in (b"IM", b"MI"):
            return []
        order = "<" if head[126:128] == b"IM" else ">"
        shapes = []
        while True:
            tag = stream.read(8)
            if len(tag) < 8:
                return shapes
            kind, size = struct.unpack(order + "II", tag)
            if kind == 15:  # miCOMPRESSED: the header is at the start of the inflated bytes
                inflater = zlib.decompressobj()
                start = stream.tell()
                try:
                    element = inflater.decompress(stream.read(min(size, 4096)), 4096)
                except zlib.error:
                    return shapes
                stream.seek(start + size)
            else:
                element = tag + stream.read(min(size, 4096))
                stream.seek(stream.tell() - min(size, 4096) + size + (-size % 8))
            parsed = _mat5_matrix_header(element, order)
            if parsed is not None:
                shapes.append(parsed)


def _mat5_matrix_header(element: bytes, order: str) -> tuple[str, tuple[int, ...]] | None:
    """Name and dimensions from the first bytes of a miMATRIX element (None if not one)."""
    try:
        kind, _ = struct.unpack_from(order + "II", element, 0)
        if kind != 14:
            return None
        # array flags: tag (8) + 8 bytes; dimensions: tag + n int32 (padded to 8)
        _, dims_bytes = struct.unpack_from(order + "II", element, 24)
        dims = struct.unpack_from(order + f"{dims_bytes // 4}i", element, 32)
        offset = 32 + dims_bytes + (-dims_bytes % 8)
        first, second = struct.unpack_from(order + "II", element, offset)
        if first >> 16:  # small data element: the name is in the tag's last 4 bytes
            length = first >> 16
            name = element[offset + 4 : offset + 4 + length]
        else:
            name = element[offset + 8 : offset + 8 + second]
    except struct.error:
        return None
    return name.decode("latin-1"), tuple(int(d) for d in dims)


def read_embedded_metadata(
    path: str | os.PathLike[str], options: Mapping[str, str] | None = None
) -> str | None:
    """The channel-map text embedded by :func:`write_columns`, or None (CSV never has one)."""
    path = Path(path)
    kind = file_format(path, (options or {}).get("format"))
    try:
        if kind == "parquet":
            metadata = pq.read_schema(path).metadata or {}
            value = metadata.get(METADATA_KEY.encode())
            return value.decode("utf-8") if value is not None else None
        if kind == "hdf5":
            with h5py.File(path, "r") as handle:
                value = handle.attrs.get(METADATA_KEY)
                return value.decode("utf-8") if isinstance(value, bytes) else value
        if kind == "mat":
            contents = scipy.io.loadmat(path, squeeze_me=True, variable_names=[METADATA_KEY])
            value = contents.get(METADATA_KEY)
            return None if value is None else str(value)
    except Exception:  # an unreadable file is reported by read_columns with its reason
        return None
    return None


def _first_line(error: BaseException) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


# -- writing -------------------------------------------------------------------------------------
def write_columns(
    path: str | os.PathLike[str],
    columns: Mapping[str, np.ndarray],
    metadata: str | None = None,
    overwrite: bool = False,
    options: Mapping[str, str] | None = None,
) -> Path:
    """Write float columns to ``path`` in the format of its suffix (see the module docstring).

    Raises
    ------
    OutputExistsError
        ``path`` exists and ``overwrite`` is False.
    """
    path = Path(path)
    options = dict(options or {})
    kind = file_format(path, options.get("format"))
    if path.exists() and not overwrite:
        raise OutputExistsError(f"{path}: exists; not overwriting (pass overwrite=True)")
    arrays = {str(k): np.ascontiguousarray(v, dtype=np.float64) for k, v in columns.items()}
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(handle)
    try:
        writer = {
            "csv": _write_csv,
            "parquet": _write_parquet,
            "hdf5": _write_hdf5,
            "mat": _write_mat,
        }[kind]
        writer(Path(temporary), arrays, metadata, options)
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
    return path


def _write_csv(
    path: Path, arrays: dict[str, np.ndarray], metadata: str | None, options: Mapping[str, str]
):
    # Arrow writes the shortest round-tripping form of each float, and fast; NaN as "nan".
    pa_csv.write_csv(pa.table(arrays), path)


def _write_parquet(
    path: Path, arrays: dict[str, np.ndarray], metadata: str | None, options: Mapping[str, str]
):

    table = pa.table(arrays)
    if metadata is not None:
        table = table.replace_schema_metadata({METADATA_KEY: metadata})
    pq.write_table(table, path)


def _write_hdf5(
    path: Path, arrays: dict[str, np.ndarray], metadata: str | None, options: Mapping[str, str]
):

    group_name = options.get("group", "/")
    with h5py.File(path, "w") as handle:
        group = handle.require_group(group_name) if group_name != "/" else handle
        for name, values in arrays.items():
            group.create_dataset(name, data=values)
        if metadata is not None:
            handle.attrs[METADATA_KEY] = metadata


def _write_mat(
    path: Path, arrays: dict[str, np.ndarray], metadata: str | None, options: Mapping[str, str]
):

    too_long = [n for n in arrays if len(n) > 31 or not n.isidentifier()]
    if too_long:
        raise RecordFileError(f"{too_long[0]!r} is not a valid MATLAB variable name")
    variable = options.get("variable")
    contents: dict[str, object] = (  # scipy.io.savemat takes any values
        {variable: {k: v for k, v in arrays.items()}} if variable else dict(arrays)
    )
    if metadata is not None:
        contents[METADATA_KEY] = metadata
    with open(path, "wb") as stream:
        scipy.io.savemat(stream, contents, do_compression=True, oned_as="column")
