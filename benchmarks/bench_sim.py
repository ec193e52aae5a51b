"""6-DOF simulation throughput: highalpha's compiled F-16 step against JSBSim's F-16.

Manoeuvre: the F-16 trimmed at 10,000 ft and 400 KTAS, FCS on, 60 s of pitch and roll doublets
(pitch stick doublets at 2, 22 and 42 s, roll stick doublets at 12, 32 and 52 s), 120 Hz.

- highalpha single run: RK4 (four evaluations of every aerodynamic component per step), the FCS
  at 120 Hz, every channel and every aerodynamic component recorded at every step.
- highalpha batch: 100 independent runs in parallel (``simulate_batch``: lockstep groups, one
  block aerodynamic evaluation per group and RK stage), every channel and every aerodynamic
  component recorded at 10 Hz; also the same batch one vehicle per group ("before" the lockstep
  groups) and with AB2 (one aerodynamic evaluation per step).
- Integrators: JSBSim integrates the rotational rates and attitude with rectangular Euler and
  the translational rates and position with Adams-Bashforth 2 and 3 (its defaults, which its F-16
  keeps; the script reads them from JSBSim and prints them): one force and moment evaluation
  per frame, and it has no Runge-Kutta option. highalpha's default RK4 makes four evaluations
  per step, so the RK4 ratios compare four times the work; the AB2 ratios compare the same
  number of evaluations per step.
- JSBSim (``pip install jsbsim``; its ``aircraft/f16``, with its own FCS): the same length, rate
  and doublet times through ``fcs/elevator-cmd-norm`` and ``fcs/aileron-cmd-norm`` after
  ``simulation/do_simple_trim``; the time loop only. Its aggregate throughput here is
  measured with one JSBSim process per core, the processes started on a barrier so that their
  time loops run at the same time: all their simulated seconds over the slowest one's loops.

The machine may be shared, so the comparison is made in rounds: each round times the highalpha
batch (all cores) and then the JSBSim processes (all cores), and the single runs of both, one
after the other; a round's ratio compares figures taken under the same load. The ratios are
reported as the median over the rounds with their range. Compile (or cache load) time is excluded
from every timing and reported separately. The last line printed is one JSON object of figures.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import statistics
import time

import numba
import numpy as np

from highalpha.aero.kernel import evaluate_block, evaluate_slice, make_block_scratch, make_scratch
from highalpha.sim import f16, simulate, simulate_batch, trim
from highalpha.sim.manoeuvres import manoeuvre

ALTITUDE_FT = 10_000.0
AIRSPEED_KT = 400.0
KT = 6076.115485564304 / 3600.0
DURATION_S = 60.0
RATE_HZ = 120.0
DT = 1.0 / RATE_HZ
BATCH = 100
RECORD_EVERY = 12  # batch records at 10 Hz
ROUNDS = 5
JSBSIM_RUNS_PER_PROCESS = 3


def spread(values: list[float]) -> dict[str, float]:
    """Median, minimum and maximum, rounded."""
    return {
        "median": round(statistics.median(values), 2),
        "min": round(min(values), 2),
        "max": round(max(values), 2),
    }


# --------------------------------------------------------------------------- why the block kernel
# The optimisations the step is built on, measured on the same aerodynamic inputs: the slice
# kernel in a plain @njit loop and inside a prange body (outside a parallel region every access
# to the table arrays pays an atomic reference count), and the block kernel on lockstep columns.
def _slice_loop(tables, build, inputs, out):
    scratch = make_scratch(build)
    components = np.empty(build.component_table.shape[0])
    totals = np.empty(6)
    values = np.empty(inputs.shape[0])
    acc = 0.0
    for k in range(inputs.shape[1]):
        for i in range(inputs.shape[0]):
            values[i] = inputs[i, k]
        evaluate_slice(tables, build, values, components, totals, scratch)
        acc += totals[4]
    out[0] = acc


_plain_loop = numba.njit(cache=True, error_model="numpy")(_slice_loop)


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _prange_loop(tables, build, inputs, out):
    for _ in numba.prange(1):
        scratch = make_scratch(build)
        components = np.empty(build.component_table.shape[0])
        totals = np.empty(6)
        values = np.empty(inputs.shape[0])
        acc = 0.0
        for k in range(inputs.shape[1]):
            for i in range(inputs.shape[0]):
                values[i] = inputs[i, k]
            evaluate_slice(tables, build, values, components, totals, scratch)
            acc += totals[4]
        out[0] = acc


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _block_loop(tables, build, inputs, width, out):
    """Columns of ``width`` consecutive slices, as a lockstep group sees them, totals only."""
    for _ in numba.prange(1):
        scratch = make_block_scratch(tables, build, width)
        block = np.empty((inputs.shape[0], width))
        components = np.empty((build.component_table.shape[0], width))
        totals = np.empty((6, width))
        flags = np.empty(width, np.int64)
        acc = 0.0
        for start in range(0, inputs.shape[1] - width + 1, width):
            for i in range(inputs.shape[0]):
                for k in range(width):
                    block[i, k] = inputs[i, start + k]
            evaluate_block(
                tables, build, block, width, components, False, totals, flags, scratch, True
            )
            acc += totals[4, 0]
        out[0] = acc


def slice_costs(model, group: int) -> dict[str, float]:
    """ns per aerodynamic slice: slice kernel (plain njit loop, prange body), block kernel."""
    n = 100_000
    k = np.arange(n)
    inputs = np.zeros((len(model.compiled.inputs), n))
    inputs[0] = 1.2 + 0.5 * np.sin(k * 1e-3)
    inputs[2] = -0.5 + 0.5 * np.sin(k * 2e-3)
    inputs[3] = 2.0 * np.sin(k * 1e-3)
    inputs[10] = 675.0
    inputs[11] = 0.35
    out = np.zeros(1)
    tables, build = model.compiled.program, model.compiled.build
    costs = {}
    runs = {
        "aero_slice_ns_plain_njit_loop": lambda i: _plain_loop(tables, build, i, out),
        "aero_slice_ns_in_prange_body": lambda i: _prange_loop(tables, build, i, out),
        f"aero_block_ns_per_slice_of_{group}": lambda i: _block_loop(tables, build, i, group, out),
    }
    for name, run in runs.items():
        run(np.ascontiguousarray(inputs[:, : 2 * group]))
        times = []
        for _ in range(3):
            started = time.perf_counter()
            run(inputs)
            times.append(time.perf_counter() - started)
        costs[name] = round(min(times) / n * 1e9, 1)
    return costs


# --------------------------------------------------------------------------- JSBSim
def _jsbsim_doublet(t: float, start: float, amplitude: float) -> float:
    if start <= t < start + 1.0:
        return amplitude
    if start + 1.0 <= t < start + 2.0:
        return -amplitude
    return 0.0


#: JSBSim's FGPropagate::eIntegrateType.
JSBSIM_INTEGRATORS = {
    0: "none",
    1: "rectangular Euler",
    2: "trapezoidal",
    3: "Adams-Bashforth 2",
    4: "Adams-Bashforth 3",
    5: "Adams-Bashforth 4",
    6: "Buss 1",
    7: "Buss 2",
    8: "local linearisation",
}


def jsbsim_run(record: bool = False) -> dict:
    """One trimmed JSBSim F-16 run of the manoeuvre; wall time of the time loop only."""
    import jsbsim

    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_model("f16")
    fdm.set_dt(DT)
    fdm["ic/h-sl-ft"] = ALTITUDE_FT
    fdm["ic/vt-kts"] = AIRSPEED_KT
    fdm["ic/gamma-deg"] = 0.0
    fdm["propulsion/engine/set-running"] = 1
    fdm.run_ic()
    fdm["simulation/do_simple_trim"] = 1
    trimmed = {
        "alpha_deg": fdm["aero/alpha-deg"],
        "throttle": fdm["fcs/throttle-cmd-norm"],
        "elevator_deg": fdm["fcs/elevator-pos-deg"],
    }
    names = (
        "aero/alpha-deg",
        "aero/beta-deg",
        "velocities/vt-fps",
        "velocities/p-rad_sec",
        "velocities/q-rad_sec",
        "velocities/r-rad_sec",
        "attitude/phi-deg",
        "attitude/theta-deg",
        "attitude/psi-deg",
        "position/h-sl-ft",
        "accelerations/n-pilot-z-norm",
        "fcs/elevator-pos-deg",
        "fcs/left-aileron-pos-deg",
        "fcs/rudder-pos-deg",
        "propulsion/engine/thrust-lbs",
        "aero/qbar-psf",
    )
    n_steps = round(DURATION_S / DT)
    out = np.empty((n_steps, len(names))) if record else None
    started = time.perf_counter()
    for k in range(n_steps):
        t = k * DT
        elevator = sum(_jsbsim_doublet(t, s, -0.1) for s in (2.0, 22.0, 42.0))
        aileron = sum(_jsbsim_doublet(t, s, 0.2) for s in (12.0, 32.0, 52.0))
        fdm["fcs/elevator-cmd-norm"] = elevator
        fdm["fcs/aileron-cmd-norm"] = aileron
        fdm.run()
        if record:
            for j, name in enumerate(names):
                out[k, j] = fdm[name]
    wall = time.perf_counter() - started
    integrators = {
        name: JSBSIM_INTEGRATORS.get(int(fdm[f"simulation/integrator/{name}"]), "?")
        for name in (
            "rate/rotational",
            "rate/translational",
            "position/rotational",
            "position/translational",
        )
    }
    return {
        "wall_s": wall,
        "trim": trimmed,
        "final_alpha_deg": fdm["aero/alpha-deg"],
        "integrators": integrators,
    }


def _jsbsim_worker(connection, barrier) -> None:
    """A JSBSim process: on each request, wait for the others, run, report the loop time."""
    jsbsim_run()  # load the package and the model files once
    connection.send("ready")
    while True:
        n_runs = connection.recv()
        if n_runs is None:
            return
        barrier.wait()
        connection.send(sum(jsbsim_run()["wall_s"] for _ in range(n_runs)))


class JSBSimProcesses:
    """One JSBSim process per core, kept alive between rounds (no start-up cost in the timing)."""

    def __init__(self, workers: int) -> None:
        context = multiprocessing.get_context("spawn")
        barrier = context.Barrier(workers)
        self.connections = []
        self.processes = []
        for _ in range(workers):
            parent, child = context.Pipe()
            process = context.Process(target=_jsbsim_worker, args=(child, barrier), daemon=True)
            process.start()
            self.connections.append(parent)
            self.processes.append(process)
        for connection in self.connections:  # all loaded before anything is timed
            connection.recv()

    def aggregate_rtf(self, runs_each: int) -> float:
        """All simulated seconds over the slowest process's time loops (run at the same time)."""
        for connection in self.connections:
            connection.send(runs_each)
        loop_times = [connection.recv() for connection in self.connections]
        return len(loop_times) * runs_each * DURATION_S / max(loop_times)

    def close(self) -> None:
        for connection in self.connections:
            connection.send(None)
        for process in self.processes:
            process.join(timeout=10)


