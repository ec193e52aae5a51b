"""Python layer over the compiled F-16 FCS: named inputs, trimmed start, single steps and runs.

The simulation step calls :func:`~highalpha.fcs.f16_control_laws.fcs_step` directly on arrays;
this layer is for tests, notebooks and replaying recorded inputs::

    fcs = F16ControlSystem(dt=1 / 120)
    sensors = {"alpha_deg": 4.0, "p_rad_s": 0.0, "q_rad_s": 0.0, "r_rad_s": 0.0, "nz_g": 1.0,
               "ny_g": 0.0, "qbar_psf": 300.0, "ps_psf": 1455.6}
    state = fcs.initial_state(sensors, surfaces={"dh": -2.1})
    state, out = fcs.step(state, {"pitch_force_lb": 20.0}, sensors)
    out["dh_deg"], out["g_command"]
"""

from __future__ import annotations

from collections.abc import Mapping

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from highalpha.fcs import layout as fcs_layout
from highalpha.fcs.f16_control_laws import (
    TRIM_DD_NOT_RATIO,
    TRIM_LEF_NOT_SCHEDULED,
    TRIM_PITCH_COMMAND_OUT_OF_RANGE,
    TRIM_PITCH_INTEGRATOR_OUT_OF_RANGE,
    TRIM_ROLL_COMMAND_OUT_OF_RANGE,
    TRIM_RUDDER_OUT_OF_RANGE,
    fcs_initialise_trim,
    fcs_step,
    lef_schedule_deg,
)
from highalpha.fcs.parameters import F16FcsParameters

__all__ = [
    "REQUIRED_SENSORS",
    "F16ControlSystem",
    "FcsInputError",
    "FcsTrimError",
    "fcs_run",
    "pack_pilot_inputs",
    "pack_sensors",
]

#: Sensors the laws read; ``beta_deg``, ``mach`` and ``vt_fps`` are optional (default 0).
REQUIRED_SENSORS = (
    "alpha_deg",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "nz_g",
    "ny_g",
    "qbar_psf",
    "ps_psf",
)

_TRIM_MESSAGES = {
    TRIM_PITCH_COMMAND_OUT_OF_RANGE: "the g command that zeroes the pitch error is beyond the "
    "g-command limits (alpha above the limiter's equilibrium?)",
    TRIM_PITCH_INTEGRATOR_OUT_OF_RANGE: "the pitch integrator would exceed its limit to hold the "
    "trim stabilator",
    TRIM_ROLL_COMMAND_OUT_OF_RANGE: "the roll-rate command that holds the trim aileron is beyond "
    "its limit",
    TRIM_RUDDER_OUT_OF_RANGE: "the trim rudder is beyond the rudder command limit",
    TRIM_LEF_NOT_SCHEDULED: "the trim LEF differs from the LEF schedule at this alpha and qbar/ps",
    TRIM_DD_NOT_RATIO: "the trim differential tail is not dd_per_da times the trim aileron",
}


class FcsInputError(ValueError):
    """A pilot-input, sensor or surface mapping is malformed; the message names the entry."""


class FcsTrimError(ValueError):
    """The FCS cannot hold the given trim condition without a transient; the message says why."""


def _pack(values: Mapping[str, float] | ArrayLike, names: dict[str, int], size: int, what: str):
    if isinstance(values, Mapping):
        vector = np.zeros(size)
        for key, value in values.items():
            if key not in names:
                raise FcsInputError(f"unknown {what} {key!r}; known: {sorted(names)}")
            vector[names[key]] = float(value)
        return vector
    vector = np.asarray(values, dtype=np.float64)
    if vector.shape != (size,):
        raise FcsInputError(f"{what} vector must have shape ({size},), got {vector.shape}")
    return vector.copy()


def pack_pilot_inputs(pilot: Mapping[str, float] | ArrayLike | None) -> NDArray[np.float64]:
    """Pilot-input vector from names (``pitch_force_lb``, ``throttle``, ...); missing entries 0."""
    if pilot is None:
        return np.zeros(fcs_layout.N_PILOT_INPUTS)
    return _pack(pilot, fcs_layout.pilot_input_indices(), fcs_layout.N_PILOT_INPUTS, "pilot input")


def pack_sensors(sensors: Mapping[str, float] | ArrayLike) -> NDArray[np.float64]:
    """Sensor vector from names; every entry of :data:`REQUIRED_SENSORS` must be present."""
    if isinstance(sensors, Mapping):
        missing = [name for name in REQUIRED_SENSORS if name not in sensors]
        if missing:
            raise FcsInputError(f"sensors missing {missing} (units are in the names)")
    vector = _pack(sensors, fcs_layout.sensor_indices(), fcs_layout.N_SENSORS, "sensor")
    if not np.all(np.isfinite(vector)):
        raise FcsInputError(f"sensors must be finite, got {vector}")
    return vector


@numba.njit(cache=True)
def fcs_run(
    state: np.ndarray,
    params: np.ndarray,
    pilot_history: np.ndarray,
    sensor_history: np.ndarray,
    out_history: np.ndarray,
) -> None:
    """Step the FCS open loop through rows of recorded inputs (one row per sample).

    ``state`` is advanced in place; row ``k`` of ``out_history`` receives the outputs of step ``k``.
    """
    for k in range(pilot_history.shape[0]):
        fcs_step(state, params, pilot_history[k], sensor_history[k], out_history[k])


