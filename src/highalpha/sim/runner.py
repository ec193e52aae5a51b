"""Python side of the compiled step: pack vehicles, starts and inputs, call the kernel, unpack."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from highalpha.fcs import layout as fcs_layout
from highalpha.sim import layout as sim_layout
from highalpha.sim.inputs import InputTable
from highalpha.sim.step import simulate_kernel
from highalpha.sim.vehicle import SimulationError, Vehicle
from highalpha.tables import TableSet

__all__ = ["InitialCondition", "KernelResult", "evaluate_points", "run_kernel"]

MODES = {"pilot": sim_layout.MODE_FCS, "surfaces": sim_layout.MODE_SURFACES}
STAGE_RULES = {"linear": sim_layout.STAGE_LINEAR, "exact": sim_layout.STAGE_EXACT}
METHODS = {"rk4": sim_layout.METHOD_RK4, "ab2": sim_layout.METHOD_AB2}
#: Most vehicles in one lockstep group by default (the group's work arrays stay in cache).
MAX_GROUP = 256


@dataclass(frozen=True)
class InitialCondition:
    """Where a run starts: the 14 states, the base inputs and (for the FCS) its state.

    Attributes
    ----------
    state
        14 simulation states (Earth-model states, then power level %).
    pilot
        Base pilot-input vector (``fcs.layout.I_*``): trim throttle, speed brake, nozzle commands
        and, in the direct-surface entries, the trim surfaces (used by switched-off FCS channels).
    surfaces
        Base surface positions in actuator order (deg), used when the FCS is bypassed.
    fcs_state
        FCS state that holds this condition at sample time ``dt`` (None: only a bypassed run).
    channels
        Base values of the vehicle's model channels (None: the model's defaults).
    dt
        Sample time ``fcs_state`` was initialised for, s.
    description
        For the history metadata.
    """

    state: NDArray[np.float64]
    pilot: NDArray[np.float64]
    surfaces: NDArray[np.float64]
    fcs_state: NDArray[np.float64] | None = None
    dt: float | None = None
    description: str = ""
    channels: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class KernelResult:
    """Arrays returned by :func:`run_kernel` (leading axis: vehicle).

    ``final_state`` is the state at the last row; ``final_fcs_state`` the FCS state entering that
    row's FCS step, so that a run started from both (the last row's instant as its first) is
    exactly the continuation of this one. A vehicle that stopped keeps the states it had then.
    """

    records: NDArray[np.float64]
    components: NDArray[np.float64]
    final_state: NDArray[np.float64]
    final_fcs_state: NDArray[np.float64]
    status: NDArray[np.int64]


def _shared_key(vehicle: Vehicle) -> tuple[int, int, int, tuple[str, ...]]:
    return (id(vehicle.model), id(vehicle.engine), id(vehicle.earth), vehicle.model_channels())


# Packed thrust tables of a vehicle without an engine (recorded propulsion): never read.
_NO_ENGINE = TableSet(np.zeros(1, dtype=np.int64), np.zeros(1))


def _merge_tables(tables: Sequence[InputTable], n_rows: int) -> tuple[NDArray, NDArray, NDArray]:
    """One set of columns for every vehicle: the union, missing columns neutral."""
    columns: list[tuple[str, int, int]] = []
    for table in tables:
        if len(table) != n_rows:
            raise SimulationError(f"input table has {len(table)} rows, the run needs {n_rows}")
        for name, code, mode in zip(table.inputs, table.codes, table.modes, strict=True):
            key = (name, int(code), int(mode))
            if key not in columns:
                columns.append(key)
    codes = np.array([c[1] for c in columns], dtype=np.int64)
    modes = np.array([c[2] for c in columns], dtype=np.int64)
    values = np.zeros((len(tables), n_rows, len(columns)))
    for v, table in enumerate(tables):
        present = {
            (n, int(c), int(m))
            for n, c, m in zip(table.inputs, table.codes, table.modes, strict=True)
        }
        for j, key in enumerate(columns):
            if key in present:
                values[v, :, j] = table[key[0]]
            elif key[2] == sim_layout.INPUT_MODE_SET:
                values[v, :, j] = np.nan  # replaced below by the vehicle's base value
    return codes, modes, values


def run_kernel(
    vehicles: Sequence[Vehicle],
    starts: Sequence[InitialCondition],
    tables: Sequence[InputTable],
    *,
    dt: float,
    n_steps: int,
    record_every: int = 1,
    mode: str = "pilot",
    stage_rule: str = "linear",
    method: str = "rk4",
    keep_components: bool = True,
    group_size: int | None = None,
) -> KernelResult:
    """Run the compiled step for a batch of vehicles (one start and one input table each).

    The vehicles must share the aerodynamic model, engine and Earth model objects (the compiled
    step shares those read-only across threads); mass, FCS, sensor position and switches may differ.
    ``group_size`` vehicles are stepped in lockstep, one block aerodynamic evaluation per group
    and RK stage (same results whatever the grouping; larger groups cost less per vehicle). The
    default splits the batch evenly over the threads, at most :data:`MAX_GROUP` per group.
    """
    n = len(vehicles)
    if not (n == len(starts) == len(tables)) or n == 0:
        raise SimulationError(
            f"batch needs one start and one input table per vehicle, got {n} vehicles, "
            f"{len(starts)} starts, {len(tables)} input tables"
        )
    if mode not in MODES:
        raise SimulationError(f"mode must be one of {sorted(MODES)}, got {mode!r}")
    if stage_rule not in STAGE_RULES:
        raise SimulationError(
            f"stage_rule must be one of {sorted(STAGE_RULES)}, got {stage_rule!r}"
        )
    if method not in METHODS:
        raise SimulationError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    if not (np.isfinite(dt) and dt > 0.0):
        raise SimulationError(f"time step must be positive, got {dt!r} s")
    if n_steps < 0 or record_every < 1:
        raise SimulationError(
            f"need n_steps >= 0 and record_every >= 1, got {n_steps}, {record_every}"
        )
    first = vehicles[0]
    if any(_shared_key(v) != _shared_key(first) for v in vehicles[1:]):
        raise SimulationError(
            "a batch must share one aerodynamic model, engine, Earth model and model channels "
            "(vary mass, FCS, sensor position or switches per vehicle instead)"
        )
    fcs_mode = MODES[mode]
    codes, modes, values = _merge_tables(tables, n_steps + 1)
    if fcs_mode == sim_layout.MODE_FCS and np.any(
        (codes >= sim_layout.IN_SURFACE_BASE)
        & (codes < sim_layout.IN_CHANNEL_BASE)
        & (modes == sim_layout.INPUT_MODE_SET)
    ):
        raise SimulationError(
            "absolute surface positions need the FCS bypassed (mode 'surfaces'); with the FCS on "
            "surface inputs are command increments"
        )
    vehicle_params = np.stack([v.parameter_vector() for v in vehicles])
    fcs_vectors = {}
    fcs_params = np.empty((n, fcs_layout.N_PARAMETERS))
    for i, v in enumerate(vehicles):
        key = id(v.fcs)
        if key not in fcs_vectors:
            fcs_vectors[key] = v.fcs_vector(dt)
        fcs_params[i] = fcs_vectors[key]
    x0 = np.empty((n, sim_layout.N_SIM_STATES))
    fcs0 = np.zeros((n, fcs_layout.N_STATES))
    base_pilot = np.empty((n, fcs_layout.N_PILOT_INPUTS))
    base_surfaces = np.empty((n, fcs_layout.N_ACTUATORS))
    for i, start in enumerate(starts):
        x0[i] = start.state
        base_pilot[i] = start.pilot
        base_surfaces[i] = start.surfaces
        if fcs_mode == sim_layout.MODE_FCS:
            if start.fcs_state is None:
                raise SimulationError(
                    "the start has no FCS state (a pilot-input run needs a trimmed start)"
                )
            if start.dt is not None and abs(start.dt - dt) > 1e-15 * dt:
                raise SimulationError(
                    f"the start's FCS state is for dt = {start.dt:g} s, the run uses {dt:g} s"
                )
            fcs0[i] = start.fcs_state
    model_channels = first.model_channels()
    base_channels = np.tile(first.base_channels(), (n, 1))
    for start_index, start in enumerate(starts):
        if start.channels is not None:
            if len(start.channels) != len(model_channels):
                raise SimulationError(
                    f"the start has {len(start.channels)} model-channel values, the vehicle "
                    f"{len(model_channels)}"
                )
            base_channels[start_index] = start.channels
    if np.any(codes >= sim_layout.IN_CHANNEL_BASE + len(model_channels)):
        raise SimulationError("an input table names a model channel this vehicle does not have")
    given = {int(c) - sim_layout.IN_CHANNEL_BASE for c in codes if c >= sim_layout.IN_CHANNEL_BASE}
    for i, name in enumerate(model_channels):
        if i not in given and np.isnan(base_channels[:, i]).any():
            raise SimulationError(
                f"model channel {name!r} has no default and the inputs do not give it"
            )
    # Set-mode columns a vehicle's table lacks take that vehicle's base value.
    for j in range(codes.size):
        if modes[j] != sim_layout.INPUT_MODE_SET:
            continue
        for i in range(n):
            holes = np.isnan(values[i, :, j])
            if holes.any():
                code = codes[j]
                if code < sim_layout.IN_SURFACE_BASE:
                    base = base_pilot[i, code]
                elif code < sim_layout.IN_CHANNEL_BASE:
                    base = base_surfaces[i, code - sim_layout.IN_SURFACE_BASE]
                else:
                    base = base_channels[i, code - sim_layout.IN_CHANNEL_BASE]
                values[i, holes, j] = base
    codes_aero, defaults = first.aero_input_map()
    n_records = n_steps // record_every + 1
    n_components = len(first.component_keys)
    records = np.empty((n, n_records, sim_layout.N_RECORD_CHANNELS + len(model_channels)))
    components = np.empty((n, n_records if keep_components else 0, max(n_components, 1)))
    final_x = np.empty((n, sim_layout.N_SIM_STATES))
    final_fcs = np.empty((n, fcs_layout.N_STATES))
    status = np.empty(n, dtype=np.int64)
    if group_size is None:
        # One group per thread: the block kernel's cost per vehicle falls with the group size
        # (its fixed cost per call is spread wider), and numba's prange splits its iterations
        # statically over the threads anyway.
        group_size = max(1, min(MAX_GROUP, -(-n // numba.get_num_threads())))
    if group_size < 1:
        raise SimulationError(f"group_size must be >= 1, got {group_size}")
    simulate_kernel(
        first.model.compiled.program,
        first.model.compiled.build,
        codes_aero,
        defaults,
        first.engine.tables if first.engine is not None else _NO_ENGINE,
        first.earth_kind,
        np.ascontiguousarray(first.earth.params, dtype=np.float64),
        vehicle_params,
        fcs_params,
        x0,
        fcs0,
        base_pilot,
        base_surfaces,
        base_channels,
        codes,
        modes,
        np.ascontiguousarray(values),
        fcs_mode,
        STAGE_RULES[stage_rule],
        METHODS[method],
        float(dt),
        int(n_steps),
        int(record_every),
        records,
        components,
        final_x,
        final_fcs,
        status,
        int(group_size),
    )
    if n_components == 0:
        components = components[:, :, :0]
    return KernelResult(records, components, final_x, final_fcs, status)


def evaluate_points(
    vehicle: Vehicle,
    states: NDArray[np.float64],
    surfaces: NDArray[np.float64],
    throttle: NDArray[np.float64],
    keep_components: bool = False,
    channels: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Records (and components) of ``n`` instantaneous states with given surfaces and throttle.

    The same compiled derivative as the simulation (FCS bypassed, no step taken): what trim and
    linearisation evaluate. ``states`` ``(n, 14)``, ``surfaces`` ``(n, 8)``, ``throttle`` ``(n,)``,
    ``channels`` ``(n, len(vehicle.model_channels()))`` (None: the build-up's defaults).
    """
    states = np.atleast_2d(np.asarray(states, dtype=np.float64))
    surfaces = np.atleast_2d(np.asarray(surfaces, dtype=np.float64))
    throttle = np.atleast_1d(np.asarray(throttle, dtype=np.float64))
    n = states.shape[0]
    if channels is not None:
        channels = np.atleast_2d(np.asarray(channels, dtype=np.float64))
    starts = []
    for i in range(n):
        pilot = np.zeros(fcs_layout.N_PILOT_INPUTS)
        pilot[fcs_layout.I_THROTTLE] = throttle[i]
        row = None if channels is None else channels[i]
        starts.append(InitialCondition(states[i], pilot, surfaces[i], channels=row))
    empty = InputTable.empty(np.zeros(1))
    result = run_kernel(
        [vehicle] * n,
        starts,
        [empty] * n,
        dt=1.0,
        n_steps=0,
        mode="surfaces",
        keep_components=keep_components,
    )
    return result.records[:, 0, :], result.components[:, 0, :] if keep_components else None
