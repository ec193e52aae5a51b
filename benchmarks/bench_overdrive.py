"""Overdrive throughput: one hour of 100 Hz flight data through the whole pipeline.

Extraction (smoothed derivatives, sensor corrections, inertial and thrust terms), the model with
every component, its sensitivities, residuals and the streaming attribution, in fixed chunks,
without plotting. The record is generated: smooth manoeuvring channels (alpha 0..60 deg,
sideslip, rates, surfaces, thrust) at realistic sensor positions with noise; its purpose is
throughput, so its coefficients need not match the model. Memory is measured for one and for
two hours of data: it must not grow with the record. Times are the best of three runs, wall
and CPU (every thread's): on a shared machine the CPU time tells the work from the waiting.
The last line is one JSON object.
"""

from __future__ import annotations

import json
import resource
import time
import tracemalloc

import numpy as np

from highalpha.aero import load_model
from highalpha.correlation.stream import overdrive_streaming
from highalpha.flight import FlightRecord

RATE_HZ = 100.0


def generated_record(hours: float, seed: int = 0) -> FlightRecord:
    """A long record of smooth manoeuvres (channels in project units)."""
    rng = np.random.default_rng(seed)
    n = int(hours * 3600 * RATE_HZ)
    t = np.arange(n) / RATE_HZ
    alpha = 30 + 28 * np.sin(2 * np.pi * t / 90) + 2 * np.sin(1.3 * t)
    beta = 6 * np.sin(2 * np.pi * t / 21)
    q = np.deg2rad(28 * 2 * np.pi / 90 * np.cos(2 * np.pi * t / 90))
    channels = {
        "time": t,
        "alpha_vane": alpha + rng.normal(0, 0.1, n),
        "beta_vane": beta + rng.normal(0, 0.1, n),
        "V": 330 + 40 * np.sin(2 * np.pi * t / 300) + rng.normal(0, 0.3, n),
        "altitude": 20000 + 2000 * np.sin(2 * np.pi * t / 600),
        "p": 0.2 * np.sin(0.9 * t) + rng.normal(0, 0.002, n),
        "q": q + rng.normal(0, 0.002, n),
        "r": 0.1 * np.sin(0.7 * t) + rng.normal(0, 0.002, n),
        "ax": 0.2 + 0.05 * np.sin(0.5 * t) + rng.normal(0, 0.005, n),
        "ay": 0.05 * np.sin(0.8 * t) + rng.normal(0, 0.005, n),
        "az": -1.5 - 0.8 * np.sin(2 * np.pi * t / 90) + rng.normal(0, 0.005, n),
        "dh": -5 - 0.3 * alpha,
        "da": 3 * np.sin(1.1 * t),
        "dr": 4 * np.sin(0.6 * t),
        "dlef": np.clip(1.38 * alpha + 1.45, 0, 25),
        "thrust": 12000 + 3000 * np.sin(2 * np.pi * t / 120),
        "nozzle_pitch": 5 * np.sin(0.4 * t),
        "nozzle_yaw": 2 * np.sin(0.3 * t),
    }
    units = {"ax": "g", "ay": "g", "az": "g"}
    return FlightRecord.from_arrays(
        channels,
        sensors={
            "unit": "ft",
            "reference": "aircraft",
            "accelerometer": [3.0, -0.6, 1.1],
            "alpha_vane": [21.0, -1.2, 0.4],
            "beta_vane": [20.5, 0.9, -0.3],
            "airspeed_probe": [23.0, 0.0, 0.2],
        },
        constants={"weight": 23000.0, "xcg": 0.35},
        mass_properties_from="aircraft",
        units=units,
        noise={
            "ax": 0.005,
            "ay": 0.005,
            "az": 0.005,
            "p": 0.002,
            "q": 0.002,
            "r": 0.002,
            "alpha_vane": 0.1,
            "beta_vane": 0.1,
        },
        flight="bench",
        test_point=f"{hours:g} h generated",
    )


def run(hours: float, model) -> dict[str, float]:
    record = generated_record(hours)
    n = record.channels["time"].size
    tracemalloc.start()
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    result = overdrive_streaming(record, model)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    elapsed = cpu = float("inf")
    for _ in range(3):  # best of three: the machine is shared
        start, start_cpu = time.perf_counter(), time.process_time()
        overdrive_streaming(record, model)
        elapsed = min(elapsed, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)  # every thread's, whatever the load
    rss_after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert result.slices == n
    return {
        "slices": n,
        "seconds": elapsed,
        "cpu_seconds": cpu,
        "slices_per_second": n / elapsed,
        "peak_traced_mb": peak / 1e6,
        "max_rss_growth_mb": (rss_after - rss_before) / 1e3,
        "chunks": result.chunks,
    }


def main() -> None:
    model = load_model("f16")
    warm = generated_record(1 / 60)  # one minute: compiles every kernel
    overdrive_streaming(warm, model)
    one = run(1.0, model)
    two = run(2.0, model)
    figures = {
        "bench": "overdrive",
        "slices_1h": one["slices"],
        "slices_per_second_1h": round(one["slices_per_second"]),
        "slices_per_second_2h": round(two["slices_per_second"]),
        "target_slices_per_second": 500_000,
        "ratio_to_target": round(one["slices_per_second"] / 500_000, 2),
        "seconds_1h": round(one["seconds"], 3),
        "cpu_seconds_1h": round(one["cpu_seconds"], 3),
        "peak_traced_mb_1h": round(one["peak_traced_mb"], 1),
        "peak_traced_mb_2h": round(two["peak_traced_mb"], 1),
        "chunk_slices": 65_536,
    }
    print(
        f"1 h at 100 Hz ({one['slices']} slices): {one['seconds']:.2f} s "
        f"({one['cpu_seconds']:.2f} s of CPU), "
        f"{one['slices_per_second']:,.0f} slices/s; 2 h: {two['slices_per_second']:,.0f} "
        f"slices/s; peak traced memory {one['peak_traced_mb']:.0f} MB (1 h) vs "
        f"{two['peak_traced_mb']:.0f} MB (2 h), the record itself excluded"
    )
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