class F16ControlSystem:
    """The F-16 FCS of TP-1538 Appendix A at a fixed sample time.

    Parameters
    ----------
    parameters
        Gains, limits and switches; default :class:`F16FcsParameters()`.
    dt
        Sample time, s (the simulation rate).

    Attributes
    ----------
    vector
        The packed parameter vector the compiled kernels read (``layout.P_*``).
    """

    def __init__(self, parameters: F16FcsParameters | None = None, dt: float = 1.0 / 120.0):
        self.parameters = parameters if parameters is not None else F16FcsParameters()
        self.dt = float(dt)
        self.vector = self.parameters.to_vector(self.dt)

    def lef_schedule_deg(self, alpha_deg: float, qbar_psf: float, ps_psf: float) -> float:
        """Steady-state LEF position (deg, limited) at a trim condition."""
        return float(lef_schedule_deg(self.vector, alpha_deg, qbar_psf, ps_psf)[1])

    def initial_state(
        self,
        sensors: Mapping[str, float] | ArrayLike,
        surfaces: Mapping[str, float] | ArrayLike,
        pilot: Mapping[str, float] | ArrayLike | None = None,
        strict: bool = True,
    ) -> NDArray[np.float64]:
        """State that holds a trimmed condition: filters steady, integrator at the trim stabilator.

        Parameters
        ----------
        sensors
            Sensor values at trim (see :data:`REQUIRED_SENSORS`).
        surfaces
            Trim positions by actuator name (``dh``, ``da``, ``dd``, ``dr``, ``dlef``, ``dsb``,
            ``nozzle_pitch``, ``nozzle_yaw``; deg). Missing names are 0, except ``dlef``, which
            defaults to the LEF schedule, and ``dd``, which defaults to ``dd_per_da * da``.
        pilot
            Pilot inputs at trim (default all zero).
        strict
            Raise :class:`FcsTrimError` if the condition cannot be held exactly; otherwise return
            the clipped state.
        """
        sensor_vector = pack_sensors(sensors)
        pilot_vector = pack_pilot_inputs(pilot)
        names = {name: i for i, name in enumerate(fcs_layout.ACTUATOR_NAMES)}
        if isinstance(surfaces, Mapping):
            surface_vector = _pack(surfaces, names, fcs_layout.N_ACTUATORS, "surface")
            if "dlef" not in surfaces:
                surface_vector[fcs_layout.A_DLEF] = self.lef_schedule_deg(
                    sensor_vector[fcs_layout.SN_ALPHA_DEG],
                    sensor_vector[fcs_layout.SN_QBAR_PSF],
                    sensor_vector[fcs_layout.SN_PS_PSF],
                )
            if "dd" not in surfaces:
                surface_vector[fcs_layout.A_DD] = (
                    self.parameters.dd_per_da * surface_vector[fcs_layout.A_DA]
                )
        else:
            surface_vector = _pack(surfaces, names, fcs_layout.N_ACTUATORS, "surface")
        state = np.zeros(fcs_layout.N_STATES)
        status = fcs_initialise_trim(
            state, self.vector, pilot_vector, sensor_vector, surface_vector
        )
        if status and strict:
            reasons = "; ".join(msg for flag, msg in _TRIM_MESSAGES.items() if status & flag)
            raise FcsTrimError(f"FCS trim initialisation: {reasons}")
        return state

    def step(
        self,
        state: NDArray[np.float64],
        inputs: Mapping[str, float] | ArrayLike | None,
        sensors: Mapping[str, float] | ArrayLike,
    ) -> tuple[NDArray[np.float64], dict[str, float]]:
        """One sample: returns the new state (the argument is not modified) and named outputs."""
        state = np.array(state, dtype=np.float64, copy=True)
        if state.shape != (fcs_layout.N_STATES,):
            raise FcsInputError(
                f"state must have shape ({fcs_layout.N_STATES},), got {state.shape}"
            )
        out = np.zeros(fcs_layout.N_OUTPUTS)
        fcs_step(state, self.vector, pack_pilot_inputs(inputs), pack_sensors(sensors), out)
        return state, {name: float(out[i]) for name, i in fcs_layout.output_indices().items()}

    def run(
        self,
        state: NDArray[np.float64],
        pilot_history: ArrayLike,
        sensor_history: ArrayLike,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Open-loop run over input rows; returns the final state and ``(n, N_OUTPUTS)`` outputs.

        ``pilot_history`` is ``(n, N_PILOT_INPUTS)`` or a single row broadcast to the sensor rows;
        ``sensor_history`` is ``(n, N_SENSORS)`` or a single row.
        """
        pilot = np.atleast_2d(np.asarray(pilot_history, dtype=np.float64))
        sensors = np.atleast_2d(np.asarray(sensor_history, dtype=np.float64))
        n = max(pilot.shape[0], sensors.shape[0])
        if pilot.shape[1] != fcs_layout.N_PILOT_INPUTS or sensors.shape[1] != fcs_layout.N_SENSORS:
            raise FcsInputError(
                f"histories need {fcs_layout.N_PILOT_INPUTS} pilot and "
                f"{fcs_layout.N_SENSORS} sensor columns, "
                f"got {pilot.shape[1]} and {sensors.shape[1]}"
            )
        pilot = np.ascontiguousarray(np.broadcast_to(pilot, (n, fcs_layout.N_PILOT_INPUTS)))
        sensors = np.ascontiguousarray(np.broadcast_to(sensors, (n, fcs_layout.N_SENSORS)))
        state = np.array(state, dtype=np.float64, copy=True)
        out = np.zeros((n, fcs_layout.N_OUTPUTS))
        fcs_run(state, self.vector, pilot, sensors, out)
        return state, out
