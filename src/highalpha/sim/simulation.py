"""Run simulations: one vehicle, a batch in parallel, or a replay of a recorded history.

::

    from highalpha.sim import f16, trim, simulate, Doublet

    vehicle = f16()
    start = trim(vehicle, altitude_ft=10_000, airspeed_ft_s=675.0)
    history = simulate(vehicle, start, [Doublet("pitch_force", 1.0, width=1.0, amplitude=20.0)],
                       duration=10.0)
    history.frame[["time", "alpha", "nz", "dh"]]

Inputs are scripted signals (increments about trim), a :class:`~highalpha.sim.inputs.
RecordedInput` (absolute values; ``kind="surfaces"`` bypasses the FCS), a DataFrame or a file.

:func:`simulate` flies either kind of vehicle: the native build-up (:class:`Vehicle`) or one
defined by DAVE-ML models (:class:`~highalpha.sim.daveml_vehicle.DaveMLVehicle`, run by
:func:`highalpha.sim.daveml_run.run_daveml` over the planet given as ``earth``); both return a
:class:`History`.
"""

from __future__ import annotations

import itertools
import math
import time as _time
import warnings
from collections.abc import Sequence
from concurrent.futures import Executor
from typing import TypeAlias, TypeVar

import numpy as np

from highalpha.dynamics.earth import EarthModel
from highalpha.fcs import layout as fcs_layout
from highalpha.parallel import SerialExecutor, executor_workers, map_batches
from highalpha.sim.daveml_run import DaveMLInputs, run_daveml
from highalpha.sim.daveml_vehicle import DaveMLVehicle
from highalpha.sim.history import History, history_from_arrays
from highalpha.sim.inputs import (
    InputSource,
    InputTable,
    RecordedInput,
    ScriptedInput,
    as_input_source,
    sample_times,
)
from highalpha.sim.runner import InitialCondition, KernelResult, run_kernel
from highalpha.sim.trim import TrimResult
from highalpha.sim.vehicle import SimulationError, Vehicle

T = TypeVar("T")
#: A keyword option of a run passed on to :func:`simulate` (a number, a flag or a name).
RunOption: TypeAlias = float | str | None

__all__ = [
    "SimulationWarning",
    "initial_condition_from_history",
    "replay",
    "simulate",
    "simulate_batch",
]

DEFAULT_DT = 1.0 / 120.0


class SimulationWarning(UserWarning):
    """A run stopped early (non-finite state); the history ends with NaN rows."""


def _steps(duration: float, dt: float) -> int:
    if not (isinstance(duration, int | float) and math.isfinite(duration) and duration >= 0.0):
        raise SimulationError(
            f"duration must be a non-negative number of seconds, got {duration!r}"
        )
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0.0):
        raise SimulationError(f"time step must be positive, got {dt!r} s")
    n = round(duration / dt)
    if abs(n * dt - duration) > 1e-9 * max(1.0, duration):
        raise SimulationError(f"duration {duration:g} s is not a whole number of {dt:g} s steps")
    return n


def _start(vehicle: Vehicle, start: TrimResult | InitialCondition, dt: float) -> InitialCondition:
    if isinstance(start, TrimResult):
        return start.initial_condition(dt, vehicle)
    if isinstance(start, InitialCondition):
        return start
    raise SimulationError(f"start must be a TrimResult or an InitialCondition, got {type(start)}")


def _table(source: InputSource | None, n_steps: int, dt: float) -> InputTable:
    source = as_input_source(source)
    times = sample_times(n_steps, dt)
    if source is None:
        return InputTable.empty(times)
    return source.table(times)


def _metadata(
    vehicle: Vehicle,
    start: InitialCondition,
    source: ScriptedInput | RecordedInput | None,
    options: dict,
) -> dict:
    mass = vehicle.aircraft.mass
    if isinstance(source, ScriptedInput):
        inputs = [repr(s) for s in source.signals]
    elif isinstance(source, RecordedInput):
        inputs = f"recorded {source.kind} ({source.source})"
    else:
        inputs = "none"
    return {
        "vehicle": {
            "aero_model": vehicle.model.name,
            "aircraft": vehicle.aircraft.name,
            "engine": repr(vehicle.engine),
            "earth": vehicle.earth.name,
            "fcs_on": bool(vehicle.fcs.fcs_on),
            "weight_lbf": float(mass.weight),
            "xcg": float(mass.xcg),
            "sensor_position_ft": list(vehicle.sensor_position_ft),
            "aerodynamics": vehicle.aerodynamics,
            "thrust": vehicle.thrust,
        },
        "start": start.description,
        "inputs": inputs,
        **options,
    }


