"""Aerodynamic coefficients from flight-test time histories, one per time slice.

Equations (body axes x forward, y right, z down; rates in rad/s; design notes section 2; Morelli &
Klein, "Aircraft System Identification", ch. 3; NASA SIDPAC):

1. **Rates and their derivatives**: local polynomials (Savitzky-Golay) over a centred window,
   :mod:`highalpha.identification.differentiation`; by default the fitted values of p, q, r are used
   too, and the window and degree follow the declared rate noise (the SIDPAC 5-point, degree-2
   derivative; degree 4 for a record that declares its rates noise-free). A drop-out or a time
   gap invalidates only the slices whose window contains it.
2. **Accelerometer to the c.g.** (``(x, y, z)`` = accelerometer minus c.g., ft)::

       ax_cg = ax + (q^2 + r^2) x - (p q - rdot) y - (p r + qdot) z
       ay_cg = ay - (p q + rdot) x + (p^2 + r^2) y - (q r - pdot) z
       az_cg = az - (p r - qdot) x - (q r + pdot) y + (p^2 + q^2) z

   (the rigid-body ``a_s = a_cg + omegadot x r + omega x (omega x r)`` solved for ``a_cg``).
3. **Vanes and airspeed probe to the c.g.**: first the sensor lags the record declares (a
   first-order sensor of time constant ``tau`` reads ``y`` with ``tau y' = x - y``) are removed
   from the air data, ``x = y + tau y'`` with the local-polynomial value and slope of the same
   window, and derived air data (qbar and Mach from V and altitude) derived again; then the exact
   inversion of the sensor kinematics, :mod:`highalpha.flight.airdata` (not the small-alpha
   linearisation, which is off by ``1/cos(alpha)``); with an airspeed probe position, qbar and
   Mach scale with ``V_cg / V_probe``. (A pitot-static lag of 0.05 s at a speed change of
   10 ft/s^2 is 0.5 ft/s, 0.5 % of qbar at 200 ft/s: more than the noise, and one-signed.)
4. **Thrust** (recorded, or the engine model from power or throttle at the recorded altitude and
   Mach) and **thrust vectoring**, the convention of
   :func:`highalpha.aircraft.thrust_forces_moments_array` (computed in the compiled loop; a test
   holds the two equal)::

       F_T = T (cos dy cos dp, sin dy, -cos dy sin dp) - (ram drag, 0, 0)
       M_T = (r_nozzle - r_cg) x F_T

   ``dp`` (``nozzle_pitch``) positive = jet deflected down = nose-down moment with the nozzle aft;
   ``dy`` (``nozzle_yaw``) positive = jet to the left = side force to the right, nose-left moment
   (the TP-1538 senses of dh and dr; see :mod:`highalpha.aircraft.thrust_vectoring`).
5. **Forces and moments** (``m = W / g0``; engine angular momentum ``he`` along +x; inertia tensor
   ``[[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]]``, i.e. ``J omegadot + omega x (J omega + h)
   = M_aero + M_T``)::

       CX = (m ax_cg - FTx) / (qbar S)     CY = (m ay_cg - FTy) / (qbar S)
       CZ = (m az_cg - FTz) / (qbar S)
       Cl = [Ixx pdot - Ixz (rdot + p q) + (Izz - Iyy) q r - LT] / (qbar S b)
       Cm = [Iyy qdot + (Ixx - Izz) p r + Ixz (p^2 - r^2) + he r - MT] / (qbar S cbar)
       Cn = [Izz rdot - Ixz (pdot - q r) + (Iyy - Ixx) p q - he q - NT] / (qbar S b)

   The moments are about the **flight c.g.** (the F-16 model's moments are too, after its
   ``cg_transfer`` components), with ``qbar`` recorded or derived.

The state of each slice (an :class:`~highalpha.state.AeroState`) holds the c.g. flow angles and
airspeed, the rates used (smoothed; the recorded ones where no centred window exists, so that the
ends of a record still have states), surfaces, thrust, c.g. and qbar.

Uncertainty: first-order propagation of white sensor noise (1-sigma figures from the channel map,
the record, or the ``noise`` argument) through these formulas, per slice and coefficient. Sources:
accelerometer (ax, ay, az), gyros (p, q, r: through the smoothed value with the smoother's noise
gain and through the derivative with the differentiator's gain, uncorrelated for centred windows),
qbar (recorded, or propagated from V / Mach / altitude when derived; a removed lag scales the
noise of its channel by ``sqrt(g0^2 + (tau g1)^2)``, the value and slope gains of the window) and
thrust (a recorded channel's noise, or a figure given for the engine model). The inputs' noises
are independent, so the variances add. Biases (mass properties, sensor positions, engine model
error) are not noise and are not in the estimate. Flow angles carry the vane noise.

Performance: numpy over whole arrays (differentiation, thrust vectoring) and two compiled loops
(the air-data inversion, the coefficients with their uncertainty); no per-slice Python.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numba
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
import yaml

from highalpha.aircraft import STANDARD_GRAVITY_FT_S2
from highalpha.aircraft.engine import commanded_power, power_level_step
from highalpha.flight.airdata import flow_at_cg
from highalpha.flight.channels import QUANTITIES, conversion
from highalpha.flight.errors import (
    FlightRecordError,
    MissingChannelError,
    OutputExistsError,
)
from highalpha.flight.record import DERIVATIONS, FlightRecord, _aircraft, _propagated_noise
from highalpha.identification.differentiation import (
    FLAG_DROPOUT,
    FLAG_EDGE,
    FLAG_GAP,
    Smoothing,
    differentiate,
    smoothing_for_noise,
)
from highalpha.state import UNITS, AeroState

__all__ = [
    "COEFFICIENTS",
    "EXTRACTION_UNITS",
    "FLAG_AIRDATA",
    "FLAG_DROPOUT",
    "FLAG_EDGE",
    "FLAG_ENGINE_CLAMPED",
    "FLAG_GAP",
    "FLAG_INVALIDATING",
    "FLAG_LOW_QBAR",
    "FLAG_NO_THRUST",
    "FLAG_OUT_OF_RANGE",
    "Extraction",
    "ExtractionError",
    "extract_coefficients",
]

COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")

#: Dynamic pressure below the minimum (coefficients meaningless).
FLAG_LOW_QBAR = 8
#: The vane/probe inversion did not converge.
FLAG_AIRDATA = 16
#: No thrust for the slice (engine-model input missing or outside 0..100 % power).
FLAG_NO_THRUST = 32
#: An input was outside its physical range (informational: the slice stays valid).
FLAG_OUT_OF_RANGE = 64
#: The engine model clamped Mach or altitude to its tables (informational).
FLAG_ENGINE_CLAMPED = 128
#: Flags that make a slice invalid.
FLAG_INVALIDATING = (
    FLAG_EDGE | FLAG_DROPOUT | FLAG_GAP | FLAG_LOW_QBAR | FLAG_AIRDATA | (FLAG_NO_THRUST)
)
_FLAG_TEXT = {
    FLAG_EDGE: "differentiation window runs off the record",
    FLAG_DROPOUT: "drop-out (NaN) in an input or within the rate window",
    FLAG_GAP: "time gap or irregular sample within the rate window",
    FLAG_LOW_QBAR: "dynamic pressure below the minimum",
    FLAG_AIRDATA: "vane/probe to c.g. inversion did not converge",
    FLAG_NO_THRUST: "no thrust (engine model input missing or out of range)",
    FLAG_OUT_OF_RANGE: "an input outside its physical range (flagged, kept)",
    FLAG_ENGINE_CLAMPED: "engine model clamped Mach or altitude to its tables",
}

#: Units of the extraction's columns.
EXTRACTION_UNITS: dict[str, str] = {
    **{c: "1" for c in COEFFICIENTS},
    **{f"sigma_{c}": "1" for c in COEFFICIENTS},
    **UNITS,
    "sigma_alpha": "deg",
    "sigma_beta": "deg",
    "pdot": "rad/s^2",
    "qdot": "rad/s^2",
    "rdot": "rad/s^2",
    "ax_cg": "ft/s^2",
    "ay_cg": "ft/s^2",
    "az_cg": "ft/s^2",
    "FTx": "lbf",
    "FTy": "lbf",
    "FTz": "lbf",
    "LT": "ft*lbf",
    "MT": "ft*lbf",
    "NT": "ft*lbf",
    "valid": "",
    "flags": "",
}

# Channels an extraction reads at its own slice (a NaN there invalidates that slice only).
_POINT_INPUTS = (
    "alpha_vane",
    "beta_vane",
    "V",
    "qbar",
    "ax",
    "ay",
    "az",
    "dh",
    "da",
    "dr",
    "dlef",
    "dsb",
    "nozzle_pitch",
    "nozzle_yaw",
    "weight",
    "xcg",
    "ycg",
    "zcg",
    "Ixx",
    "Iyy",
    "Izz",
    "Ixz",
    "ram_drag",
    "engine_momentum",
)
_NOISE_INPUTS = ("ax", "ay", "az", "p", "q", "r", "qbar", "thrust", "alpha_vane", "beta_vane")


class ExtractionError(FlightRecordError):
    """An extraction cannot run: bad settings, missing engine inputs, an output that exists."""


@dataclass(eq=False)
class Extraction:
    """Coefficients per time slice with the states used, uncertainties and validity.

    Attributes
    ----------
    time
        Slice times (s).
    coefficients
        ``CX, CY, CZ, Cl, Cm, Cn`` (body axes; moments about the flight c.g.).
    uncertainty
        1-sigma per slice: the six coefficients, and ``alpha``, ``beta`` (deg).
    state
        The :class:`~highalpha.state.AeroState` at the c.g. used for the slices (flow angles
        corrected, rates smoothed when the smoothing says so, thrust used, qbar used).
    valid
        True where the slice is usable (``flags & FLAG_INVALIDATING == 0``, results finite).
    flags
        Per-slice bits (``FLAG_*``; :meth:`describe_flags`).
    terms
        Intermediate arrays: ``pdot, qdot, rdot``, ``ax_cg, ay_cg, az_cg``, thrust
        ``FTx, FTy, FTz, LT, MT, NT`` (see :data:`EXTRACTION_UNITS`).
    settings
        How the extraction was made: aircraft, smoothing, thrust source, noise figures used.
    """

    time: np.ndarray
    coefficients: dict[str, np.ndarray]
    uncertainty: dict[str, np.ndarray]
    state: AeroState
    valid: np.ndarray
    flags: np.ndarray
    terms: dict[str, np.ndarray] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.time.size)

    def __repr__(self) -> str:
        return (
            f"Extraction({len(self)} slices, {int(np.count_nonzero(self.valid))} valid, "
            f"record {self.settings.get('record', '?')!r})"
        )

    @property
    def columns(self) -> list[str]:
        """Column names of :meth:`to_frame`."""
        return list(self._columns())

    def _columns(self) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {"time": self.time}
        out |= self.coefficients
        out |= {f"sigma_{c}": self.uncertainty[c] for c in COEFFICIENTS}
        state = self.state
        for name in UNITS:
            if name == "time":
                continue
            out[name] = np.broadcast_to(np.asarray(getattr(state, name), float), self.time.shape)
        out["sigma_alpha"] = self.uncertainty["alpha"]
        out["sigma_beta"] = self.uncertainty["beta"]
        out["valid"] = self.valid
        out["flags"] = self.flags
        return out

    def __getitem__(self, name: str) -> np.ndarray:
        columns = self._columns()
        if name in columns:
            return columns[name]
        if name in self.terms:
            return self.terms[name]
        raise KeyError(
            f"no column {name!r}; columns are {list(columns)} and terms {list(self.terms)}"
        )

    def to_frame(self, terms: bool = False) -> Any:
        """A pandas DataFrame: time, coefficients, sigma_*, states, valid, flags (+ terms)."""

        columns = self._columns()
        if terms:
            columns |= self.terms
        return pd.DataFrame({k: np.asarray(v) for k, v in columns.items()})

    @staticmethod
    def describe_flags(flags: int) -> list[str]:
        """Meaning of a flag value."""
        return [text for bit, text in _FLAG_TEXT.items() if int(flags) & bit]

    def flag_counts(self) -> dict[str, int]:
        """How many slices carry each flag."""
        return {text: int(np.count_nonzero(self.flags & bit)) for bit, text in _FLAG_TEXT.items()}

    def write(self, path: str | os.PathLike[str], overwrite: bool = False) -> Path:
        """Write :meth:`to_frame` as CSV or Parquet (by suffix), with units and settings.

        Parquet carries the units and settings in its key-value metadata; a CSV gets them in a
        ``<path>.yaml`` file next to it. An existing file is never replaced unless ``overwrite``.
        """

        path = Path(path)
        suffix = path.suffix.lower()
        if suffix not in (".csv", ".parquet", ".pq"):
            raise ExtractionError(f"{path}: output must be .csv or .parquet, got {suffix!r}")
        sidecar = path.with_name(path.name + ".yaml")
        targets = [path] + ([sidecar] if suffix == ".csv" else [])
        existing = [t for t in targets if t.exists()]
        if existing and not overwrite:
            raise OutputExistsError(f"{existing[0]}: exists; not overwriting (pass overwrite)")
        frame = self.to_frame()
        description = {
            "format": "highalpha-extraction/1",
            "units": {c: EXTRACTION_UNITS.get(c, "") for c in frame.columns},
            "settings": _plain(self.settings),
            "flags": {int(bit): text for bit, text in _FLAG_TEXT.items()},
        }
        text = yaml.safe_dump(description, sort_keys=False)
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_name(f".{path.name}.tmp")
        try:
            if suffix == ".csv":
                _write_frame_csv(frame, temporary)
            else:
                table = pa.Table.from_pandas(frame, preserve_index=False)

                table = table.replace_schema_metadata(
                    {**(table.schema.metadata or {}), b"highalpha_extraction": text.encode()}
                )
                pq.write_table(table, temporary)
            os.chmod(temporary, 0o644)
            os.replace(temporary, path)
        finally:
            if temporary.exists():
                temporary.unlink()
        if suffix == ".csv":
            sidecar.write_text(text, encoding="utf-8")
        return path


def _write_frame_csv(frame: Any, path: Path) -> None:
    pa_csv.write_csv(pa.Table.from_pandas(frame, preserve_index=False), path)


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return float(np.max(value)) if value.size else None
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return value


# -- engine --------------------------------------------------------------------------------------
@numba.njit(cache=True)
def _power_history(time, throttle, out):
    """Stevens & Lewis power level along the record from the throttle, starting steady.

    The command is held over each interval (a NaN throttle holds the previous one); intervals
    longer than 0.02 s are integrated in sub-steps so that RK4 stays accurate across gaps.
    """
    command = np.nan
    for k in range(throttle.shape[0]):
        if math.isfinite(throttle[k]):
            command = commanded_power(throttle[k])
            break
    power = command
    for k in range(throttle.shape[0]):
        out[k] = power
        if math.isfinite(throttle[k]):
            command = commanded_power(throttle[k])
        if k + 1 < throttle.shape[0]:
            dt = time[k + 1] - time[k]
            steps = int(dt / 0.02 - 1e-9) + 1
            for _ in range(steps):
                power = power_level_step(power, command, dt / steps)


def _thrust(
    record: FlightRecord, engine: Any, aircraft: Any, noise: Mapping[str, Any]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """Thrust (lbf), its 1-sigma, flags per slice and where the thrust came from."""
    n = len(record)
    flags = np.zeros(n, dtype=np.int64)
    if "thrust" in record.channels or "thrust" in record.constants:
        thrust = record.get("thrust")
        sigma = noise.get("thrust", record.sigma("thrust"))
        return thrust, np.broadcast_to(np.asarray(sigma, float), (n,)), flags, "recorded"
    if not (record.has("power") or record.has("throttle")):
        raise MissingChannelError(
            f"record {record.label}: no thrust channel, and no power or throttle for the engine "
            "model"
        )
    for name in ("altitude", "mach"):
        if not record.has(name):
            raise MissingChannelError(
                f"record {record.label}: the engine model needs {name} (thrust is not recorded)"
            )
    if engine is None:
        engine = aircraft.make_engine()
    if "power" in record.channels or "power" in record.constants:
        power = record.get("power")
        source = f"engine model {engine!r} from recorded power"
    else:
        throttle = np.ascontiguousarray(record.get("throttle"), dtype=float)
        power = np.empty(n)
        _power_history(np.ascontiguousarray(record.time), throttle, power)
        power[~np.isfinite(throttle)] = np.nan
        source = (
            f"engine model {engine!r} from throttle through the power lag (steady start at "
            "the first throttle)"
        )
    altitude = record.get("altitude")
    mach = record.get("mach")
    usable = np.isfinite(altitude) & np.isfinite(mach) & (power >= 0.0) & (power <= 100.0)
    thrust = np.full(n, np.nan)
    if usable.any():
        thrust[usable] = engine.thrust(power[usable], altitude[usable], mach[usable])
        clamped = np.zeros(n, bool)
        clamped[usable] = ~engine.in_table_range(altitude[usable], mach[usable])
        flags[clamped] |= FLAG_ENGINE_CLAMPED
    flags[~usable] |= FLAG_NO_THRUST
    sigma = np.broadcast_to(np.asarray(noise.get("thrust", 0.0), float), (n,))
    return thrust, sigma, flags, source


# -- noise ---------------------------------------------------------------------------------------
def _noise_figures(record: FlightRecord, override: Mapping[str, Any] | None) -> dict[str, Any]:
    """1-sigma per noise input (project units): record figures, replaced by ``override``."""
    figures: dict[str, Any] = {
        name: record.noise[name] for name in _NOISE_INPUTS if name in record.noise
    }
    for name, value in (override or {}).items():
        if name not in _NOISE_INPUTS:
            raise ExtractionError(
                f"noise figure for {name!r}: use one of {', '.join(_NOISE_INPUTS)}"
            )
        if isinstance(value, str):
            # "0.01 g": the number, then the unit read the flight-test way (g = gravity).
            number, _, unit = value.strip().partition(" ")
            try:
                magnitude = float(number)
                factor = conversion(unit.strip() or QUANTITIES[name].unit, name).factor
            except (ValueError, FlightRecordError) as error:
                raise ExtractionError(f"noise figure {name}={value!r}: {error}") from None
            value = abs(factor) * magnitude
        value = np.asarray(value, dtype=float)
        if np.any(~np.isfinite(value)) or np.any(value < 0):
            raise ExtractionError(f"noise figure for {name!r} must be finite and >= 0")
        figures[name] = value if value.ndim else float(value)
    return figures


# -- sensor lags ---------------------------------------------------------------------------------
#: Air-data quantities whose declared sensor lag is removed.
_LAGGED_AIR_DATA = ("alpha_vane", "beta_vane", "V", "qbar", "mach", "altitude")


def _lag_compensated(
    record: FlightRecord, smoothing: Smoothing, interval: float
) -> tuple[dict[str, np.ndarray], dict[str, Any], np.ndarray, dict[str, str]]:
    """Air data with the declared first-order sensor lags removed, their noise, flags, notes.

    A sensor of time constant ``tau`` reads ``y`` with ``tau y' = x - y``, so ``x = y + tau y'``
    exactly; ``y`` and ``y'`` are the local-polynomial value and slope of the record (the rates'
    smoothing), whose noise gains are orthogonal: the 1-sigma becomes ``sigma sqrt(g0^2 +
    (tau g1)^2)``. Where no centred window exists (record ends) the recorded value is kept (those
    slices are invalid anyway); a drop-out in a lagged channel invalidates its window. Derived air
    data (e.g. qbar from V and altitude) are derived again from the compensated channels, their
    noise propagated again.
    """

    n = len(record)
    air = {name: record.get(name) for name in _LAGGED_AIR_DATA if record.has(name)}
    sigma: dict[str, Any] = {name: record.noise.get(name) for name in air}
    flags = np.zeros(n, dtype=np.int64)
    notes: dict[str, str] = {}
    changed: set[str] = set()
    for name in air:
        tau = float(record.lag.get(name, 0.0))
        if tau <= 0.0 or name not in record.recorded:
            continue
        fit = differentiate(air[name], record.time, smoothing, interval)
        compensated = fit.value[0] + tau * fit.derivative[0]
        air[name] = np.where(np.isfinite(compensated), compensated, air[name])
        flags |= fit.flags & (FLAG_DROPOUT | FLAG_GAP)
        factor = math.hypot(fit.value_gain, tau * fit.derivative_gain)
        if sigma[name] is not None:
            sigma[name] = sigma[name] * factor
        notes[name] = f"sensor lag {tau:g} s removed (y + tau y'); noise x {factor:.3g}"
        changed.add(name)
    for name, how in record.derived.items():
        rule = next((r for r in DERIVATIONS if r.target == name and r.how == how), None)
        if name not in air or rule is None or not changed & set(rule.inputs):
            continue
        inputs = [air[i] if i in air else record.get(i) for i in rule.inputs]
        with np.errstate(invalid="ignore", divide="ignore"):
            air[name] = rule.function(*inputs)
            sigma[name] = _propagated_noise(
                rule, inputs, [sigma.get(i, record.noise.get(i)) for i in rule.inputs]
            )
        notes[name] = "derived again from the lag-compensated " + ", ".join(
            i for i in rule.inputs if i in changed
        )
        changed.add(name)
    return air, sigma, flags, notes


# -- the extraction ------------------------------------------------------------------------------
def _smoothing(
    smoothing: Smoothing | int | Mapping[str, Any] | None, figures: Mapping[str, Any]
) -> tuple[Smoothing, str]:
    """The differentiator and how it was chosen (None: from the declared rate noise)."""
    if smoothing is None:
        smoothing, reason = smoothing_for_noise([figures.get(name) for name in ("p", "q", "r")])
        return smoothing, f"from the noise figures ({reason})"
    if isinstance(smoothing, Smoothing):
        return smoothing, "given"
    if isinstance(smoothing, int) and not isinstance(smoothing, bool):
        return Smoothing(window=smoothing), "given"
    if isinstance(smoothing, Mapping):
        return Smoothing(**smoothing), "given"
    raise ExtractionError(
        f"smoothing must be a Smoothing, a window length or a mapping: {smoothing!r}"
    )


def extract_coefficients(
    record: FlightRecord,
    aircraft: Any = None,
    engine: Any = None,
    smoothing: Smoothing | int | Mapping[str, Any] | None = None,
    noise: Mapping[str, Any] | None = None,
    min_qbar: float = 1.0,
) -> Extraction:
    """Six body-axis coefficients per time slice of a flight record (see the module docstring).

    Parameters
    ----------
    record
        The flight record.
    aircraft
        :class:`~highalpha.aircraft.AircraftData` or its name/path; the record's aircraft
        (``record.info.aircraft``) when omitted. Gives S, b, cbar, the moment reference point,
        the nozzle position and (unless recorded) the engine angular momentum.
    engine
        Engine model (:class:`~highalpha.aircraft.F16Engine`) used when thrust is not recorded;
        the aircraft's when omitted.
    smoothing
        :class:`~highalpha.identification.differentiation.Smoothing`, a window length, or a mapping
        of its fields. Default: chosen from the rates' noise figures
        (:func:`~highalpha.identification.differentiation.smoothing_for_noise`): window 5, degree 2
        (the SIDPAC derivative), smoothed rates; window 5, degree 4 when the record declares its
        rates noise-free.
    noise
        1-sigma figures replacing the record's, by quantity (``ax, ay, az, p, q, r, qbar, thrust,
        alpha_vane, beta_vane``): floats in project units or strings with a unit
        (``"0.05 deg/s"``).
    min_qbar
        Slices with a lower dynamic pressure (lbf/ft^2) are flagged invalid.

    Returns
    -------
    Extraction
    """

    if not isinstance(record, FlightRecord):
        raise ExtractionError(f"expected a FlightRecord, got {type(record).__name__}")
    aircraft = _aircraft(aircraft, record.info.aircraft)
    geometry = aircraft.geometry
    S = geometry.wing_area
    b = geometry.span
    cbar = geometry.mean_aerodynamic_chord
    n = len(record)
    time = record.time
    figures = _noise_figures(record, noise)
    smoothing, smoothing_choice = _smoothing(smoothing, figures)

    # 1. rates: smoothed values and derivatives.
    raw_rates = np.vstack([record.get("p"), record.get("q"), record.get("r")])
    fit = differentiate(raw_rates, time, smoothing, record.report.nominal_interval)
    rates = fit.value if smoothing.smooth_rates else raw_rates
    p, q, r = rates
    # The states (and the vane corrections) use the recorded rates where no centred fit exists
    # (record ends, drop-out windows), so that every slice with data has a state; those slices
    # are flagged and their coefficients are NaN.
    state_rates = np.where(np.isfinite(rates), rates, raw_rates)
    p_dot, q_dot, r_dot = fit.derivative
    rate_gain = fit.value_gain if smoothing.smooth_rates else 1.0

    # Air data with the declared sensor lags removed; their noise figures follow (unless given).
    air, air_sigma, lag_flags, lag_notes = _lag_compensated(record, smoothing, fit.interval)
    for name in ("alpha_vane", "beta_vane", "qbar"):
        if name in lag_notes and name not in (noise or {}) and air_sigma.get(name) is not None:
            figures[name] = air_sigma[name]

    # 2. mass properties and positions, compact: (n,) for channels, (1,) for constants.
    weight, ixx, iyy, izz, ixz, xcg, ycg, zcg = (
        record.compact(name) for name in ("weight", "Ixx", "Iyy", "Izz", "Ixz", "xcg", "ycg", "zcg")
    )
    if record.has("engine_momentum"):
        he = record.compact("engine_momentum")
        he_source = "recorded"
    else:
        he_value = (
            engine.angular_momentum if engine is not None else aircraft.engine.angular_momentum
        )
        he = np.array([float(he_value)])
        he_source = f"{he_value:g} slug ft^2/s ({'engine' if engine is not None else 'aircraft'})"

    # 3. thrust and vectoring.
    thrust, thrust_sigma, flags, thrust_source = _thrust(record, engine, aircraft, figures)
    # Unit thrust direction u = (cos dy cos dp, sin dy, -cos dy sin dp): once when the nozzle
    # angles are constants, per slice when they are channels.
    dp = np.radians(record.compact("nozzle_pitch"))
    dy = np.radians(record.compact("nozzle_yaw"))
    dp, dy = np.broadcast_arrays(dp, dy)
    direction = np.ascontiguousarray(
        np.stack([np.cos(dy) * np.cos(dp), np.sin(dy), -np.cos(dy) * np.sin(dp)], axis=1)
    )

    # 4. air data at the c.g. (with the rates the equations use).
    V_cg, alpha, beta, iterations = flow_at_cg(
        air["alpha_vane"],
        air["beta_vane"],
        air["V"],
        *state_rates,
        record.lever_arm("alpha_vane", geometry),
        record.lever_arm("beta_vane", geometry),
        record.lever_arm("airspeed_probe", geometry),
        record.sensors.beta_vane_kind,
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        speed_ratio = V_cg / air["V"]
    qbar = air["qbar"] * speed_ratio**2
    mach = air["mach"] * speed_ratio if "mach" in air else np.full(n, np.nan)

    # 5. coefficients and their uncertainty (compiled loop over the slices).
    def sigma(name: str, gain: float = 1.0) -> np.ndarray:
        return np.atleast_1d(np.asarray(figures.get(name, 0.0), dtype=float)) * gain

    results = np.empty((12, n))
    acceleration_cg = np.empty((3, n))
    thrust_terms = np.empty((6, n))
    _coefficients_kernel(
        p, q, r, np.ascontiguousarray(p_dot), np.ascontiguousarray(q_dot),
        np.ascontiguousarray(r_dot), record.get("ax"), record.get("ay"), record.get("az"),
        weight, ixx, iyy, izz, ixz, he, xcg, ycg, zcg,
        record.sensors.position("accelerometer"), record.sensors.reference == "cg",
        float(geometry.moment_reference_xcg), S, b, cbar,
        np.ascontiguousarray(thrust, dtype=float), record.compact("ram_drag"), direction,
        aircraft.nozzle.position_ft, qbar,
        sigma("ax"), sigma("ay"), sigma("az"),
        sigma("p", rate_gain), sigma("q", rate_gain), sigma("r", rate_gain),
        sigma("p", fit.derivative_gain), sigma("q", fit.derivative_gain),
        sigma("r", fit.derivative_gain),
        sigma("qbar") * speed_ratio**2 if sigma("qbar").any() else sigma("qbar"),
        np.ascontiguousarray(thrust_sigma, dtype=float),
        results, acceleration_cg, thrust_terms,
    )  # fmt: skip
    coefficients = {c: results[k] for k, c in enumerate(COEFFICIENTS)}
    sigmas = {c: results[6 + k] for k, c in enumerate(COEFFICIENTS)}
    terms = {name: acceleration_cg[k] for k, name in enumerate(("ax_cg", "ay_cg", "az_cg"))}

    # 6. validity.
    flags |= fit.flags | lag_flags
    point_valid = record.channel_valid(*(c for c in _POINT_INPUTS if c in record.channels))
    point_valid &= np.isfinite(thrust) | ((flags & FLAG_NO_THRUST) != 0)
    flags[~point_valid] |= FLAG_DROPOUT
    with np.errstate(invalid="ignore"):
        flags[~(qbar >= min_qbar) & point_valid] |= FLAG_LOW_QBAR
    flags[(iterations < 0)] |= FLAG_AIRDATA
    out_of_range = np.zeros(n, bool)
    for name in (*_POINT_INPUTS, "p", "q", "r"):
        if name in record.in_range:
            out_of_range |= ~record.in_range[name]
    flags[out_of_range] |= FLAG_OUT_OF_RANGE
    finite = np.all([np.isfinite(coefficients[c]) for c in COEFFICIENTS], axis=0)
    valid = ((flags & FLAG_INVALIDATING) == 0) & finite
    for c in COEFFICIENTS:
        coefficients[c][~valid] = np.nan
        sigmas[c][~valid] = np.nan

    sigma_alpha = np.broadcast_to(np.asarray(figures.get("alpha_vane", 0.0), float), (n,)).copy()
    sigma_beta = np.broadcast_to(np.asarray(figures.get("beta_vane", 0.0), float), (n,)).copy()
    state = AeroState(
        alpha=alpha,
        beta=beta,
        V=V_cg,
        p=state_rates[0],
        q=state_rates[1],
        r=state_rates[2],
        dh=record.get("dh"),
        da=record.get("da"),
        dr=record.get("dr"),
        dlef=record.get("dlef"),
        dsb=record.get("dsb"),
        nozzle_pitch=record.get("nozzle_pitch"),
        nozzle_yaw=record.get("nozzle_yaw"),
        thrust=thrust,
        xcg=record.get("xcg"),
        qbar=qbar,
        mach=mach,
        time=time,
        valid=valid,
    )
    terms |= {"pdot": p_dot, "qdot": q_dot, "rdot": r_dot}
    terms |= {
        name: thrust_terms[i] for i, name in enumerate(("FTx", "FTy", "FTz", "LT", "MT", "NT"))
    }
    settings = {
        "record": record.label,
        "aircraft": aircraft.name,
        "reference": {
            "S_ft2": S,
            "b_ft": b,
            "cbar_ft": cbar,
            "xcg_ref": geometry.moment_reference_xcg,
        },
        "moments_about": "flight c.g.",
        "smoothing": {
            "chosen": smoothing_choice,
            "window": smoothing.window,
            "polyorder": smoothing.polyorder,
            "smooth_rates": smoothing.smooth_rates,
            "gap_tolerance": smoothing.gap_tolerance,
            "value_noise_gain": fit.value_gain,
            "derivative_noise_gain_per_s": fit.derivative_gain,
            "interval_s": fit.interval,
        },
        "thrust": thrust_source,
        "sensor_lags": lag_notes,
        "engine_momentum": he_source,
        "nozzle_position_ft": [float(v) for v in aircraft.nozzle.position_ft],
        "noise": {name: _plain(value) for name, value in figures.items()},
        "min_qbar_psf": min_qbar,
        "derived": dict(record.derived),
        "defaulted": dict(record.defaulted),
    }
    return Extraction(
        time=time,
        coefficients=coefficients,
        uncertainty={**sigmas, "alpha": sigma_alpha, "beta": sigma_beta},
        state=state,
        valid=valid,
        flags=flags,
        terms=terms,
        settings=settings,
    )


@numba.njit(cache=True)
def _coefficients_kernel(
    p, q, r, p_dot, q_dot, r_dot, ax, ay, az,
    weight, ixx, iyy, izz, ixz, he, xcg, ycg, zcg,
    sensor, sensor_from_cg, xcg_ref, S, b, cbar,
    thrust, ram_drag, direction, nozzle, qbar,
    s_ax, s_ay, s_az, s_p, s_q, s_r, s_pd, s_qd, s_rd, s_qbar, s_thrust,
    out, acceleration_cg, thrust_terms,
):  # fmt: skip
    """Coefficients (rows 0-5) and their 1-sigma (rows 6-11) per slice into ``out`` (12, n).

    Arrays of length 1 are constants (broadcast); ``direction`` (m, 3) is the unit thrust vector
    of :func:`~highalpha.aircraft.thrust_direction` (m = 1 or n). The thrust force and moment
    (``F_T = T u - ram drag x``, ``M_T = (r_nozzle - r_cg) x F_T``, as
    :func:`~highalpha.aircraft.thrust_forces_moments_array`; a test holds them equal) go to
    ``thrust_terms`` (6, n). The formulas are those of the module docstring; the partial
    derivatives below are of those same scalar formulas.
    """
    n = p.shape[0]

    def at(array, k):
        return array[k] if array.shape[0] > 1 else array[0]

    for k in range(n):
        pk = p[k]
        qk = q[k]
        rk = r[k]
        pd = p_dot[k]
        qd = q_dot[k]
        rd = r_dot[k]
        mass = at(weight, k) / STANDARD_GRAVITY_FT_S2
        jxx = at(ixx, k)
        jyy = at(iyy, k)
        jzz = at(izz, k)
        jxz = at(ixz, k)
        hx_engine = at(he, k)
        cg_x = (xcg_ref - at(xcg, k)) * cbar
        cg_y = at(ycg, k)
        cg_z = at(zcg, k)
        if sensor_from_cg:
            x, y, z = sensor[0], sensor[1], sensor[2]
        else:
            x, y, z = sensor[0] - cg_x, sensor[1] - cg_y, sensor[2] - cg_z

        # accelerometer to the c.g.
        ax_cg = ax[k] + (qk * qk + rk * rk) * x - (pk * qk - rd) * y - (pk * rk + qd) * z
        ay_cg = ay[k] - (pk * qk + rd) * x + (pk * pk + rk * rk) * y - (qk * rk - pd) * z
        az_cg = az[k] - (pk * rk - qd) * x - (qk * rk + pd) * y + (pk * pk + qk * qk) * z
        acceleration_cg[0, k] = ax_cg
        acceleration_cg[1, k] = ay_cg
        acceleration_cg[2, k] = az_cg

        # thrust and vectoring: force, and moment about the c.g.
        iu = k if direction.shape[0] > 1 else 0
        ux = direction[iu, 0]
        uy = direction[iu, 1]
        uz = direction[iu, 2]
        tk = thrust[k]
        fx = tk * ux
        fy = tk * uy
        fz = tk * uz
        nx = nozzle[0] - cg_x
        ny = nozzle[1] - cg_y
        nz = nozzle[2] - cg_z
        lt = ny * fz - nz * fy
        mt = nz * fx - nx * fz
        nt = nx * fy - ny * fx
        fx -= at(ram_drag, k)
        thrust_terms[0, k] = fx
        thrust_terms[1, k] = fy
        thrust_terms[2, k] = fz
        thrust_terms[3, k] = lt
        thrust_terms[4, k] = mt
        thrust_terms[5, k] = nt

        # forces and moments
        force_scale = qbar[k] * S
        roll = (jxx * pd - jxz * (rd + pk * qk) + (jzz - jyy) * qk * rk) - lt
        pitch = jyy * qd + (jxx - jzz) * pk * rk + jxz * (pk * pk - rk * rk) + hx_engine * rk - mt
        yaw = (jzz * rd - jxz * (pd - qk * rk) + (jyy - jxx) * pk * qk - hx_engine * qk) - nt
        cx = (mass * ax_cg - fx) / force_scale
        cy = (mass * ay_cg - fy) / force_scale
        cz = (mass * az_cg - fz) / force_scale
        cl = roll / (force_scale * b)
        cm = pitch / (force_scale * cbar)
        cn = yaw / (force_scale * b)
        out[0, k] = cx
        out[1, k] = cy
        out[2, k] = cz
        out[3, k] = cl
        out[4, k] = cm
        out[5, k] = cn

        # First-order uncertainty: sum of (partial derivative x input sigma)^2.
        sax = at(s_ax, k)
        say = at(s_ay, k)
        saz = at(s_az, k)
        sp = at(s_p, k)
        sq = at(s_q, k)
        sr = at(s_r, k)
        spd = at(s_pd, k)
        sqd = at(s_qd, k)
        srd = at(s_rd, k)
        relative_qbar = at(s_qbar, k) / qbar[k]
        st = at(s_thrust, k)
        # d F_T / d T = u and d M_T / d T = (r_nozzle - r_cg) x u
        mx = ny * uz - nz * uy
        my = nz * ux - nx * uz
        mz = nx * uy - ny * ux
        # d a_cg / d (p, q, r) and d a_cg / d (pdot, qdot, rdot), from the formulas above
        var_ax = (
            sax**2 + ((-qk * y - rk * z) * sp) ** 2 + ((2 * qk * x - pk * y) * sq) ** 2
            + ((2 * rk * x - pk * z) * sr) ** 2 + (z * sqd) ** 2 + (y * srd) ** 2
        )  # fmt: skip
        var_ay = (
            say**2 + ((-qk * x + 2 * pk * y) * sp) ** 2 + ((-pk * x - rk * z) * sq) ** 2
            + ((2 * rk * y - qk * z) * sr) ** 2 + (z * spd) ** 2 + (x * srd) ** 2
        )  # fmt: skip
        var_az = (
            saz**2 + ((-rk * x + 2 * pk * z) * sp) ** 2 + ((-rk * y + 2 * qk * z) * sq) ** 2
            + ((-pk * x - qk * y) * sr) ** 2 + (y * spd) ** 2 + (x * sqd) ** 2
        )  # fmt: skip
        m2 = (mass / force_scale) ** 2
        out[6, k] = math.sqrt(
            m2 * var_ax + (cx * relative_qbar) ** 2 + (ux * st / force_scale) ** 2
        )
        out[7, k] = math.sqrt(
            m2 * var_ay + (cy * relative_qbar) ** 2 + (uy * st / force_scale) ** 2
        )
        out[8, k] = math.sqrt(
            m2 * var_az + (cz * relative_qbar) ** 2 + (uz * st / force_scale) ** 2
        )
        # d (L, M, N) / d (p, q, r) of the moment formulas (= [omega]x J - [J omega + h]x)
        var_l = (
            (-jxz * qk * sp) ** 2 + ((-jxz * pk + (jzz - jyy) * rk) * sq) ** 2
            + ((jzz - jyy) * qk * sr) ** 2 + (jxx * spd) ** 2 + (jxz * srd) ** 2
        )  # fmt: skip
        var_m = (
            (((jxx - jzz) * rk + 2 * jxz * pk) * sp) ** 2
            + (((jxx - jzz) * pk - 2 * jxz * rk + hx_engine) * sr) ** 2 + (jyy * sqd) ** 2
        )  # fmt: skip
        var_n = (
            ((jyy - jxx) * qk * sp) ** 2 + ((jxz * rk + (jyy - jxx) * pk - hx_engine) * sq) ** 2
            + (jxz * qk * sr) ** 2 + (jxz * spd) ** 2 + (jzz * srd) ** 2
        )  # fmt: skip
        scale_b = force_scale * b
        scale_c = force_scale * cbar
        out[9, k] = math.sqrt(
            var_l / scale_b**2 + (cl * relative_qbar) ** 2 + (mx * st / scale_b) ** 2
        )
        out[10, k] = math.sqrt(
            var_m / scale_c**2 + (cm * relative_qbar) ** 2 + (my * st / scale_c) ** 2
        )
        out[11, k] = math.sqrt(
            var_n / scale_b**2 + (cn * relative_qbar) ** 2 + (mz * st / scale_b) ** 2
        )


# -- command-line entry --------------------------------------------------------------------------
