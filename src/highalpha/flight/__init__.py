"""Flight-test records: quantity vocabulary, channel maps and units, readers/writers, checks.

- :mod:`~highalpha.flight.channels`: :data:`QUANTITIES` (names, project units, requirement,
  physical ranges), unit conversion (:mod:`highalpha.units`), the channel-map YAML format.
- :mod:`~highalpha.flight.readers`: CSV, Parquet, HDF5 and MAT columns in and out.
- :mod:`~highalpha.flight.checks`: time axis, gaps, drop-outs, range flags.
- :mod:`~highalpha.flight.derivations`: air data derived from what a record holds (US 1976).
- :mod:`~highalpha.flight.assembly`: a record's quantities converted, checked and completed.
- :mod:`~highalpha.flight.record`: :class:`FlightRecord` (a
  :class:`~highalpha.timehistory.TimeHistory`), :func:`read_record`.
- :mod:`~highalpha.flight.identity`: a record's id in a batch (flight/test point, else path).
- :mod:`~highalpha.flight.airdata`: vanes and airspeed probe to the c.g. (exact inversion).
"""

from highalpha.flight.channels import (
    CHANNEL_MAP_FORMAT,
    DERIVABLE,
    OPTIONAL,
    QUANTITIES,
    REQUIRED,
    SENSORS,
    ChannelMap,
    ChannelSpec,
    ConstantSpec,
    Quantity,
    SensorLayout,
    convert,
    load_channel_map,
    parse_channel_map,
    parse_sensors,
    quantity_table,
)
from highalpha.flight.checks import CheckReport, DropOut, Gap, RangeFlag
from highalpha.flight.derivations import DERIVATIONS, Derivation
from highalpha.flight.errors import (
    ChannelMapError,
    DuplicateRecordError,
    FlightRecordError,
    MissingChannelError,
    OutputExistsError,
    RecordFileError,
    TimeAxisError,
    UnitError,
)
from highalpha.flight.identity import batch_ids, common_folder, record_id
from highalpha.flight.record import (
    FlightRecord,
    RecordInfo,
    read_record,
    sidecar_path,
)

__all__ = [
    "CHANNEL_MAP_FORMAT",
    "DERIVABLE",
    "DERIVATIONS",
    "OPTIONAL",
    "QUANTITIES",
    "REQUIRED",
    "SENSORS",
    "ChannelMap",
    "ChannelMapError",
    "ChannelSpec",
    "CheckReport",
    "ConstantSpec",
    "Derivation",
    "DropOut",
    "DuplicateRecordError",
    "FlightRecord",
    "FlightRecordError",
    "Gap",
    "MissingChannelError",
    "OutputExistsError",
    "Quantity",
    "RangeFlag",
    "RecordFileError",
    "RecordInfo",
    "SensorLayout",
    "TimeAxisError",
    "UnitError",
    "batch_ids",
    "common_folder",
    "convert",
    "load_channel_map",
    "parse_channel_map",
    "parse_sensors",
    "quantity_table",
    "read_record",
    "record_id",
    "sidecar_path",
]
