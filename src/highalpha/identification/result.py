"""Extraction: the coefficients of each time slice of a flight record, as a time history.

An :class:`Extraction` is a :class:`~highalpha.timehistory.TimeHistory` whose channels are

- ``CX, CY, CZ, Cl, Cm, Cn`` (body axes, moments about the flight c.g.) and their 1-sigma
  ``sigma_CX ... sigma_Cn``;
- the :class:`~highalpha.state.AeroState` used for the slices (``alpha, beta, V, qbar, mach, p, q,
  r``, surfaces, nozzle, thrust, ``xcg``) and ``sigma_alpha``, ``sigma_beta``;
- the state's extra channels (the record's pass-through channels: an aircraft's own surfaces,
  recorded model inputs), in their recorded units, named in the settings' ``model_channels``;
- ``valid`` (True where the slice is usable) and ``flags`` (bits ``FLAG_*``);
- the intermediate terms ``pdot, qdot, rdot``, ``ax_cg, ay_cg, az_cg``, the thrust force and
  moment ``FTx, FTy, FTz, LT, MT, NT`` and the c.g. offsets ``ycg, zcg`` from the moment
  reference point (the moments are about the c.g. they place),

in the units of :data:`EXTRACTION_UNITS`; its metadata is the extraction's settings (aircraft,
smoothing, thrust source, noise figures used).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from highalpha import state as aero_state
from highalpha import units
from highalpha.flight.errors import FlightRecordError
from highalpha.identification.differentiation import FLAG_DROPOUT, FLAG_EDGE, FLAG_GAP
from highalpha.state import AeroState
from highalpha.timehistory import TIME, JsonValue, TimeHistory

__all__ = [
    "COEFFICIENTS",
    "EXTRACTION_UNITS",
    "FLAG_AIRDATA",
    "FLAG_DROPOUT",
    "FLAG_EDGE",
    "FLAG_ENGINE_CLAMPED",
    "FLAG_GAP",
    "FLAG_IMPLAUSIBLE",
    "FLAG_INVALIDATING",
    "FLAG_LOW_QBAR",
    "FLAG_NO_THRUST",
    "FLAG_OUT_OF_RANGE",
    "TERMS",
    "Extraction",
    "ExtractionError",
]

COEFFICIENTS = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")
#: Intermediate arrays of an extraction: rate derivatives, c.g. specific force, thrust terms.
TERMS = (
    "pdot", "qdot", "rdot", "ax_cg", "ay_cg", "az_cg", "FTx", "FTy", "FTz", "LT", "MT", "NT",
    "ycg", "zcg",
)  # fmt: skip
# Channels of the state an extraction keeps (time is the history's own).
_STATE = tuple(name for name in aero_state.CHANNELS if name != TIME)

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
#: An implausible sample (:mod:`highalpha.flight.plausibility`) at the slice or in its window.
FLAG_IMPLAUSIBLE = 256
#: Flags that make a slice invalid.
FLAG_INVALIDATING = (
    FLAG_EDGE
    | FLAG_DROPOUT
    | FLAG_GAP
    | FLAG_LOW_QBAR
    | FLAG_AIRDATA
    | FLAG_NO_THRUST
    | FLAG_IMPLAUSIBLE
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
    FLAG_IMPLAUSIBLE: "implausible sample (sensor fault) at the slice or in its window",
}

#: Units of the extraction's channels (those of :data:`highalpha.units.UNITS`).
EXTRACTION_UNITS: dict[str, str] = {
    name: units.UNITS[name] for name in (TIME, *COEFFICIENTS, *_STATE, "valid", "flags", *TERMS)
}
EXTRACTION_UNITS |= {f"sigma_{c}": units.UNITS[c] for c in (*COEFFICIENTS, "alpha", "beta")}


class ExtractionError(FlightRecordError):
    """An extraction cannot run: bad settings, missing engine inputs, an output that exists."""


class Extraction(TimeHistory):
    """Coefficients per time slice with the states used, uncertainties and validity.

    See the module docstring for the channels; :meth:`from_parts` builds one. The views below
    are the channels, not copies.
    """

    Error = ExtractionError

    @classmethod
    def from_parts(
        cls,
        time: NDArray[np.float64],
        coefficients: Mapping[str, NDArray[np.float64]],
        uncertainty: Mapping[str, NDArray[np.float64]],
        state: AeroState,
        valid: NDArray[np.bool_],
        flags: NDArray[np.int64],
        terms: Mapping[str, NDArray[np.float64]],
        settings: Mapping[str, object],
    ) -> Extraction:
        """An extraction from its arrays (each (n,); ``uncertainty`` by coefficient, ``alpha``
        and ``beta``; ``terms`` by :data:`TERMS`)."""
        channels: dict[str, NDArray[np.generic]] = {TIME: time}
        channels |= {c: coefficients[c] for c in COEFFICIENTS}
        channels |= {f"sigma_{c}": uncertainty[c] for c in COEFFICIENTS}
        channels |= {name: getattr(state, name) for name in _STATE}
        channels |= {"sigma_alpha": uncertainty["alpha"], "sigma_beta": uncertainty["beta"]}
        channels |= {"valid": valid, "flags": flags}
        channels |= {name: terms[name] for name in TERMS if name in terms}
        clash = sorted(set(state.extra) & set(channels))
        if clash:
            raise ExtractionError(
                f"record channel {clash[0]!r} has the name of an extraction channel; rename it"
            )
        units_of = {name: EXTRACTION_UNITS[name] for name in channels}
        channels |= dict(state.extra)
        units_of |= {name: state.extra_units.get(name, "1") for name in state.extra}
        metadata = dict(settings)
        metadata["model_channels"] = {name: units_of[name] for name in state.extra}
        return cls(channels=channels, units=units_of, metadata=metadata)

    def __repr__(self) -> str:
        return (
            f"Extraction({len(self)} slices, {int(np.count_nonzero(self.valid))} valid, "
            f"record {self.settings.get('record', '?')!r})"
        )

    @property
    def coefficients(self) -> dict[str, NDArray[np.float64]]:
        """``CX, CY, CZ, Cl, Cm, Cn`` per slice (body axes; moments about the flight c.g.)."""
        return {c: self.channels[c] for c in COEFFICIENTS}

    @property
    def uncertainty(self) -> dict[str, NDArray[np.float64]]:
        """1-sigma per slice of the six coefficients, and of ``alpha``, ``beta`` (deg)."""
        out = {c: self.channels[f"sigma_{c}"] for c in COEFFICIENTS}
        return out | {"alpha": self.channels["sigma_alpha"], "beta": self.channels["sigma_beta"]}

    @property
    def valid(self) -> NDArray[np.bool_]:
        """True where the slice is usable (``flags & FLAG_INVALIDATING == 0``, results finite)."""
        return self.channels["valid"]

    @property
    def flags(self) -> NDArray[np.int64]:
        """Per-slice bits (``FLAG_*``; :meth:`describe_flags`)."""
        return self.channels["flags"]

    @property
    def terms(self) -> dict[str, NDArray[np.float64]]:
        """The intermediate arrays (:data:`TERMS`)."""
        return {name: self.channels[name] for name in TERMS if name in self.channels}

    @property
    def settings(self) -> dict[str, object]:
        """How the extraction was made (the metadata): aircraft, smoothing, thrust, noise."""
        return self.metadata

    @cached_property
    def state(self) -> AeroState:
        """The :class:`~highalpha.state.AeroState` at the c.g. used for the slices (flow angles
        corrected, rates smoothed when the smoothing says so, thrust used, qbar used)."""
        extra = self.settings.get("model_channels")
        extra = extra if isinstance(extra, Mapping) else {}
        return AeroState(
            **{name: self.channels[name] for name in _STATE},
            time=self.time,
            valid=self.valid,
            extra={str(name): self.channels[str(name)] for name in extra},
            extra_units={str(name): str(unit) for name, unit in extra.items()},
        )

    @staticmethod
    def describe_flags(flags: int) -> list[str]:
        """Meaning of a flag value."""
        return [text for bit, text in _FLAG_TEXT.items() if int(flags) & bit]

    def flag_counts(self) -> dict[str, int]:
        """How many slices carry each flag."""
        return {text: int(np.count_nonzero(self.flags & bit)) for bit, text in _FLAG_TEXT.items()}

    def _document(self) -> dict[str, JsonValue]:
        document = super()._document()
        document["flag_bits"] = {str(bit): text for bit, text in _FLAG_TEXT.items()}
        return document
