"""Whole-model evaluation: the compiled build-up against a straightforward scipy implementation.

10^6 slices spread over the envelope (alpha -80..90, beta -30..30, every control and rate), all
six coefficients with every component kept. The peer evaluates the same build-up definition
with numpy expressions and one ``scipy.interpolate.RegularGridInterpolator`` per table, and its
results are checked against ours in the same run. The last line is one JSON object.
"""

from __future__ import annotations

import json
import time
import tracemalloc

import numba
import numpy as np
from scipy.interpolate import RegularGridInterpolator

from highalpha.aero import COEFFICIENTS, load_model
from highalpha.aero.rates import kalviste

N_SLICES = 1_000_000
RNG = np.random.default_rng(1997)


def envelope_slices(n: int) -> dict[str, np.ndarray]:
    """Random slices over the whole envelope."""
    return {
        "alpha": RNG.uniform(-80, 90, n),
        "beta": RNG.uniform(-30, 30, n),
        "dh": RNG.uniform(-25, 25, n),
        "da": RNG.uniform(-21.5, 21.5, n),
        "dr": RNG.uniform(-30, 30, n),
        "dlef": RNG.uniform(0, 25, n),
        "dsb": RNG.uniform(0, 60, n),
        "p": RNG.uniform(-2, 2, n),
        "q": RNG.uniform(-1, 1, n),
        "r": RNG.uniform(-1, 1, n),
        "V": RNG.uniform(150, 900, n),
        "xcg": RNG.uniform(0.25, 0.45, n),
    }


class ScipyBuildUp:
    """The same build-up, written the plain way: numpy expressions and scipy interpolators."""

    def __init__(self, model) -> None:
        self.model = model
        self.interpolators = {}
        for name, table in model.database.tables.items():
            self.interpolators[name] = RegularGridInterpolator(
                [a.values for a in table.axes], table.values, bounds_error=False, fill_value=None
            )
            self.interpolators[name].policies = [p.value for p in table.out_of_range]
            self.interpolators[name].ranges = [(a.values[0], a.values[-1]) for a in table.axes]

    def lookup(self, name: str, *args: np.ndarray) -> np.ndarray:
        interpolator = self.interpolators[name]
        columns = [
            np.clip(a, lo, hi) if policy == "clamp" else a
            for a, (lo, hi), policy in zip(
                args, interpolator.ranges, interpolator.policies, strict=True
            )
        ]
        return interpolator(np.column_stack(np.broadcast_arrays(*columns)))

    def evaluate(self, inputs: dict[str, np.ndarray]) -> dict[str, dict[str, np.ndarray]]:
        buildup = self.model.database.buildup
        n = inputs["alpha"].size
        space: dict = dict(inputs)
        space.update(self.model.reference)
        b, cbar = self.model.reference["b"], self.model.reference["cbar"]
        parts = kalviste(
            inputs["alpha"],
            inputs["beta"],
            inputs["p"],
            inputs["q"],
            inputs["r"],
            self.model.rate_method,
        )
        v = inputs["V"]
        space.update(
            p_hat=inputs["p"] * b / (2 * v),
            q_hat=inputs["q"] * cbar / (2 * v),
            r_hat=inputs["r"] * b / (2 * v),
            Omega=parts["Omega"],
            Omega_hat=parts["Omega"] * b / (2 * v),
            p_osc_hat=parts["p_osc"] * b / (2 * v),
            q_osc_hat=parts["q_osc"] * cbar / (2 * v),
            r_osc_hat=parts["r_osc"] * b / (2 * v),
        )
        functions = {
            "abs": np.abs,
            "sgn": lambda x: np.where(x >= 0, 1.0, -1.0),
            "min": np.minimum,
            "max": np.maximum,
        }
        functions |= {
            name: (lambda *a, name=name: self.lookup(name, *a)) for name in self.interpolators
        }
        for variable in buildup.get("variables", []):
            space[variable["name"]] = eval(variable["expression"], functions, space)
        results: dict[str, dict[str, np.ndarray]] = {}
        for coefficient in self.model.compiled.coefficient_order:
            results[coefficient] = {}
            total = np.zeros(n)
            for component in buildup["coefficients"].get(coefficient, []):
                value = np.ones(n)
                if "table" in component:
                    args = [eval(a, functions, space) for a in component["args"]]
                    value = self.lookup(component["table"], *args)
                if "factor" in component:
                    value = value * eval(component["factor"], functions, space)
                results[coefficient][component["name"]] = value
                total = total + value
            space[coefficient] = total
            results[coefficient]["total"] = total
        return results


