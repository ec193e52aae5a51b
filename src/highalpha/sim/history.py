"""Simulation output: a time history of named channels with units (a TimeHistory).

Channels (units in :attr:`History.units`; the full list is
:meth:`highalpha.sim.vehicle.Vehicle.channel_names`):

- ``time`` (s); air data ``altitude`` (ft), ``V`` (ft/s), ``vtas_kt``, ``vcas_kt``, ``veas_kt``,
  ``mach``, ``qbar``, ``ps`` (lbf/ft^2), ``rho``; flow angles ``alpha``, ``beta`` (deg) and their
  rates; attitude ``phi``, ``theta``, ``psi``, flight path ``gamma`` (deg), ``hdot`` (ft/s);
- body velocities ``u, v, w`` and ``udot...``; rates ``p, q, r`` (rad/s) and ``pdot...``;
- specific force at the c.g. ``ax, ay, az`` (ft/s^2) and ``nx, ny, nz`` (g, nz = -az/g0: +1 in
  level flight), and the same at the sensor position (``*_sensor``);
- surface positions ``dh, da, dd, dr, dlef, dsb, nozzle_pitch, nozzle_yaw`` (deg) and their
  commands ``*_cmd``; pilot inputs ``pitch_force, roll_force, pedal_force`` (lbf), ``throttle``,
  ``speed_brake``, ``nozzle_pitch_command``, ``nozzle_yaw_command`` (deg);
  ``power``, ``power_command`` (%), ``thrust`` (lbf);
- forces and moments ``X_aero ... N_aero``, ``X_thrust ... N_thrust`` (lbf, ft lbf, body axes,
  about the c.g.); coefficients ``CX ... Cn`` (body), ``CL``, ``CD`` (stability axes) and every
  aerodynamic component ``<coefficient>.<component>`` (e.g. ``Cm.basic``); ``aero_flags``;
- ``xcg``, ``weight``; FCS diagnostics ``fcs.*``; and ``state.<name>``, the 14 integrated
  states, for an exact restart.

Every row is one instant: the state, the surfaces and every derived channel at that time (the
pilot inputs and commands are the ones held over the following step). Files are those of
:class:`~highalpha.timehistory.TimeHistory` (the document adds ``state_names``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from highalpha.sim import layout as sim_layout
from highalpha.state import AeroState
from highalpha.timehistory import (
    TIME,
    JsonValue,
    TimeHistory,
    TimeHistoryError,
    numeric_values,
)

__all__ = ["History", "HistoryError", "history_from_arrays", "read_history"]

_COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")


class HistoryError(TimeHistoryError):
    """A time history is missing channels or cannot be read/written."""


@dataclass(eq=False, kw_only=True, repr=False)
class History(TimeHistory):
    """A simulated (or read-back) time history.

    Attributes
    ----------
    channels
        One array per channel, ``time`` first; every sample is one recorded instant.
    units
        Channel -> unit.
    metadata
        JSON-able description of the run (vehicle, trim, options, status).
    state_names
        Names of the 14 integrated states (``state.<name>`` channels).
    """

    state_names: tuple[str, ...] = ()

    Error = HistoryError

    @classmethod
    def from_frame(
        cls,
        frame: pd.DataFrame,
        units: Mapping[str, str],
        metadata: Mapping[str, object],
        state_names: Sequence[str],
    ) -> History:
        """A history from a DataFrame (one column per channel, ``time`` among them)."""
        channels = {str(name): frame[name].to_numpy(copy=True) for name in frame.columns}
        return cls(
            channels=channels,
            units=dict(units),
            metadata=dict(metadata),
            state_names=tuple(state_names),
        )

    # ------------------------------------------------------------------ access
    @cached_property
    def frame(self) -> pd.DataFrame:
        """The channels as a DataFrame, built once (a copy: change the history, not the frame)."""
        return self.to_pandas()

    @property
    def components(self) -> list[str]:
        """Names of the aerodynamic-component channels present."""
        return [c for c in self.channels if "." in c and c.split(".", 1)[0] in _COEFFICIENTS]

    @property
    def completed(self) -> bool:
        """False if the run stopped early (a non-finite state; see ``metadata['status']``)."""
        return bool(self.metadata.get("completed", True))

    def states(self) -> NDArray[np.float64]:
        """The integrated states, ``(n_rows, 14)``."""
        columns = [f"state.{n}" for n in self.state_names]
        missing = [c for c in columns if c not in self.channels]
        if missing or not columns:
            raise HistoryError(f"history has no state columns ({missing[:1] or 'state.*'})")
        return np.column_stack([self.channels[c] for c in columns])

    def with_channels(self, channels: Mapping[str, ArrayLike], units: Mapping[str, str]) -> History:
        """The history with channels added (or replaced), each with its unit."""
        return replace(
            self,
            channels={**self.channels, **{k: np.asarray(v) for k, v in channels.items()}},
            units={**self.units, **units},
        )

    def to_aero_state(self, valid: bool | NDArray[np.bool_] = True) -> AeroState:
        """The shared per-slice aerodynamic state (deg, rad/s, ft/s, lbf/ft^2, lbf, cbar)."""
        f = self.channels
        needed = ("alpha", "beta", "V", "p", "q", "r", "dh", "da", "dr", "dlef", "dsb", "time")
        missing = [c for c in needed if c not in f]
        if missing:
            raise HistoryError(f"history lacks {missing} for an AeroState")

        def col(name: str, default: float) -> float | NDArray[np.float64]:
            return f[name] if name in f else default

        extra = {c: f[c] for c in ("altitude", "nz", "ny", "nx") if c in f}
        return AeroState(
            alpha=f["alpha"],
            beta=f["beta"],
            V=f["V"],
            p=f["p"],
            q=f["q"],
            r=f["r"],
            dh=f["dh"],
            da=f["da"],
            dr=f["dr"],
            dlef=f["dlef"],
            dsb=f["dsb"],
            nozzle_pitch=col("nozzle_pitch", 0.0),
            nozzle_yaw=col("nozzle_yaw", 0.0),
            thrust=col("thrust", 0.0),
            xcg=col("xcg", 0.35),
            qbar=col("qbar", np.nan),
            mach=col("mach", np.nan),
            time=f["time"],
            valid=valid,
            extra=extra,
        )

    # ------------------------------------------------------------------ files
    @classmethod
    def read(cls, path: str | os.PathLike[str], time_column: str = TIME) -> History:
        """Read a history file (see :meth:`TimeHistory.read`); every cell must be a number.

        Raises
        ------
        HistoryError
            The file cannot be read, or a cell is not a number: one line naming the file, the
            column and the line (of a CSV file; the 0-based row of a Parquet file).
        """
        history = super().read(path, time_column)
        for name, values in history.channels.items():
            if values.dtype.kind not in "biuf":
                history.channels[name] = numeric_values(values, name, path, HistoryError)
        return history

    def _document(self) -> dict[str, JsonValue]:
        return super()._document() | {"state_names": list(self.state_names)}

    @classmethod
    def _from_file(
        cls, channels: dict[str, NDArray[np.generic]], document: Mapping[str, JsonValue]
    ) -> History:
        state_names = tuple(str(n) for n in (document.get("state_names") or ()))
        if not state_names:
            state_names = tuple(c[len("state.") :] for c in channels if c.startswith("state."))
        history = super()._from_file(channels, document)
        units = history.units or {
            name: unit for name, unit in sim_layout.CHANNELS if name in channels
        }
        return replace(history, units=units, state_names=state_names)


def read_history(path: str | os.PathLike[str]) -> History:
    """Read a history written by :meth:`History.write` (or any CSV/Parquet with a time column)."""
    return History.read(Path(path))


def history_from_arrays(
    records: NDArray[np.float64],
    components: NDArray[np.float64] | None,
    channel_names: Sequence[str],
    units: Mapping[str, str],
    component_keys: Sequence[str],
    state_names: Sequence[str],
    metadata: Mapping[str, object],
) -> History:
    """Build a :class:`History` from the compiled step's record arrays of one vehicle."""
    names = list(channel_names[: records.shape[1]])
    # One copy, channel-major: every channel is a contiguous row of it.
    columns = np.ascontiguousarray(records.T)
    channels = dict(zip(names, columns, strict=True))
    if components is not None and components.shape[0] == records.shape[0] and components.size:
        channels |= dict(zip(component_keys, np.ascontiguousarray(components.T), strict=True))
    return History(
        channels=channels,
        units={c: units.get(c, "") for c in channels},
        metadata=dict(metadata),
        state_names=tuple(state_names),
    )
