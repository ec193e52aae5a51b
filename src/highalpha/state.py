"""The aerodynamic state at a time slice: the one type shared by flight records and simulation.

Both a :class:`~highalpha.flight.FlightRecord` (after its corrections) and a simulation history
produce an :class:`AeroState`, so the aerodynamic model never knows where its inputs came from.
Units are those of :data:`highalpha.units.UNITS`, converted at the edges: angles and surfaces in
deg, rates in rad/s, airspeed in ft/s, dynamic pressure in lbf/ft^2, thrust in lbf, c.g. in
fractions of cbar.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import NDArray

from highalpha import units

#: A channel of a state: an array (one value per slice) or one value for every slice.
Channel = float | NDArray[np.float64]

#: Channels of an aerodynamic state (in this order), each in its unit of
#: :data:`highalpha.units.UNITS`.
CHANNELS = (
    "time", "alpha", "beta", "V", "qbar", "mach", "p", "q", "r", "dh", "da", "dr", "dlef", "dsb",
    "nozzle_pitch", "nozzle_yaw", "thrust", "xcg",
)  # fmt: skip
#: Field name -> unit of every channel of an aerodynamic state.
UNITS: dict[str, str] = {name: units.UNITS[name] for name in CHANNELS}


class StateError(ValueError):
    """An aerodynamic state is inconsistent (missing channel, wrong length)."""


@dataclass
class AeroState:
    """Arrays of one length (or scalars) describing the flow and the aircraft at each slice.

    Optional channels default to zero deflection / no thrust / reference c.g.; ``time`` is
    optional for states that are not time histories.
    """

    alpha: Channel
    beta: Channel
    V: Channel
    p: Channel = 0.0
    q: Channel = 0.0
    r: Channel = 0.0
    dh: Channel = 0.0
    da: Channel = 0.0
    dr: Channel = 0.0
    dlef: Channel = 0.0
    dsb: Channel = 0.0
    nozzle_pitch: Channel = 0.0
    nozzle_yaw: Channel = 0.0
    thrust: Channel = 0.0
    xcg: Channel = 0.35
    qbar: Channel = np.nan
    mach: Channel = np.nan
    time: NDArray[np.float64] | None = None
    valid: bool | NDArray[np.bool_] = True
    extra: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    extra_units: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        lengths = {
            f.name: np.size(getattr(self, f.name))
            for f in fields(self)
            if f.name not in _NOT_CHANNELS and np.ndim(getattr(self, f.name)) > 0
        }
        if len(set(lengths.values())) > 1:
            raise StateError(f"aerodynamic state channels differ in length: {lengths}")

    def __len__(self) -> int:
        sizes = [
            np.size(getattr(self, f.name))
            for f in fields(self)
            if f.name not in ("extra", "extra_units")
        ]
        return max(sizes)

    def model_inputs(self, model_inputs: Mapping[str, object]) -> dict[str, Channel]:
        """The channels a model takes, by the model's input names.

        A state channel of the name; else an extra channel of the name, converted from its unit
        (``extra_units``) to the input's (``unit`` of the mapping's value, when it has one); else
        a quantity the state determines (:data:`DERIVED_INPUTS`: the air density from qbar and
        V). Inputs none of these give are left out (the model takes its default, or says the
        input is required).
        """
        out: dict[str, Channel] = {}
        for name, item in model_inputs.items():
            if name in CHANNELS:
                out[name] = getattr(self, name)
            elif name in self.extra:
                target = getattr(item, "unit", None)
                given = self.extra_units.get(name)
                value = self.extra[name]
                if target is not None and given is not None and given != target:
                    value = units.conversion(given, str(target), name)(value)
                out[name] = value
            elif name in DERIVED_INPUTS:
                out[name] = DERIVED_INPUTS[name](self)
        return out

    def to_dict(self) -> dict[str, Channel | NDArray[np.bool_] | bool | None]:
        """Every channel by name (extra channels included)."""
        out = {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if f.name not in ("extra", "extra_units")
        }
        out.update(self.extra)
        return out


_NOT_CHANNELS = ("extra", "extra_units", "time")


def _density(state: AeroState) -> Channel:
    """Air density (slug/ft^3) from the state's dynamic pressure and airspeed, 2 qbar / V^2."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return 2.0 * np.asarray(state.qbar, float) / np.asarray(state.V, float) ** 2


#: Model inputs an aerodynamic state determines without holding them (name -> function).
DERIVED_INPUTS = {"rho": _density}