def _history(
    vehicle: Vehicle, result: KernelResult, index: int, metadata: dict, dt: float, record_every: int
) -> History:
    status = int(result.status[index])
    metadata = dict(metadata)
    metadata["completed"] = status < 0
    if status >= 0:
        message = (
            f"the run stopped at t = {status * dt:g} s: a state or its derivative became "
            "non-finite (altitude outside the atmosphere, or a divergence)"
        )
        metadata["status"] = message
        warnings.warn(message, SimulationWarning, stacklevel=3)
    else:
        metadata["status"] = "completed"
    # Where the run ended, FCS included, so a later run can continue from it exactly.
    metadata["final_state"] = result.final_state[index].tolist()
    metadata["final_fcs_state"] = result.final_fcs_state[index].tolist()
    components = result.components[index] if result.components.shape[1] else None
    return history_from_arrays(
        result.records[index],
        components,
        vehicle.channel_names(),
        vehicle.channel_units(),
        vehicle.component_keys,
        vehicle.state_names(),
        metadata,
    )


def simulate(
    vehicle: Vehicle | DaveMLVehicle,
    start: TrimResult | InitialCondition,
    inputs: InputSource | DaveMLInputs | None = None,
    *,
    duration: float = 10.0,
    dt: float = DEFAULT_DT,
    record_every: int = 1,
    components: bool = True,
    stage_rule: str = "linear",
    method: str = "rk4",
    earth: EarthModel | None = None,
    record_window: int = 0,
) -> History:
    """Simulate one vehicle from a trimmed start.

    Parameters
    ----------
    vehicle
        The vehicle: native (its FCS parameters are used at sample time ``dt``) or DAVE-ML
        (:mod:`highalpha.sim.daveml_run`).
    start
        A :class:`TrimResult` (the FCS is initialised to hold it) or an
        :class:`~highalpha.sim.runner.InitialCondition` (of a DAVE-ML vehicle: its ``state``).
    inputs
        None, scripted signals (a list, a :class:`ScriptedInput`), a :class:`RecordedInput`, a
        DataFrame or a CSV/Parquet path. Recorded surfaces (``kind="surfaces"``) bypass the FCS.
        For a DAVE-ML vehicle: :class:`~highalpha.sim.daveml_run.DaveMLInputs` (commands, pilot
        controls, wind).
    duration, dt
        Length and fixed step (s); the FCS runs at ``1/dt``. ``duration`` must be a whole number
        of steps.
    record_every
        Keep every n-th step (from t = 0).
    components
        Keep every aerodynamic component as a channel.
    stage_rule
        Surfaces at the intermediate RK4 stages: ``"linear"`` (default, exact replay of a recorded
        surface history) or ``"exact"`` (the actuator's exact solution).
    method
        ``"rk4"`` (default) or ``"ab2"`` (second-order Adams-Bashforth: one derivative per step,
        the kind of integrator JSBSim uses by default; cheaper, less accurate, and excites a
        parasitic root at input discontinuities).
    earth
        The planet a DAVE-ML vehicle flies over (a native vehicle has its own: None).
    record_window
        DAVE-ML vehicle: also record the ``record_window`` steps on either side of each
        recorded step (channel ``step`` says which step a row is); 0 for a native vehicle.
        ``components`` and ``stage_rule`` concern the native step only.

    Returns
    -------
    History
        The time history; ``history.metadata['status']`` says whether the run completed.
    """
    n_steps = _steps(duration, dt)
    if isinstance(vehicle, DaveMLVehicle):
        if inputs is not None and not isinstance(inputs, DaveMLInputs):
            raise SimulationError(f"a DAVE-ML vehicle takes DaveMLInputs, got {type(inputs)}")
        return run_daveml(
            vehicle,
            start,
            inputs,
            earth=earth,
            dt=dt,
            n_steps=n_steps,
            record_every=record_every,
            record_window=record_window,
            method=method,
        )
    if earth is not None or record_window:
        raise SimulationError("earth= and record_window= are for DAVE-ML vehicles")
    source = as_input_source(inputs)
    table = _table(source, n_steps, dt)
    mode = table.kind
    if (
        mode == "pilot"
        and not table.inputs
        and isinstance(start, InitialCondition)
        and start.fcs_state is None
    ):
        mode = "surfaces"  # nothing to feed an FCS: hold the start's surfaces (analytic checks)
    initial = _start(vehicle, start, dt) if mode == "pilot" else _bypass_start(vehicle, start, dt)
    started = _time.perf_counter()
    result = run_kernel(
        [vehicle],
        [initial],
        [table],
        dt=dt,
        n_steps=n_steps,
        record_every=record_every,
        mode=mode,
        stage_rule=stage_rule,
        method=method,
        keep_components=components,
    )
    elapsed = _time.perf_counter() - started
    options = {
        "duration_s": float(duration),
        "dt_s": float(dt),
        "record_every": int(record_every),
        "mode": mode,
        "stage_rule": stage_rule,
        "integrator": method,
        "wall_time_s": elapsed,
    }
    return _history(
        vehicle, result, 0, _metadata(vehicle, initial, source, options), dt, record_every
    )


