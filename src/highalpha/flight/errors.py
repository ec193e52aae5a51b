"""Errors of flight-test records: each one a ``ValueError`` with a one-line message that names the
file, the column or quantity and the problem."""

from __future__ import annotations

from highalpha import units
from highalpha.timehistory import TimeHistoryError

__all__ = [
    "ChannelMapError",
    "DuplicateRecordError",
    "FlightRecordError",
    "MissingChannelError",
    "OutputExistsError",
    "RecordFileError",
    "TimeAxisError",
    "UnitError",
]


class FlightRecordError(TimeHistoryError):
    """Base class: a flight-test record or its description cannot be used."""


class ChannelMapError(FlightRecordError):
    """The channel-map YAML file is malformed or names an unknown quantity."""


class UnitError(ChannelMapError, units.UnitError):
    """A unit is unknown or has the wrong kind for its quantity (a length for an angle)."""


class RecordFileError(FlightRecordError):
    """A data file is unreadable, malformed, lacks a mapped column or holds non-numeric values."""


class MissingChannelError(FlightRecordError):
    """Required quantities are neither recorded nor derivable from what is recorded."""


class TimeAxisError(FlightRecordError):
    """The time channel is not strictly increasing (duplicate or reversed samples) or not finite."""


class OutputExistsError(FlightRecordError):
    """Refusing to overwrite an existing output file (pass ``overwrite=True`` to replace it)."""


class DuplicateRecordError(FlightRecordError):
    """Two records of one batch have the same id (flight and test point, or path)."""
