"""A synthetic test point on disk: the flight record, the truth apart, the inputs, what was flown.

A *test point* is one manoeuvre flown by the test pilot with a *truth* aerodynamic database (one
that differs from the model under test), recorded by a sensor suite. Its folder holds::

    record.parquet          the FlightRecord (what the instrumentation recorded), and
    record.parquet.yaml     its channel map (units, sensor positions, noise figures)
    truth.parquet           the truth at the record's sample times: states, surfaces, thrust,
                            the six coefficients and every aerodynamic component (never read by
                            the extraction; for checking it). Read it with
                            :meth:`TestPoint.truth`: the file leaves out the surface positions
                            (the inputs file has them at the same instants) and the components
                            identically zero, and its metadata (``highalpha.layout``) says which
    inputs.parquet          the pilot's inputs (stick, pedal forces, throttle, nozzle commands) and
                            the surface positions at every simulation step (float32), for
                            replays through the FCS (``RecordedInput.from_frame(frame,
                            kind="pilot")``) or bypassing it (``kind="surfaces"``)
    test_point.json         what was flown: manoeuvre and targets, pilot gains, FCS, start (trim
                            and the initial 14-state vector), truth database name/version/digest,
                            sensor suite, simulation step, achieved ranges, the manoeuvre's checks

A *campaign* is several flights of several test points (:class:`CampaignPlan`), written as
``<campaign>/<flight>/<test point>/`` folders with a ``campaign.json`` index and the truth
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from highalpha.flight.record import FlightRecord, read_record
from highalpha.jsonvalue import JsonValue
from highalpha.sim import RecordedInput
from highalpha.synthetic.errors import GenerationError
from highalpha.synthetic.manoeuvre_definition import Manoeuvre
from highalpha.synthetic.manoeuvres import manoeuvre

__all__ = [
    "DESCRIPTION_FILE",
    "INPUTS_FILE",
    "RECORD_FILE",
    "TEST_POINT_FORMAT",
    "TRUTH_FILE",
    "TestPoint",
    "load_test_point",
]

TEST_POINT_FORMAT = "highalpha-synthetic-test-point/1"
RECORD_FILE = "record.parquet"
TRUTH_FILE = "truth.parquet"
INPUTS_FILE = "inputs.parquet"
DESCRIPTION_FILE = "test_point.json"


@dataclass(frozen=True)
class TestPoint:
    """A generated test point on disk (see the module docstring for its files)."""

    __test__ = False  # not a pytest class

    folder: Path
    description: dict[str, JsonValue]

    @property
    def label(self) -> str:
        """``<flight>/<test point>``."""
        return f"{self.description['flight']}/{self.description['test_point']}"

    @property
    def record_path(self) -> Path:
        """The flight record's data file."""
        return self.folder / RECORD_FILE

    def record(self) -> FlightRecord:
        """Read the flight record (data file plus channel map)."""
        return read_record(self.record_path)

    def truth(self) -> pd.DataFrame:
        """The truth at the record's sample times (every channel of :func:`truth_frame`).

        The file leaves out what the inputs file holds and the components identically zero
        (its ``highalpha.layout`` metadata says which); they are put back here.
        """

        table = pq.read_table(self.folder / TRUTH_FILE)
        frame = table.to_pandas()
        metadata = json.loads((table.schema.metadata or {}).get(b"highalpha", b"{}"))
        layout = metadata.get("layout")
        if not layout:  # written whole
            return frame
        if layout["from_inputs"]:
            inputs = self.inputs()
            index = np.rint(frame["time"].to_numpy() / layout["dt_s"]).astype(np.int64)
            for name in layout["from_inputs"]:
                frame[name] = inputs[name].to_numpy()[index]
        for name in layout["zero"]:
            frame[name] = np.zeros(len(frame), dtype=np.float32)
        return frame[layout["columns"]]

    def inputs(self) -> pd.DataFrame:
        """Pilot inputs and surface positions at every simulation step."""
        return pd.read_parquet(self.folder / INPUTS_FILE)

    def recorded_input(self, kind: str = "pilot") -> RecordedInput:
        """The inputs as a :class:`~highalpha.sim.RecordedInput` (``"pilot"`` or ``"surfaces"``)."""

        return RecordedInput.from_frame(self.inputs(), kind=kind, source=str(self.folder))

    def manoeuvre(self) -> Manoeuvre:
        """The library manoeuvre that was flown."""
        return manoeuvre(self.description["manoeuvre"]["name"])

    def initial_state(self) -> np.ndarray:
        """The 14 simulation states at the start (for a surface replay's start)."""
        return np.asarray(self.description["start"]["state"], dtype=float)

    def __repr__(self) -> str:
        return f"TestPoint({self.label}, {self.description['manoeuvre']['name']})"


def load_test_point(folder: str | os.PathLike[str]) -> TestPoint:
    """A test point written by :func:`generate`."""
    folder = Path(folder)
    path = folder / DESCRIPTION_FILE
    if not path.is_file():
        raise GenerationError(f"{folder}: not a synthetic test point (no {DESCRIPTION_FILE})")
    description = json.loads(path.read_text(encoding="utf-8"))
    if description.get("format") != TEST_POINT_FORMAT:
        raise GenerationError(f"{path}: not a {TEST_POINT_FORMAT} description")
    return TestPoint(folder, description)