def _bypass_start(
    vehicle: Vehicle, start: TrimResult | InitialCondition, dt: float
) -> InitialCondition:
    if isinstance(start, TrimResult):
        return InitialCondition(
            start.state.copy(),
            start.pilot_vector(),
            start.surface_vector(),
            None,
            None,
            start.describe(),
        )
    return _start(vehicle, start, dt)


def simulate_batch(
    vehicles: Vehicle | Sequence[Vehicle],
    starts: TrimResult | InitialCondition | Sequence[TrimResult | InitialCondition],
    inputs: InputSource | Sequence[InputSource | None] | None = None,
    *,
    n: int | None = None,
    duration: float = 10.0,
    dt: float = DEFAULT_DT,
    record_every: int = 1,
    components: bool = False,
    stage_rule: str = "linear",
    method: str = "rk4",
    group_size: int | None = None,
    executor: Executor | None = None,
) -> list[History]:
    """Simulate many independent vehicles in parallel (``numba.prange`` over vehicles).

    ``vehicles``, ``starts`` and ``inputs`` are one item (shared) or one per vehicle; ``n`` sets
    the batch size when all three are shared. A flat list of signals is one shared scripted
    input; per-vehicle inputs are a list of lists of signals, ScriptedInputs, RecordedInputs,
    DataFrames, paths or None. The vehicles must share the aerodynamic model,
    engine and Earth model objects (make variants with :meth:`Vehicle.with_mass` or
    :meth:`Vehicle.with_fcs`). All inputs must be of one kind (pilot or surfaces).
    The vehicles run in lockstep groups of ``group_size`` (default: the batch split evenly over
    the threads), one column-wise aerodynamic evaluation per group and RK stage; results equal
    single runs exactly whatever the grouping.

    With ``executor`` (:func:`highalpha.parallel.resolve_executor`) the batch is split into
    contiguous shares, one task each, run as batches in the executor's workers (a pool's or a
    cluster's); the histories are the same, bit for bit, as in one process (each vehicle's run
    does not depend on its group), and each history's metadata names its place in the whole
    batch. Without, the batch runs in this process on numba's threads.
    """

    def as_list(item: T | Sequence[T] | None, kinds: tuple[type, ...]) -> list[T] | None:
        if isinstance(item, kinds) or item is None:
            return None
        return list(item)

    vehicle_list = [vehicles] if isinstance(vehicles, Vehicle) else list(vehicles)
    start_list = as_list(starts, (TrimResult, InitialCondition))
    shared_inputs = (
        inputs is None
        or isinstance(inputs, ScriptedInput | RecordedInput | str)
        or (
            isinstance(inputs, list | tuple)
            and inputs
            and not isinstance(inputs[0], list | tuple | ScriptedInput | RecordedInput)
        )
    )
    input_list = None if shared_inputs else list(inputs)
    sizes = {
        len(x)
        for x in (vehicle_list if len(vehicle_list) > 1 else None, start_list, input_list)
        if x is not None
    }
    if n is not None:
        sizes.add(int(n))
    if len(sizes) > 1:
        raise SimulationError(f"batch lists have different lengths: {sorted(sizes)}")
    size = sizes.pop() if sizes else 1
    if size < 1:
        raise SimulationError("a batch needs at least one vehicle")
    vehicle_list = vehicle_list * size if len(vehicle_list) == 1 else vehicle_list
    start_list = start_list or [starts] * size
    input_list = input_list or [inputs] * size
    if executor is not None and not isinstance(executor, SerialExecutor):
        options = {
            "duration": duration,
            "dt": dt,
            "record_every": record_every,
            "components": components,
            "stage_rule": stage_rule,
            "method": method,
            "group_size": group_size,
        }
        return _batch_on(executor, vehicle_list, start_list, input_list, options)
    n_steps = _steps(duration, dt)
    sources = [as_input_source(item) for item in input_list]
    tables = []
    cache: dict[int, InputTable] = {}
    for source in sources:
        key = id(source)
        if key not in cache:
            cache[key] = _table(source, n_steps, dt)
        tables.append(cache[key])
    kinds = {t.kind for t in tables}
    if len(kinds) > 1:
        raise SimulationError("a batch mixes pilot-input and surface-replay inputs")
    mode = kinds.pop()
    initials = [
        (_start(v, s, dt) if mode == "pilot" else _bypass_start(v, s, dt))
        for v, s in zip(vehicle_list, start_list, strict=True)
    ]
    started = _time.perf_counter()
    result = run_kernel(
        vehicle_list,
        initials,
        tables,
        dt=dt,
        n_steps=n_steps,
        record_every=record_every,
        mode=mode,
        stage_rule=stage_rule,
        method=method,
        keep_components=components,
        group_size=group_size,
    )
    elapsed = _time.perf_counter() - started
    histories = []
    for i, (vehicle, initial, source) in enumerate(
        zip(vehicle_list, initials, sources, strict=True)
    ):
        options = {
            "duration_s": float(duration),
            "dt_s": float(dt),
            "record_every": int(record_every),
            "mode": mode,
            "stage_rule": stage_rule,
            "integrator": method,
            "batch_index": i,
            "batch_size": size,
            "batch_wall_time_s": elapsed,
        }
        histories.append(
            _history(
                vehicle, result, i, _metadata(vehicle, initial, source, options), dt, record_every
            )
        )
    return histories


