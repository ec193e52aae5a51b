"""How a test point's frames are stored: float32 Parquet, recompressed records, compact truth."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from highalpha.jsonvalue import JsonValue

__all__ = ["TRUTH_FROM_INPUTS", "compact_truth", "recompress_record", "write_float32_parquet"]

#: stored twice (:func:`compact_truth`).
TRUTH_FROM_INPUTS = ("dh", "da", "dr", "dlef", "dsb", "nozzle_pitch", "nozzle_yaw")
#: zstd level of the Parquet files (19 of 22: 5 % smaller than 9, still fast on 1-MB files).
_ZSTD_LEVEL = 19


def write_float32_parquet(
    frame: pd.DataFrame, path: Path, metadata: Mapping[str, JsonValue]
) -> None:
    """Parquet with float32 values (time kept float64), byte-stream-split and zstd.

    Why float32: the truth and input files are most of a campaign's size, and float32's relative
    precision (6e-8: 1e-7 in a coefficient, 1e-6 lb in a stick force) is far below anything
    compared with them (extraction errors of 1e-4, sensor noise); the byte-stream-split encoding
    lets zstd compress smooth floats about twice as well. No column statistics (min/max per
    column: nothing reads them, and they are 5 % of a file).
    """

    data = {}
    for name in frame.columns:
        column = frame[name]
        if name == "aero_flags":  # bit flags: integers, exactly
            data[name] = column.to_numpy(np.float64).astype(np.int64)
        elif name == "time" or column.dtype.kind != "f":
            data[name] = column.to_numpy()
        else:
            data[name] = column.to_numpy(np.float32)
    table = pa.Table.from_pydict(data)
    meta = {**(table.schema.metadata or {}), b"highalpha": json.dumps(metadata).encode()}
    pq.write_table(
        table.replace_schema_metadata(meta),
        path,
        compression="zstd",
        compression_level=_ZSTD_LEVEL,
        use_dictionary=False,
        use_byte_stream_split=True,
        write_statistics=False,
    )


def recompress_record(path: Path, quantised: Mapping[str, float]) -> None:
    """Rewrite a record's Parquet file losslessly, smaller (same values, same channel map).

    :meth:`FlightRecord.write` writes Parquet with the library defaults (snappy, dictionary
    pages). The records are float64 noise: zstd of the plain values packs the quantised channels
    (a few thousand distinct steps) best, byte-stream-split the unquantised ones (noise in every
    mantissa bit, but smooth sign/exponent bytes), 35 % smaller than the defaults.
    """

    table = pq.read_table(path)
    split = [
        name
        for name, kind in zip(table.column_names, table.schema.types, strict=True)
        if str(kind) in ("double", "float") and not quantised.get(name)
    ]
    temporary = path.with_name(f".{path.name}.tmp")
    pq.write_table(
        table,
        temporary,
        compression="zstd",
        compression_level=_ZSTD_LEVEL,
        use_dictionary=False,
        use_byte_stream_split=split,
        write_statistics=False,
    )
    os.replace(temporary, path)


def compact_truth(
    truth: pd.DataFrame, inputs: pd.DataFrame, dt: float
) -> tuple[pd.DataFrame, dict[str, JsonValue]]:
    """The truth frame as stored: without the channels the inputs file holds at the same
    instants (the surface positions, the same float32 values, at every simulation step) and
    without components identically zero (e.g. the speed brake's when it stays in); the layout
    says which, and :meth:`TestPoint.truth` puts them back exactly."""
    time = truth["time"].to_numpy()
    index = np.rint(time / dt).astype(np.int64)
    steps = (
        np.all(np.abs(index * dt - time) < 1e-9)
        and index.min() >= 0
        and index.max() < len(inputs)
        and np.allclose(inputs["time"].to_numpy()[index], time, atol=1e-9, rtol=0.0)
    )
    from_inputs = [
        name
        for name in TRUTH_FROM_INPUTS
        if steps
        and name in truth.columns
        and name in inputs.columns
        and np.array_equal(
            truth[name].to_numpy(np.float32), inputs[name].to_numpy(np.float32)[index]
        )
    ]
    zero = [
        name
        for name in truth.columns
        if "." in name and truth[name].dtype.kind == "f" and not np.any(truth[name].to_numpy())
    ]
    layout = {
        "columns": list(truth.columns),
        "from_inputs": from_inputs,
        "zero": zero,
        "dt_s": dt,
    }
    return truth.drop(columns=from_inputs + zero), layout
