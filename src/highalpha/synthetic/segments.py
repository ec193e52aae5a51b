"""Exact segmented runs of the compiled simulation, for a pilot who acts between segments.

The compiled simulation (:func:`highalpha.sim.runner.run_kernel`) is run in short segments of
one pilot period; between segments the pilot looks at the aircraft and sets the next inputs.
:class:`SegmentRunner` continues each segment *exactly* from where the previous one stopped
(bit-identical to one long run with the same inputs; a test holds this): the kernel's
``final_fcs_state`` is the FCS state entering its step at the segment's last instant, which the
next segment takes again as its first.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager

import numba
import numpy as np
import pandas as pd
from numpy.typing import NDArray

from highalpha.sim import layout as sim_layout
from highalpha.sim.history import History
from highalpha.sim.inputs import InputTable
from highalpha.sim.runner import InitialCondition, run_kernel
from highalpha.sim.vehicle import Vehicle
from highalpha.synthetic.errors import PilotError
from highalpha.synthetic.targets import PILOT_CHANNELS

__all__ = ["SegmentRunner", "single_thread"]


@contextmanager
def single_thread() -> Iterator[None]:
    """Run numba's parallel kernels on the calling thread only (restored on exit).

    A piloted run makes thousands of one-vehicle kernel calls of a few steps; with the parallel
    thread pool each call waits for worker threads, which costs far more than the few steps
    themselves (figures: ``docs/validation/synthetic.md``).
    """

    previous = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(previous)


class SegmentRunner:
    """Run the compiled simulation in segments, continued exactly, keeping every record row.

    Parameters
    ----------
    vehicle
        The vehicle (FCS on).
    start
        Initial condition with an FCS state for sample time ``dt``.
    dt
        Simulation step, s.
    channels
        Input channels of every segment's table (absolute values, replacing the base inputs).
    keep_components
        Keep the aerodynamic components of every row.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        start: InitialCondition,
        dt: float,
        channels: Sequence[str] = PILOT_CHANNELS,
        keep_components: bool = True,
    ) -> None:
        if start.fcs_state is None:
            raise PilotError("a piloted run needs a start with an FCS state (a trim)")
        self.vehicle = vehicle
        self.dt = float(dt)
        self.channels = tuple(channels)
        self.keep_components = keep_components
        self.base = start
        self.state = start.state.copy()
        self.fcs_state = np.asarray(start.fcs_state, dtype=float).copy()
        self.step = 0
        self.failed_at: float | None = None
        self._records: list[NDArray[np.float64]] = []
        self._components: list[NDArray[np.float64]] = []
        first = run_kernel(
            [vehicle], [self._start()], [InputTable.empty(np.zeros(1))], dt=self.dt, n_steps=0,
            keep_components=False,
        )  # fmt: skip
        #: The record row at the current instant (states and derived channels; the pilot inputs
        #: and commands in it are not yet those of the next segment).
        self.current = first.records[0, 0].copy()

    def _start(self) -> InitialCondition:
        return InitialCondition(
            self.state, self.base.pilot, self.base.surfaces, self.fcs_state, self.dt
        )

    @property
    def time(self) -> float:
        """Simulation time reached, s."""
        return self.step * self.dt

    def advance(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Fly ``m = len(values)`` steps; row ``j`` of ``values`` is held over step ``j``.

        Returns the ``m`` record rows of the segment (times ``step..step+m-1``).
        """
        values = np.ascontiguousarray(values, dtype=float)
        m = values.shape[0]
        if m < 1 or values.shape[1] != len(self.channels):
            raise PilotError(f"segment needs (m >= 1, {len(self.channels)}) input values")
        start = self._start()
        # Row m only feeds the FCS step at the segment's end; the next segment repeats that step
        # with its own inputs (the final FCS state is the one entering it).
        rows = np.vstack([values, values[-1:]])
        table = InputTable.of(
            (self.step + np.arange(m + 1)) * self.dt,
            dict(zip(self.channels, rows.T, strict=True)),
            sim_layout.INPUT_MODE_SET,
        )
        run = run_kernel(
            [self.vehicle], [start], [table], dt=self.dt, n_steps=m,
            keep_components=self.keep_components,
        )  # fmt: skip
        rows = run.records[0, :m].copy()
        rows[:, sim_layout.R_TIME] = (self.step + np.arange(m)) * self.dt
        self._records.append(rows)
        if self.keep_components:
            self._components.append(run.components[0, :m].copy())
        if run.status[0] >= 0 and self.failed_at is None:
            self.failed_at = (self.step + int(run.status[0])) * self.dt
        self.state = run.final_state[0].copy()
        self.fcs_state = run.final_fcs_state[0].copy()
        self.step += m
        self.current = run.records[0, m].copy()
        self.current[sim_layout.R_TIME] = self.step * self.dt
        return rows

    def history(self, metadata: Mapping[str, object] | None = None) -> History:
        """Every row flown so far plus the current instant, as a :class:`History`."""
        last = self.current[None, :].copy()
        records = np.vstack([*self._records, last]) if self._records else last
        names = self.vehicle.channel_names()
        frame = pd.DataFrame(records, columns=names[: records.shape[1]])
        if self.keep_components and self._components:
            components = np.vstack([*self._components, self._components[-1][-1:] * np.nan])
            # The current instant's components: evaluate them with a zero-step run.
            end = run_kernel(
                [self.vehicle], [self._start()], [InputTable.empty(np.zeros(1))], dt=self.dt,
                n_steps=0, keep_components=True,
            )  # fmt: skip
            components[-1] = end.components[0, 0]
            frame = pd.concat(
                [frame, pd.DataFrame(components, columns=list(self.vehicle.component_keys))],
                axis=1,
            )
        units = self.vehicle.channel_units()
        return History.from_frame(
            frame,
            {c: units.get(c, "") for c in frame.columns},
            dict(metadata or {}),
            self.vehicle.state_names(),
        )
