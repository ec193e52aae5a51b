"""The two compiled paths (one slice for the simulation, blocks for Overdrive) agree exactly."""

from __future__ import annotations

import numba
import numpy as np

from highalpha.aero.kernel import evaluate_slice, evaluate_slices, make_scratch


@numba.njit(cache=True)
def _one_by_one(program, build, inputs, components, totals, flags):
    scratch = make_scratch(build)
    slice_components = np.empty(components.shape[0])
    slice_totals = np.empty(6)
    for k in range(inputs.shape[1]):
        flags[k] = evaluate_slice(
            program,
            build,
            np.ascontiguousarray(inputs[:, k]),
            slice_components,
            slice_totals,
            scratch,
        )
        components[:, k] = slice_components
        totals[:, k] = slice_totals


def test_slice_and_block_kernels_agree(f16_model) -> None:
    rng = np.random.default_rng(3)
    n = 3000
    values = {
        "alpha": rng.uniform(-95, 95, n),
        "beta": rng.uniform(-35, 35, n),
        "dh": rng.uniform(-25, 25, n),
        "da": rng.uniform(-21.5, 21.5, n),
        "dr": rng.uniform(-30, 30, n),
        "dlef": rng.uniform(0, 25, n),
        "dsb": rng.uniform(0, 60, n),
        "p": rng.normal(0, 1, n),
        "q": rng.normal(0, 0.5, n),
        "r": rng.normal(0, 0.5, n),
        "V": rng.uniform(0.5, 900, n),
        "xcg": rng.uniform(0.2, 0.5, n),
    }
    values["alpha"][::97] = np.nan
    stacked, _, _ = f16_model._input_arrays(values)
    n_components = len(f16_model.component_keys)
    program, build = f16_model.compiled.program, f16_model.compiled.build
    results = []
    for kernel in (evaluate_slices, _one_by_one):
        components = np.empty((n_components, n))
        totals = np.empty((6, n))
        flags = np.empty(n, np.int64)
        kernel(program, build, stacked, components, totals, flags)
        results.append((components, totals, flags))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    np.testing.assert_array_equal(results[0][1], results[1][1])
    np.testing.assert_array_equal(results[0][2], results[1][2])
    assert np.isnan(results[0][1][:, ::97]).all() and np.isfinite(results[0][1][:, 1]).all()