# --------------------------------------------------------------------------- main
def main() -> None:
    cores = os.cpu_count() or 1
    threads = numba.get_num_threads()
    started = time.perf_counter()
    vehicle = f16()
    start = trim(vehicle, ALTITUDE_FT, AIRSPEED_KT * KT)
    inputs = manoeuvre("pitch-roll-doublets")
    # First calls compile the kernel or load it from numba's cache: excluded below.
    first = time.perf_counter()
    simulate(vehicle, start, inputs, duration=1.0, dt=DT)
    simulate_batch(vehicle, start, inputs, n=8, duration=1.0, dt=DT)
    compile_s = time.perf_counter() - first
    setup_s = time.perf_counter() - started

    def single(method: str = "rk4", components: bool = True) -> float:
        history = simulate(
            vehicle, start, inputs, duration=DURATION_S, dt=DT, method=method, components=components
        )
        assert history.metadata["completed"]
        return DURATION_S / history.metadata["wall_time_s"]

    def batch(method: str = "rk4", group_size: int | None = None) -> float:
        runs = simulate_batch(
            vehicle,
            start,
            inputs,
            n=BATCH,
            duration=DURATION_S,
            dt=DT,
            record_every=RECORD_EVERY,
            components=True,
            method=method,
            group_size=group_size,
        )
        assert all(r.metadata["completed"] for r in runs)
        return BATCH * DURATION_S / runs[0].metadata["batch_wall_time_s"]

    single_python_wall = []
    for _ in range(3):
        t0 = time.perf_counter()
        single()
        single_python_wall.append(time.perf_counter() - t0)
    single_no_components = max(single(components=False) for _ in range(3))
    single_ab2 = max(single("ab2") for _ in range(3))
    batch_one_by_one = max(batch(group_size=1) for _ in range(2))
    costs = slice_costs(vehicle.model, -(-BATCH // threads))

    rounds: dict[str, list[float]] = {
        "single_rk4_rtf": [],
        "batch_rk4_aggregate_rtf": [],
        "batch_ab2_aggregate_rtf": [],
        "jsbsim_single_rtf": [],
        "jsbsim_aggregate_rtf_all_cores": [],
        "ratio_single_vs_jsbsim": [],
        "ratio_batch_vs_jsbsim_aggregate": [],
        "ratio_batch_ab2_vs_jsbsim_aggregate": [],
        "load_average_1min": [],
    }
    jsbsim_available = True
    jsbsim_trim = None
    jsbsim_integrators = None
    jsbsim_recording = float("nan")
    try:
        import jsbsim  # noqa: F401

        processes = JSBSimProcesses(cores)
    except ImportError:
        jsbsim_available = False
    try:
        for _ in range(ROUNDS):
            ours_batch = batch()
            ours_ab2 = batch("ab2")
            rounds["batch_ab2_aggregate_rtf"].append(ours_ab2)
            ours_single = max(single() for _ in range(2))
            rounds["batch_rk4_aggregate_rtf"].append(ours_batch)
            rounds["single_rk4_rtf"].append(ours_single)
            rounds["load_average_1min"].append(os.getloadavg()[0])
            if not jsbsim_available:
                continue
            theirs_aggregate = processes.aggregate_rtf(JSBSIM_RUNS_PER_PROCESS)
            runs = [jsbsim_run() for _ in range(2)]
            theirs_single = DURATION_S / min(r["wall_s"] for r in runs)
            jsbsim_trim = runs[0]["trim"]
            jsbsim_integrators = runs[0]["integrators"]
            rounds["jsbsim_aggregate_rtf_all_cores"].append(theirs_aggregate)
            rounds["jsbsim_single_rtf"].append(theirs_single)
            rounds["ratio_single_vs_jsbsim"].append(ours_single / theirs_single)
            rounds["ratio_batch_vs_jsbsim_aggregate"].append(ours_batch / theirs_aggregate)
            rounds["ratio_batch_ab2_vs_jsbsim_aggregate"].append(ours_ab2 / theirs_aggregate)
        if jsbsim_available:
            jsbsim_recording = DURATION_S / min(jsbsim_run(record=True)["wall_s"] for _ in range(2))
    finally:
        if jsbsim_available:
            processes.close()

    best_single = max(rounds["single_rk4_rtf"])
    best_batch = max(rounds["batch_rk4_aggregate_rtf"])
    figures = {
        "manoeuvre": "F-16 trimmed 10,000 ft 400 KTAS, FCS on, 60 s pitch+roll doublets, 120 Hz",
        "cores": cores,
        "numba_threads": threads,
        "trim_alpha_deg": round(start.alpha_deg, 4),
        "trim_dh_deg": round(start.surfaces["dh"], 4),
        "trim_throttle": round(start.throttle, 4),
        "setup_s": round(setup_s, 2),
        "compile_or_cache_load_s": round(compile_s, 2),
        "rounds": ROUNDS,
        "single_rk4_rtf_best": round(best_single, 1),
        "single_rk4_us_per_step_best": round(1e6 / (best_single * RATE_HZ), 2),
        "single_rk4_rtf_with_python_overhead": round(DURATION_S / min(single_python_wall), 1),
        "single_rk4_no_components_rtf": round(single_no_components, 1),
        "single_ab2_rtf": round(single_ab2, 1),
        **costs,
        "batch_size": BATCH,
        "batch_record_every": RECORD_EVERY,
        "batch_rk4_aggregate_rtf_best": round(best_batch, 1),
        "batch_rk4_us_per_vehicle_step_best": round(1e6 / (best_batch * RATE_HZ), 3),
        "batch_rk4_one_vehicle_per_group_rtf": round(batch_one_by_one, 1),
        "jsbsim_available": jsbsim_available,
        "jsbsim_with_16_outputs_read_rtf": round(jsbsim_recording, 1),
        "jsbsim_trim": jsbsim_trim,
        "jsbsim_integrators": jsbsim_integrators,
    }
    for name, values in rounds.items():
        if values:
            figures[name] = spread(values)
    if jsbsim_available:
        figures["jsbsim_us_per_step_best"] = round(
            1e6 / (max(rounds["jsbsim_single_rtf"]) * RATE_HZ), 2
        )

    def line(name: str, unit: str = "x") -> str:
        s = figures.get(name)
        return f"{s['median']}{unit} ({s['min']}..{s['max']})" if s else "n/a"

    print(
        f"highalpha single RK4: {line('single_rk4_rtf')} real time, best "
        f"{figures['single_rk4_us_per_step_best']} us/step (all channels and components every "
        f"step); AB2 {figures['single_ab2_rtf']}x"
    )
    print(
        "aerodynamic slice: "
        + ", ".join(f"{name.replace('aero_', '')} {costs[name]}" for name in costs)
    )
    print(
        f"highalpha batch of {BATCH} (every channel and component at 10 Hz): RK4 "
        f"{line('batch_rk4_aggregate_rtf')} aggregate (one vehicle per group: "
        f"{figures['batch_rk4_one_vehicle_per_group_rtf']}x), "
        f"AB2 {line('batch_ab2_aggregate_rtf')}"
    )
    print(
        f"JSBSim F-16: {line('jsbsim_single_rtf')} real time, reading 16 outputs per step "
        f"{figures['jsbsim_with_16_outputs_read_rtf']}x, {cores} processes at once "
        f"{line('jsbsim_aggregate_rtf_all_cores')} aggregate; integrators {jsbsim_integrators}"
    )
    print(
        f"ratios over {ROUNDS} rounds (median, range): single {line('ratio_single_vs_jsbsim')} "
        f"JSBSim single; batch {line('ratio_batch_vs_jsbsim_aggregate')} JSBSim aggregate "
        f"(AB2 batch, the same evaluations per step as JSBSim: "
        f"{line('ratio_batch_ab2_vs_jsbsim_aggregate')}); load average "
        f"{line('load_average_1min', '')}"
    )
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
