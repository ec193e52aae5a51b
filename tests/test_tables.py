"""Table engine: exactness, agreement with scipy, out-of-range policies, errors, xarray, the packed
set and its cell searches."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import RegularGridInterpolator

from highalpha.tables import (
    Breakpoints,
    OutOfRange,
    Table,
    TableError,
    cell_of,
    interpolate_points,
    pack_tables,
)
from highalpha.tables.lookup import locate, locate_from
from highalpha.tables.packed import table_layout


def _axes(rng: np.random.Generator, *sizes: int) -> list[Breakpoints]:
    names = ["alpha", "beta", "dh", "da", "dr", "dlef", "dsb", "mach"]
    axes = []
    for name, n in zip(names, sizes, strict=False):
        values = np.cumsum(rng.uniform(0.5, 3.0, n)) - 10.0  # non-uniform, increasing
        axes.append(Breakpoints(f"{name}_set", values, "deg", variable=name))
    return axes


def _multilinear(coefficients: np.ndarray, points: list[np.ndarray]) -> np.ndarray:
    """Sum of products of (1, x_i) over subsets: linear in each variable separately."""
    ndim = len(points)
    total = np.zeros_like(points[0])
    for corner in range(1 << ndim):
        term = np.full_like(points[0], coefficients[corner])
        for axis in range(ndim):
            if (corner >> axis) & 1:
                term = term * points[axis]
        total += term
    return total


@pytest.mark.parametrize("ndim", [1, 2, 3, 4, 5, 6])
def test_multilinear_function_reproduced_exactly(rng: np.random.Generator, ndim: int) -> None:
    axes = _axes(rng, *([7, 6, 5, 4, 3, 3][:ndim]))
    coefficients = rng.normal(size=1 << ndim)
    grids = np.meshgrid(*[a.values for a in axes], indexing="ij")
    table = Table("f", axes, _multilinear(coefficients, grids))
    points = [rng.uniform(a.values[0], a.values[-1], 5000) for a in axes]
    expected = _multilinear(coefficients, points)
    np.testing.assert_allclose(table(*points), expected, rtol=0, atol=1e-10)


@pytest.mark.parametrize("shape", [(20, 19), (20, 19, 5), (20, 19, 5, 4)])
def test_agrees_with_scipy_inside_the_grid(
    rng: np.random.Generator, shape: tuple[int, ...]
) -> None:
    axes = _axes(rng, *shape)
    values = rng.normal(size=shape)
    table = Table("t", axes, values)
    reference = RegularGridInterpolator([a.values for a in axes], values, method="linear")
    points = np.column_stack([rng.uniform(a.values[0], a.values[-1], 20000) for a in axes])
    np.testing.assert_allclose(table(*points.T), reference(points), rtol=0, atol=1e-12)


def test_values_at_breakpoints_are_the_table_values(rng: np.random.Generator) -> None:
    axes = _axes(rng, 6, 5, 4)
    values = rng.normal(size=(6, 5, 4))
    table = Table("t", axes, values)
    grids = np.meshgrid(*[a.values for a in axes], indexing="ij")
    np.testing.assert_array_equal(table(*grids), values)


def test_clamp_holds_end_values() -> None:
    alpha = Breakpoints("alpha", [0.0, 10.0, 20.0], "deg")
    beta = Breakpoints("beta", [-5.0, 5.0], "deg")
    table = Table("t", [alpha, beta], [[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]])
    assert table(-100.0, 0.0) == pytest.approx(0.5)
    assert table(100.0, 100.0) == pytest.approx(5.0)
    assert table(25.0, -9.0) == pytest.approx(4.0)


def test_extrapolate_extends_end_cells_linearly() -> None:
    alpha = Breakpoints("alpha", [0.0, 10.0, 20.0], "deg")
    table = Table("t", [alpha], [0.0, 1.0, 3.0], out_of_range="extrapolate")
    assert table(-10.0) == pytest.approx(-1.0)
    assert table(30.0) == pytest.approx(5.0)
    np.testing.assert_allclose(table(np.array([-5.0, 25.0])), [-0.5, 4.0])


def test_error_policy_names_table_and_axis() -> None:
    alpha = Breakpoints("alpha", [0.0, 10.0], "deg")
    beta = Breakpoints("beta", [-5.0, 5.0], "deg")
    table = Table("CX_basic", [alpha, beta], [[0, 1], [2, 3]], out_of_range=["clamp", "error"])
    assert table(50.0, 0.0) == pytest.approx(2.5)  # alpha clamps
    with pytest.raises(TableError, match=r"CX_basic.*beta=7"):
        table(5.0, 7.0)
    with pytest.raises(TableError, match=r"CX_basic.*beta=-6"):
        table(np.array([5.0, 5.0]), np.array([0.0, -6.0]))


def test_mixed_policies_per_axis() -> None:
    alpha = Breakpoints("alpha", [0.0, 1.0], "deg")
    beta = Breakpoints("beta", [0.0, 1.0], "deg")
    table = Table(
        "t", [alpha, beta], [[0.0, 1.0], [10.0, 11.0]], out_of_range=["extrapolate", "clamp"]
    )
    assert table(2.0, 2.0) == pytest.approx(21.0)


def test_nan_gives_nan_only_for_that_point(rng: np.random.Generator) -> None:
    table = Table("t", _axes(rng, 5, 4), rng.normal(size=(5, 4)))
    alpha = np.array([0.0, np.nan, 1.0])
    out = table(alpha, 0.0)
    assert np.isnan(out[1]) and np.all(np.isfinite(out[[0, 2]]))
    assert np.isnan(table(float("nan"), 0.0))


def test_broadcasting_and_shapes(rng: np.random.Generator) -> None:
    axes = _axes(rng, 5, 4, 3)
    table = Table("t", axes, rng.normal(size=(5, 4, 3)))
    alpha = np.linspace(axes[0].values[0], axes[0].values[-1], 6).reshape(2, 3)
    out = table(alpha, axes[1].values[1], axes[2].values[0])
    assert out.shape == (2, 3)
    assert isinstance(table(1.0, 1.0, 1.0), float)
    named = table.evaluate(dh=axes[2].values[0], beta=axes[1].values[1], alpha=alpha)
    np.testing.assert_array_equal(named, out)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(-1e3, 1e3), min_size=12, max_size=12),
    st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
)
def test_value_lies_within_its_cell_corner_values(values, u, v) -> None:
    alpha = Breakpoints("alpha", [0.0, 1.0, 3.0, 7.0], "deg")
    beta = Breakpoints("beta", [-2.0, 0.0, 5.0], "deg")
    table = Table("t", [alpha, beta], np.array(values).reshape(4, 3))
    x, y = u * 7.0, -2.0 + v * 7.0
    (i, j), (i1, j1) = cell_of(table, (x, y))
    corners = table.values[[i, i, i1, i1], [j, j1, j, j1]]
    result = table(x, y)
    assert corners.min() - 1e-9 <= result <= corners.max() + 1e-9


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3), min_size=12, max_size=12), st.floats(-2.0, 5.0))
def test_continuous_across_cell_faces(values, y) -> None:
    alpha = Breakpoints("alpha", [0.0, 1.0, 3.0, 7.0], "deg")
    beta = Breakpoints("beta", [-2.0, 0.0, 5.0], "deg")
    table = Table("t", [alpha, beta], np.array(values).reshape(4, 3))
    for face in (1.0, 3.0):
        below, above = table(face - 1e-9, y), table(face + 1e-9, y)
        assert abs(below - above) <= 1e-5 * (1.0 + max(abs(v) for v in values))


def test_breakpoint_errors() -> None:
    with pytest.raises(TableError, match=r"'alpha'.*duplicate.*positions 1 and 2"):
        Breakpoints("alpha", [0.0, 1.0, 1.0, 2.0])
    with pytest.raises(TableError, match=r"'alpha'.*decreasing"):
        Breakpoints("alpha", [0.0, 2.0, 1.0])
    with pytest.raises(TableError, match=r"'alpha'.*not finite"):
        Breakpoints("alpha", [0.0, np.nan, 1.0])
    with pytest.raises(TableError, match=r"at least 2"):
        Breakpoints("alpha", [0.0])
    with pytest.raises(TableError, match=r"one-dimensional"):
        Breakpoints("alpha", [[0.0, 1.0]])


def test_table_errors_name_table_and_axis() -> None:
    alpha = Breakpoints("alpha", [0.0, 1.0, 2.0], "deg")
    beta = Breakpoints("beta", [0.0, 1.0], "deg")
    with pytest.raises(TableError, match=r"'CZ'.*shape \(2, 2\).*alpha:3, beta:2"):
        Table("CZ", [alpha, beta], np.zeros((2, 2)))
    with pytest.raises(TableError, match=r"'CZ'.*alpha=1, beta=0 is not finite"):
        Table("CZ", [alpha, beta], [[0, 0], [np.inf, 0], [0, 0]])
    table = Table("CZ", [alpha, beta], np.zeros((3, 2)))
    with pytest.raises(TableError, match=r"'CZ'.*unknown axis \['gamma'\]"):
        table.evaluate(alpha=0.0, beta=0.0, gamma=1.0)
    with pytest.raises(TableError, match=r"'CZ'.*missing coordinate.*beta"):
        table.evaluate(alpha=0.0)
    with pytest.raises(TableError, match=r"'CZ'.*takes 2 coordinates"):
        table(1.0)
    with pytest.raises(TableError, match=r"unknown out-of-range policy 'wrap'"):
        Table("CZ", [alpha, beta], np.zeros((3, 2)), out_of_range="wrap")
    with pytest.raises(TableError, match=r"repeated independent variable"):
        Table("CZ", [alpha, alpha], np.zeros((3, 3)))


def test_xarray_round_trip(rng: np.random.Generator) -> None:
    axes = _axes(rng, 5, 4, 3)
    table = Table(
        "Cm_basic",
        axes,
        rng.normal(size=(5, 4, 3)),
        unit="1",
        out_of_range=["clamp", "extrapolate", "error"],
        provenance={"source": "TP-1538", "method": "voted"},
    )
    array = table.to_xarray()
    assert array.dims == ("alpha", "beta", "dh")
    np.testing.assert_array_equal(array.coords["beta"].values, axes[1].values)
    assert array.coords["alpha"].attrs["units"] == "deg"
    back = Table.from_xarray(array)
    assert back == table
    assert back.out_of_range[2] is OutOfRange.ERROR


def test_corner_weights_reproduce_interpolation(rng: np.random.Generator) -> None:
    axes = _axes(rng, 6, 5, 4)
    table = Table(
        "t", axes, rng.normal(size=(6, 5, 4)), out_of_range=["clamp", "extrapolate", "clamp"]
    )
    points = [rng.uniform(a.values[0] - 2, a.values[-1] + 2, 3000) for a in axes]
    indices, weights = table.corner_weights(*points)
    assert indices.shape == (3000, 8)
    np.testing.assert_allclose(
        (table.values.ravel()[indices] * weights).sum(axis=1), table(*points), atol=1e-12
    )


def test_long_axes_are_bisected_and_agree_with_scipy(rng: np.random.Generator) -> None:
    # 200 breakpoints: past the counting search's limit, the cell comes from bisection.
    x = np.cumsum(rng.uniform(0.1, 1.0, 200))
    y = np.cumsum(rng.uniform(0.5, 2.0, 7))
    values = rng.normal(size=(200, 7))
    table = Table("long", [Breakpoints("x", x), Breakpoints("y", y)], values)
    reference = RegularGridInterpolator((x, y), values)
    points = np.column_stack([rng.uniform(x[0], x[-1], 5000), rng.uniform(y[0], y[-1], 5000)])
    points[:200, 0] = x[:200]  # exactly on breakpoints, the last one included
    # Both are exact multilinear interpolation; they differ by the rounding of a few products.
    np.testing.assert_allclose(table(*points.T), reference(points), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(table(x, y[3]), values[:, 3])


@numba.njit(cache=True)
def _search_both_ways(breakpoints, xs, guesses, out):
    for k in range(xs.shape[0]):
        cell, fraction, status = locate(breakpoints, 2, breakpoints.shape[0] - 2, 0, xs[k])
        other = locate_from(breakpoints, 2, breakpoints.shape[0] - 2, 0, xs[k], guesses[k])
        out[k] = (
            cell == other[0]
            and status == other[2]
            and (fraction == other[1] or (fraction != fraction and other[1] != other[1]))
        )


def test_guessed_search_finds_the_counting_search_cell_from_any_guess(
    rng: np.random.Generator,
) -> None:
    # The set starts at offset 2 of a longer array, as in a packed table set.
    breakpoints = np.concatenate([[99.0, 99.0], np.cumsum(rng.uniform(0.5, 2.0, 12)), [-1.0]])
    xs = np.concatenate([rng.uniform(-5.0, 30.0, 3000), breakpoints[2:-1], [np.nan]])
    guesses = rng.integers(-3, 15, xs.size)
    same = np.zeros(xs.size, np.bool_)
    _search_both_ways(breakpoints, xs, guesses, same)
    assert same.all()


def test_a_table_set_shares_breakpoint_sets_and_reproduces_each_table(
    rng: np.random.Generator,
) -> None:
    alpha = Breakpoints("alpha", [0.0, 10.0, 20.0, 30.0], "deg")
    beta = Breakpoints("beta", [-5.0, 0.0, 5.0], "deg")
    other_alpha = Breakpoints("alpha_coarse", [0.0, 30.0], "deg", variable="alpha")
    tables = [
        Table("a", [alpha, beta], rng.normal(size=(4, 3))),
        Table("b", [alpha], rng.normal(size=4), out_of_range="extrapolate"),
        Table("c", [other_alpha, beta], rng.normal(size=(2, 3))),
    ]
    packed = pack_tables(tables)
    layouts = [table_layout(packed.ints, k) for k in range(3)]
    assert layouts[0].sets[0] == layouts[1].sets[0] != layouts[2].sets[0]
    assert layouts[0].sets[1] == layouts[2].sets[1]
    for k, table in enumerate(tables):
        points = np.array([rng.uniform(-10.0, 40.0, 500), rng.uniform(-8.0, 8.0, 500)])
        points = points[: table.ndim]
        values, _ = interpolate_points(packed, k, points)
        np.testing.assert_array_equal(values, table(*points))
