"""Simulation output: a time history of named channels with units, as a pandas DataFrame.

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
pilot inputs and commands are the ones held over the following step).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from highalpha.sim import layout as sim_layout
from highalpha.sim.inputs import InputError, read_input_file
from highalpha.state import AeroState

__all__ = ["History", "HistoryError", "read_history"]

_UNITS_KEY = "highalpha.units"
_METADATA_KEY = "highalpha.metadata"


class HistoryError(ValueError):
    """A time history is missing channels or cannot be read/written."""


@dataclass
class History:
    """A simulated (or read-back) time history.

    Attributes
    ----------
    frame
        One row per recorded instant, one column per channel, ``time`` first.
    units
        Channel -> unit.
    metadata
        JSON-able description of the run (vehicle, trim, options, status).
    state_names
        Names of the 14 integrated states (``state.<name>`` columns).
    """

    frame: pd.DataFrame
    units: dict[str, str] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)
    state_names: tuple[str, ...] = ()

    # ------------------------------------------------------------------ access
    def __getitem__(self, channel: str) -> pd.Series:
        if channel not in self.frame.columns:
            raise HistoryError(f"no channel {channel!r} in the history")
        return self.frame[channel]

    def __len__(self) -> int:
        return len(self.frame)

    @property
    def time(self) -> NDArray[np.float64]:
        """Times, s."""
        return self.frame["time"].to_numpy()

    @property
    def channels(self) -> list[str]:
        """Channel names in column order."""
        return list(self.frame.columns)

    @property
    def components(self) -> list[str]:
        """Names of the aerodynamic-component channels present."""
        return [c for c in self.frame.columns if "." in c and c.split(".", 1)[0] in _COEFFICIENTS]

    @property
    def completed(self) -> bool:
        """False if the run stopped early (a non-finite state; see ``metadata['status']``)."""
        return bool(self.metadata.get("completed", True))

    def states(self) -> NDArray[np.float64]:
        """The integrated states, ``(n_rows, 14)``."""
        columns = [f"state.{n}" for n in self.state_names]
        missing = [c for c in columns if c not in self.frame.columns]
        if missing or not columns:
            raise HistoryError(f"history has no state columns ({missing[:1] or 'state.*'})")
        return self.frame[columns].to_numpy()

    def to_aero_state(self, valid: Any = True) -> AeroState:
        """The shared per-slice aerodynamic state (deg, rad/s, ft/s, lbf/ft^2, lbf, cbar)."""
        f = self.frame
        needed = ("alpha", "beta", "V", "p", "q", "r", "dh", "da", "dr", "dlef", "dsb", "time")
        missing = [c for c in needed if c not in f.columns]
        if missing:
            raise HistoryError(f"history lacks {missing} for an AeroState")

        def col(name: str, default: float) -> Any:
            return f[name].to_numpy() if name in f.columns else default

        extra = {c: f[c].to_numpy() for c in ("altitude", "nz", "ny", "nx") if c in f.columns}
        return AeroState(
            alpha=f["alpha"].to_numpy(),
            beta=f["beta"].to_numpy(),
            V=f["V"].to_numpy(),
            p=f["p"].to_numpy(),
            q=f["q"].to_numpy(),
            r=f["r"].to_numpy(),
            dh=f["dh"].to_numpy(),
            da=f["da"].to_numpy(),
            dr=f["dr"].to_numpy(),
            dlef=f["dlef"].to_numpy(),
            dsb=f["dsb"].to_numpy(),
            nozzle_pitch=col("nozzle_pitch", 0.0),
            nozzle_yaw=col("nozzle_yaw", 0.0),
            thrust=col("thrust", 0.0),
            xcg=col("xcg", 0.35),
            qbar=col("qbar", np.nan),
            mach=col("mach", np.nan),
            time=f["time"].to_numpy(),
            valid=valid,
            extra=extra,
        )

    # ------------------------------------------------------------------ files
    def write(self, path: str | os.PathLike[str]) -> Path:
        """Write CSV (``.csv``) or Parquet (``.parquet``); Parquet keeps units and metadata.

        CSV values are written with 17 significant digits, so reading back with
        :func:`read_history` gives the same floats (a replay of a written history is exact).
        """
        path = Path(path)
        suffix = path.suffix.lower()
        path.parent.mkdir(parents=True, exist_ok=True)
        if suffix == ".csv":
            self.frame.to_csv(path, index=False, float_format="%.17g")
            sidecar = path.with_suffix(".units.json")
            sidecar.write_text(
                json.dumps(
                    {
                        "units": self.units,
                        "metadata": self.metadata,
                        "state_names": list(self.state_names),
                    },
                    indent=1,
                    default=str,
                ),
                encoding="utf-8",
            )
        elif suffix in (".parquet", ".pq"):
            frame = self.frame.copy()
            frame.attrs = {
                _UNITS_KEY: self.units,
                _METADATA_KEY: json.loads(json.dumps(self.metadata, default=str)),
                "highalpha.state_names": list(self.state_names),
            }
            frame.to_parquet(path, index=False)
        else:
            raise HistoryError(f"{path}: write .csv or .parquet, not {suffix!r}")
        return path


_COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")


def read_history(path: str | os.PathLike[str]) -> History:
    """Read a history written by :meth:`History.write` (or any CSV/Parquet with a time column)."""

    try:
        frame = read_input_file(path)
    except InputError as error:
        raise HistoryError(str(error)) from None
    if "time" not in frame.columns:
        raise HistoryError(f"{path}: no 'time' column")
    units: dict[str, str] = {}
    metadata: dict[str, Any] = {}
    state_names: tuple[str, ...] = ()
    path = Path(path)
    if path.suffix.lower() == ".csv":
        sidecar = path.with_suffix(".units.json")
        if sidecar.is_file():
            info = json.loads(sidecar.read_text(encoding="utf-8"))
            units = dict(info.get("units", {}))
            metadata = dict(info.get("metadata", {}))
            state_names = tuple(info.get("state_names", ()))
    else:
        units = dict(frame.attrs.get(_UNITS_KEY, {}))
        metadata = dict(frame.attrs.get(_METADATA_KEY, {}))
        state_names = tuple(frame.attrs.get("highalpha.state_names", ()))
        frame.attrs = {}
    if not state_names:
        state_names = tuple(c[len("state.") :] for c in frame.columns if c.startswith("state."))
    if not units:
        units = {name: unit for name, unit in sim_layout.CHANNELS if name in frame.columns}
    return History(frame, units, metadata, state_names)


def history_from_arrays(
    records: NDArray[np.float64],
    components: NDArray[np.float64] | None,
    channel_names: Sequence[str],
    units: Mapping[str, str],
    component_keys: Sequence[str],
    state_names: Sequence[str],
    metadata: Mapping[str, Any],
) -> History:
    """Build a :class:`History` from the compiled step's record arrays of one vehicle."""
    fixed = list(channel_names[: records.shape[1]])
    frame = pd.DataFrame(records, columns=fixed)
    if components is not None and components.shape[0] == records.shape[0] and components.size:
        frame = pd.concat([frame, pd.DataFrame(components, columns=list(component_keys))], axis=1)
    kept_units = {c: units.get(c, "") for c in frame.columns}
    return History(frame, kept_units, dict(metadata), tuple(state_names))
