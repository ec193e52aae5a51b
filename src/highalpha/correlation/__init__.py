"""Correlation of the model with flight (Overdrive): the model at every slice, attribution, reports.

No integration: each slice is evaluated at its recorded (extracted) state, so every difference
between the flight-extracted coefficients and the model is a local model error.

- :mod:`~highalpha.correlation.comparison`: :func:`overdrive` (the model at every slice of many
  records, every component kept, residuals, attribution); :func:`overdrive_edited` (the same
  after a table edit, recomputing only what the edit changes).
- :mod:`~highalpha.correlation.attribution`: which component and which alpha/beta region explain
  a residual.
- :mod:`~highalpha.correlation.stream`: long records in fixed-size chunks.
- :mod:`~highalpha.correlation.reports`: four-panel overplots, interactive pages, the campaign
  summary.
"""

from highalpha.correlation.attribution import Attribution, ComponentFit, Finding
from highalpha.correlation.comparison import (
    OverdriveResult,
    RecordResult,
    overdrive,
    overdrive_edited,
)
from highalpha.correlation.stream import StreamedOverdrive, overdrive_streaming

__all__ = [
    "Attribution",
    "ComponentFit",
    "Finding",
    "OverdriveResult",
    "RecordResult",
    "StreamedOverdrive",
    "overdrive",
    "overdrive_edited",
    "overdrive_streaming",
]