def _share(options: dict[str, RunOption], share: tuple[list, list, list]) -> list[History]:
    """One share of a batch, in a worker: the three lists as one batch."""
    vehicles, starts, inputs = share
    if all(x is None for x in inputs):
        return simulate_batch(vehicles, starts, None, n=len(vehicles), **options)
    return simulate_batch(vehicles, starts, inputs, n=len(vehicles), **options)


def _batch_on(
    executor: Executor,
    vehicles: list[Vehicle],
    starts: list[TrimResult | InitialCondition],
    inputs: list[InputSource | None],
    options: dict[str, RunOption],
) -> list[History]:
    """:func:`simulate_batch` split over an executor's workers, gathered in order."""
    size = len(vehicles)
    parts = min(size, executor_workers(executor))
    bounds = [round(k * size / parts) for k in range(parts + 1)]
    sources = [as_input_source(item) for item in inputs]  # lists of signals made one input
    shares = [(vehicles[a:b], starts[a:b], sources[a:b]) for a, b in itertools.pairwise(bounds)]
    names = [f"vehicles {a}..{b - 1}" for a, b in itertools.pairwise(bounds)]
    pieces = map_batches(_share, shares, executor, 1, shared=options, names=names)
    histories = [history for piece in pieces for history in piece]
    for i, history in enumerate(histories):
        history.metadata["batch_index"] = i
        history.metadata["batch_size"] = size
    return histories


def initial_condition_from_history(history: History, row: int = 0) -> InitialCondition:
    """Start where a recorded history is at ``row``: its states, surfaces and pilot inputs.

    Good for a surface replay (no FCS state is recovered).
    """

    frame = history.frame
    state = history.states()[row].copy()
    surfaces = np.array([frame[name].iloc[row] for name in fcs_layout.ACTUATOR_NAMES], dtype=float)
    pilot = np.zeros(fcs_layout.N_PILOT_INPUTS)
    pilot[fcs_layout.I_THROTTLE] = float(frame["throttle"].iloc[row])
    return InitialCondition(
        state, pilot, surfaces, None, None, f"history row {row} (t = {frame['time'].iloc[row]:g} s)"
    )


def replay(
    vehicle: Vehicle,
    history: History,
    *,
    kind: str = "surfaces",
    dt: float | None = None,
    start: TrimResult | InitialCondition | None = None,
    **options: RunOption,
) -> History:
    """Re-fly a recorded history: its surface positions (FCS bypassed) or its pilot inputs.

    The start is the history's first row (surfaces) or ``start`` (a pilot replay needs a trim to
    initialise the FCS); ``dt`` defaults to the history's sample interval.
    """
    frame = history.frame
    if dt is None:
        # The run's own step when the history says it (exact replay); else the sample interval,
        # snapped to a whole rate in Hz (differences of k dt are off by an ulp or two).
        dt = history.metadata.get("dt_s")
        if dt is None:
            steps = np.diff(frame["time"].to_numpy())
            dt = float(np.median(steps)) if steps.size else DEFAULT_DT
            rate = 1.0 / dt
            if abs(rate - round(rate)) < 1e-6 * rate:
                dt = 1.0 / round(rate)
        dt = float(dt)
    record = RecordedInput.from_frame(frame, kind=kind, source="history")
    duration = float(frame["time"].iloc[-1] - frame["time"].iloc[0])
    if start is None:
        if kind != "surfaces":
            raise SimulationError("a pilot-input replay needs start= (a trim) for the FCS state")
        start = initial_condition_from_history(history)
    return simulate(vehicle, start, record, duration=round(duration / dt) * dt, dt=dt, **options)