def main() -> None:
    model = load_model("f16")
    inputs = envelope_slices(N_SLICES)
    threads = numba.get_num_threads()
    model.evaluate(**{k: v[:1000] for k, v in inputs.items()})  # compile
    start = time.perf_counter()
    result = model.evaluate(**inputs)
    ours = time.perf_counter() - start
    numba.set_num_threads(1)
    start = time.perf_counter()
    model.evaluate(**inputs)
    ours_1 = time.perf_counter() - start
    numba.set_num_threads(threads)
    # Steady state of a chunked pipeline (Overdrive): output arrays allocated once and reused.
    # A fresh 480 MB result costs about 1 s of page faults, whatever computes it.
    stacked = model.stack_inputs(**inputs)
    buffers = (
        np.zeros((len(model.component_keys), N_SLICES)),
        np.zeros((6, N_SLICES)),
        np.zeros(N_SLICES, np.int64),
    )
    model.evaluate_into(stacked, *buffers)
    start = time.perf_counter()
    model.evaluate_into(stacked, *buffers)
    reused = time.perf_counter() - start
    numba.set_num_threads(1)
    start = time.perf_counter()
    model.evaluate_into(stacked, *buffers)
    reused_1 = time.perf_counter() - start
    numba.set_num_threads(threads)

    tracemalloc.start()
    model.evaluate(keep="totals", **{k: v[:200_000] for k, v in inputs.items()})
    _, peak_totals = tracemalloc.get_traced_memory()
    tracemalloc.reset_peak()
    model.evaluate(**{k: v[:200_000] for k, v in inputs.items()})
    _, peak_all = tracemalloc.get_traced_memory()
    tracemalloc.stop()

    peer = ScipyBuildUp(model)
    n_peer = 200_000
    sub = {k: v[:n_peer] for k, v in inputs.items()}
    start = time.perf_counter()
    reference = peer.evaluate(sub)
    theirs = (time.perf_counter() - start) / n_peer * N_SLICES
    difference = max(
        float(np.max(np.abs(result.total[c][:n_peer] - reference[c]["total"])))
        for c in COEFFICIENTS
    )
    n_components = len(model.component_keys)
    figures = {
        "bench": "model",
        "slices": N_SLICES,
        "components": n_components,
        "us_per_slice": round(reused / N_SLICES * 1e6, 3),
        "us_per_slice_1thread": round(reused_1 / N_SLICES * 1e6, 3),
        "us_per_slice_fresh_result": round(ours / N_SLICES * 1e6, 3),
        "us_per_slice_fresh_result_1thread": round(ours_1 / N_SLICES * 1e6, 3),
        "scipy_us_per_slice": round(theirs / N_SLICES * 1e6, 3),
        "speedup_vs_scipy": round(theirs / reused, 1),
        "speedup_vs_scipy_1thread": round(theirs / reused_1, 1),
        "speedup_vs_scipy_fresh_result": round(theirs / ours, 1),
        "max_abs_difference_vs_scipy": difference,
        "peak_mb_200k_totals_only": round(peak_totals / 1e6, 1),
        "peak_mb_200k_all_components": round(peak_all / 1e6, 1),
        "threads": threads,
    }
    print(
        f"{N_SLICES} slices, {n_components} components kept: highalpha "
        f"{figures['us_per_slice']} us/slice ({threads} threads), "
        f"{figures['us_per_slice_1thread']} us/slice (1 thread) into reused arrays; "
        f"{figures['us_per_slice_fresh_result']} us/slice allocating the result; scipy build-up "
        f"{figures['scipy_us_per_slice']} us/slice; speedup {figures['speedup_vs_scipy']}x "
        f"({figures['speedup_vs_scipy_1thread']}x single-thread, "
        f"{figures['speedup_vs_scipy_fresh_result']}x allocating); max |difference| "
        f"{difference:.1e}"
    )
    print(
        f"peak memory for 200k slices: totals only {figures['peak_mb_200k_totals_only']} MB, "
        f"all components {figures['peak_mb_200k_all_components']} MB"
    )
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
