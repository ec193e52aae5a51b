"""Fit corrections to table values from flight-minus-model residuals, only where flights tell.

The model is linear in each table's values: a component is ``table(args) * factor`` and the
table's value at a slice is a weighted sum of its cell corners (:meth:`Table.corner_weights`).
So the residual of a coefficient over many slices and records is, to first order,
``r = A delta + e`` with ``delta`` the corrections to the chosen tables' cells. With whitened
rows ``z_i = a_i / sigma_i`` (``sigma_i`` the extraction's stated uncertainty), ``H = Z^T Z``
and ``g = Z^T r~``, every cell the flights touch is estimated jointly,

    delta^ = S^-1 g,      S = H + lambda_0 I  (+ lambda_s D^T D)

``lambda_0`` pulls every correction towards zero with the weight of ``ridge`` slices of
information (slices at full weight: interpolation weight 1 times the table's typical factor,
its information-weighted RMS over the flights, so that a rate derivative, whose factor is a
non-dimensional rate of about 0.01, is held to the same standard as a table without one;
1e-4: it only settles directions the data do not see at all, a trend along a short
axis or two cells always seen in the same proportion, at zero instead of along a trend); ``D``
(second differences between touched cells along each axis, ``smoothness``) is off by default:
it carries corrections across cells, which biases those next to a sharp change, and the
intervals below do not hold that bias. Estimating every touched cell keeps the thinly touched
ones from biasing their neighbours (tying them to zero makes a well-observed neighbour take
their share of the residual), but only well-observed ones are ever applied:

Which cells change
    A cell is *observed* when the slices nearer it than any other corner give it
    ``min_information`` slices' worth of information at full weight
    (``5 / median(sigma)^2`` times the table's typical factor squared):
    a slice's weight on a distant corner is small, and a small systematic error of its record
    divided by that weight is a large correction the slices at the cell do not show. It is
    *determined* when, besides, its own correction makes at least ``min_resolution`` of its
    estimate (diagonal of the resolution matrix ``S^-1 H``), its estimate responds to a
    correction of 1 everywhere by 1 within 10 % (row sum of ``S^-1 H``: the pull towards zero
    has not shrunk it), and it does not move (by more than two sigma or a fifth of itself) when
    the cells outside the support are tied to their neighbours instead of left free (a cell that
    moves was held up by a see-saw with cells the flights barely see, not by its own data).
    Cells that are not determined keep their values exactly. A determined cell changes only
    when its correction is significant *and* precise, ``|delta^| >= z* sigma`` with ``sigma``
    from coloured residuals (below) and by default ``z*`` the larger of :data:`MIN_Z` = 6 (the
    95 % interval within a third of the correction: a change to a database is a measurement,
    not a detection) and the Bonferroni bound for a family-wise false-change probability of
    ``significance`` = 5 % over the determined cells (``Phi^-1(1 - 0.05 / (2 m))``, 4.1 for
    1000 cells), so that flights that show no model error change no cell with 95 % probability;
    and only when its largest effect on the coefficient (the correction times the largest
    design value of a slice at the cell) reaches the accuracy of flight-extracted coefficients
    (:data:`~highalpha.correlation.attribution.ACCURACY_FLOOR`; a share of it,
    :data:`~highalpha.correlation.attribution.FOLLOWS_FLOOR`, for a correction whose effect
    averages out over the cell's slices, a control's or a rate's increment): a difference the
    extraction cannot vouch for is not a model error, however many slices see it.
    ``z_threshold`` and ``min_change`` override them.

Uncertainty
    The covariance of the estimate is the sandwich ``S^-1 M S^-1`` with Morelli and Klein's
    middle term from the autocorrelation of the residuals after the fit
    (:mod:`highalpha.correlation.colour`); ``sigma_white`` is the usual
    ``rho_0 S^-1 H S^-1`` (residuals taken as white, scaled by their fitted variance). The
    stated sigmas only weight the slices: the scale comes from the residuals, so records from
    ideal sensors (stated sigma 0) fit too, with unit weights.

Tables are multilinear, so the corrected model stays continuous. The result is an
:class:`~highalpha.database.edits.Edit` to review before applying; its ``cells`` list every
changed cell with its correction, sigma and information.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy import sparse
from scipy.stats import norm

from highalpha.aero.buildup import Component
from highalpha.aero.model import AeroModel
from highalpha.correlation.attribution import (
    ACCURACY_FLOOR,
    FOLLOWS_FLOOR,
    structural_mask,
)
from highalpha.correlation.colour import (
    MAX_LAG_S,
    coloured_middle,
    projection_lags,
    residual_autocorrelation,
)
from highalpha.database.edits import Edit, EditError
from highalpha.jsonvalue import JsonValue

#: Two-sided normal quantile of a 95 % interval.
Z95 = float(norm.isf(0.025))
#: A cell changes only when its correction is at least this many sigma (its 95 % interval is
#: then within a third of it): a change to a database is a measurement, not a detection.
MIN_Z = 6.0
#: Weight of the ties of cells outside the support to their neighbours, in slices' worth.
TIE_WEIGHT = 10.0


class FitError(ValueError):
    """A correction fit cannot run: unknown table, no excitation, no data."""


@dataclass
class TableFit:
    """The fitted correction of one table (arrays of the table's shape).

    Attributes
    ----------
    delta
        The correction applied: the estimate where the cell changed, 0 elsewhere.
    estimate
        The joint estimate of every cell the data touch (0 where untouched).
    sigma, sigma_white
        1-sigma of the estimate from coloured residuals, and as if they were white (NaN where
        untouched).
    information
        Diagonal of ``A^T W A`` (``1 / sigma^2`` units; times the median stated variance it is
        in slices' worth at full weight).
    resolution
        Diagonal of ``S^-1 H`` (0 where untouched).
    determined, changed
        Cells the flights determine; cells changed (determined and significant).
    """

    table: str
    coefficient: str
    axes: tuple[tuple[str, np.ndarray], ...]
    delta: np.ndarray
    estimate: np.ndarray
    sigma: np.ndarray
    sigma_white: np.ndarray
    information: np.ndarray
    resolution: np.ndarray
    determined: np.ndarray
    changed: np.ndarray
    summary: dict[str, JsonValue] = field(default_factory=dict)

    @property
    def observed(self) -> np.ndarray:
        """Cells the flights determine (see :attr:`determined`)."""
        return self.determined

    def interval(self, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the ``level`` interval of :attr:`estimate` (coloured)."""
        z = float(norm.isf((1.0 - level) / 2.0))
        return self.estimate - z * self.sigma, self.estimate + z * self.sigma

    def cell_at(self, index: tuple[int, ...]) -> dict[str, float]:
        """Breakpoint values of a cell, by variable."""
        return {name: float(values[i]) for (name, values), i in zip(self.axes, index, strict=True)}

    def cells(self, which: str = "changed") -> list[dict[str, JsonValue]]:
        """Every ``changed`` (or ``determined``) cell: where, correction, sigma, information."""
        mask = self.changed if which == "changed" else self.determined
        scale = float(self.summary.get("median_sigma", 1.0)) ** 2
        out = []
        for index in zip(*np.nonzero(mask), strict=True):
            estimate, sigma = float(self.estimate[index]), float(self.sigma[index])
            out.append(
                {
                    "at": self.cell_at(tuple(int(i) for i in index)),
                    "correction": float(self.delta[index]) if which == "changed" else estimate,
                    "sigma": sigma,
                    "sigma_white": float(self.sigma_white[index]),
                    "interval95": [estimate - Z95 * sigma, estimate + Z95 * sigma],
                    "information_slices": float(self.information[index] * scale),
                    "resolution": float(self.resolution[index]),
                }
            )
        return out

    def largest(self) -> dict[str, JsonValue] | None:
        """The largest change: where and how much (None when nothing changed)."""
        if not self.changed.any():
            return None
        index = np.unravel_index(int(np.argmax(np.abs(self.delta))), self.delta.shape)
        return {
            "at": self.cell_at(tuple(int(i) for i in index)),
            "correction": float(self.delta[index]),
            "sigma": float(self.sigma[index]),
        }

    def acts_on(self, model: AeroModel, slices: Mapping[str, ArrayLike]) -> np.ndarray:
        """Per slice, the share of its interpolation weight on changed cells (the smallest
        over the components using the table): 1 where the correction acts on every corner."""
        inputs = {k: np.asarray(slices[k], float) for k in model.inputs if k in slices}
        variables = model.variables(**inputs)
        table = model.database.tables[self.table]
        out = np.ones(np.shape(variables["alpha"]))
        for spec in model.compiled.components:
            if spec.table != self.table:
                continue
            terms = model.component_terms(spec.key, variables)
            index, weights = table.corner_weights(*terms["args"])
            share = (weights * self.changed.ravel()[index]).sum(axis=1)
            out = np.minimum(out, share.reshape(out.shape))
        return out

    def edit(self, reason: str = "", flights: Sequence[str] = ()) -> Edit:
        """The correction as a reviewable ``add_table`` edit (with every changed cell)."""
        return Edit(
            "add_table",
            self.table,
            value=self.delta.tolist(),
            reason=reason or f"fitted from {self.summary.get('slices', 0)} flight slices",
            flights=tuple(flights),
            cells=tuple(
                {k: v for k, v in cell.items() if k in ("at", "correction", "sigma")}
                | {"information_slices": cell["information_slices"]}
                for cell in self.cells()
            ),
        )

    def report(self) -> dict[str, JsonValue]:
        """Cells determined and changed, the largest change, the residual colour."""
        determined = self.determined
        return {
            "table": self.table,
            "coefficient": self.coefficient,
            "cells": int(determined.size),
            "observed_cells": int(determined.sum()),
            "determined_cells": int(determined.sum()),
            "changed_cells": int(self.changed.sum()),
            "max_abs_delta": float(np.max(np.abs(self.delta))) if self.delta.size else 0.0,
            "largest": self.largest(),
            "median_sigma_determined": float(np.nanmedian(self.sigma[determined]))
            if determined.any()
            else None,
            **self.summary,
        }


def _second_differences(
    shape: tuple[int, ...], solved: np.ndarray, count: int
) -> sparse.csr_matrix:
    """Second differences along every axis of a grid, for triplets of solved cells only.

    ``solved`` maps a flat cell to its unknown (-1 for cells that are not unknowns).
    """
    size = int(np.prod(shape))
    index = np.arange(size).reshape(shape)
    blocks = []
    for axis in range(len(shape)):
        if shape[axis] < 3:
            continue
        moved = np.moveaxis(index, axis, 0)
        triplets = np.stack([moved[:-2], moved[1:-1], moved[2:]], axis=-1).reshape(-1, 3)
        unknowns = solved[triplets]
        keep = np.all(unknowns >= 0, axis=1)
        if keep.any():
            blocks.append(unknowns[keep])
    if not blocks:
        return sparse.csr_matrix((0, count))
    triplets = np.concatenate(blocks)
    rows = np.repeat(np.arange(triplets.shape[0]), 3)
    values = np.tile([1.0, -2.0, 1.0], triplets.shape[0])
    return sparse.csr_matrix((values, (rows, triplets.ravel())), shape=(triplets.shape[0], count))


def _ties(
    shape: tuple[int, ...], solved: np.ndarray, supported: np.ndarray, count: int
) -> sparse.csr_matrix:
    """First differences between neighbouring unknowns of a grid where one of the two is
    outside the support (``solved``: the unknown of each flat cell, -1 for none)."""
    size = int(np.prod(shape))
    index = np.arange(size).reshape(shape)
    pairs = []
    for axis in range(len(shape)):
        moved = np.moveaxis(index, axis, 0)
        pair = np.stack([moved[:-1], moved[1:]], axis=-1).reshape(-1, 2)
        keep = np.all(solved[pair] >= 0, axis=1) & ~np.all(supported[pair], axis=1)
        if keep.any():
            pairs.append(solved[pair[keep]])
    if not pairs:
        return sparse.csr_matrix((0, count))
    pair = np.concatenate(pairs)
    rows = np.repeat(np.arange(pair.shape[0]), 2)
    values = np.tile([1.0, -1.0], pair.shape[0])
    return sparse.csr_matrix((values, (rows, pair.ravel())), shape=(pair.shape[0], count))


@dataclass
class _Chunk:
    """One record's rows for one coefficient: cell indices, design values, residual, sigma."""

    index: np.ndarray  # (n, m) flat cell index in the coefficient's cell vector
    value: np.ndarray  # (n, m) design values a_i (0 where the slice is left out)
    weight: np.ndarray  # (n, m) interpolation weights of the design values (no factor)
    nearest: np.ndarray  # (n, m) the corner nearest the slice (its largest weight)
    residual: np.ndarray  # (n,) NaN where left out
    sigma: np.ndarray  # (n,) stated sigma (NaN where left out)
    dt: float


def _table_specs(model: AeroModel, tables: Sequence[str]) -> dict[str, list[Component]]:
    specs = {}
    for name in tables:
        if name not in model.database.tables:
            raise FitError(f"model {model.name} has no table {name!r}")
        users = [c for c in model.compiled.components if c.table == name]
        if not users:
            raise FitError(f"table {name!r} is not used by a component of the build-up")
        coefficients = {c.coefficient for c in users}
        if len(coefficients) > 1:
            raise FitError(f"table {name!r} feeds several coefficients {sorted(coefficients)}")
        specs[name] = users
    return specs


def _chunks(
    model: AeroModel,
    slices: Iterable[Mapping[str, ArrayLike]],
    specs: Mapping[str, list[Component]],
    by_coefficient: Mapping[str, list[str]],
    offsets: Mapping[str, int],
) -> dict[str, list[_Chunk]]:
    """Every record's design rows, per coefficient (kept for the residual pass)."""
    out: dict[str, list[_Chunk]] = {c: [] for c in by_coefficient}
    for chunk in slices:
        inputs = {k: np.asarray(chunk[k], float) for k in model.inputs if k in chunk}
        valid = np.asarray(chunk["valid"], bool) if "valid" in chunk else None
        variables = model.variables(**inputs)
        time = np.asarray(chunk["time"], float) if "time" in chunk else None
        steps = np.diff(time) if time is not None and time.size > 1 else np.zeros(0)
        dt = float(np.median(steps)) if steps.size and np.median(steps) > 0 else 0.02
        for coefficient, names in by_coefficient.items():
            key = f"residual.{coefficient}"
            if key not in chunk:
                raise FitError(f"the slices have no {key} column")
            residual = np.asarray(chunk[key], float)
            sigma = np.asarray(chunk.get(f"sigma.{coefficient}", np.zeros_like(residual)), float)
            use = np.isfinite(residual)
            if valid is not None:
                use &= valid
            columns, values, weights_used, nearest = [], [], [], []
            for name in names:
                table = model.database.tables[name]
                # cells zero across a whole axis (a control table at zero deflection, a rotary
                # table at zero rate) are the structure of the data: never corrected
                free = structural_mask(table).ravel() > 0
                for spec in specs[name]:
                    terms = model.component_terms(spec.key, variables)
                    index, weights = table.corner_weights(*terms["args"])
                    weights = np.where(free[index], weights, 0.0)
                    factor = np.broadcast_to(terms["factor"], residual.shape)
                    columns.append(index + offsets[name])
                    values.append(weights * factor[:, None])
                    weights_used.append(weights)
                    top = weights.max(axis=1, keepdims=True)
                    nearest.append((weights >= top) & (top > 0))
            index = np.concatenate(columns, axis=1)
            value = np.concatenate(values, axis=1)
            use &= np.all(np.isfinite(value), axis=1)
            value = np.where(use[:, None], value, 0.0)
            weight = np.where(value != 0.0, np.concatenate(weights_used, axis=1), 0.0)
            out[coefficient].append(
                _Chunk(
                    index.astype(np.int64),
                    value,
                    weight,
                    np.concatenate(nearest, axis=1),
                    np.where(use, residual, np.nan),
                    np.where(use, sigma, np.nan),
                    dt,
                )
            )
    return out


def _weights(chunks: Sequence[_Chunk]) -> tuple[list[np.ndarray], float]:
    """Sigma per slice used for weighting (stated; zero ones take the smallest stated) and the
    median of them."""
    stated = np.concatenate([c.sigma for c in chunks]) if chunks else np.zeros(0)
    positive = stated[np.isfinite(stated) & (stated > 0)]
    floor = float(positive.min()) if positive.size else 1.0
    used = [np.where(np.isfinite(c.sigma) & (c.sigma > 0), c.sigma, floor) for c in chunks]
    every = np.concatenate([u[np.isfinite(c.residual)] for u, c in zip(used, chunks, strict=True)])
    return used, float(np.median(every)) if every.size else 1.0


def fit_corrections(
    model: AeroModel,
    slices: Iterable[Mapping[str, ArrayLike]],
    tables: Sequence[str],
    smoothness: float = 0.0,
    *,
    min_information: float = 5.0,
    ridge: float = 1e-4,
    min_resolution: float = 0.5,
    significance: float = 0.05,
    z_threshold: float | None = None,
    min_change: float | None = None,
    max_lag_s: float = MAX_LAG_S,
) -> dict[str, TableFit]:
    """Fit corrections of ``tables`` to the residuals of many slices (e.g. Overdrive output).

    Parameters
    ----------
    model
        The model the residuals were computed against.
    slices
        Chunks (one per record, in time order), each a mapping with the model inputs
        (``alpha``, ``beta``, ...), ``residual.<C>`` (flight minus model), optionally
        ``sigma.<C>``, ``time`` and ``valid``. A pandas DataFrame works.
    tables
        Tables to correct; tables of the same coefficient are fitted jointly.
    smoothness
        Weight of the second-difference penalty relative to the mean information per touched
        cell (0, the default: no smoothing).
    min_information
        Information a cell needs to be observed, in slices' worth at full weight.
    ridge
        Weight of the pull towards zero, in slices' worth at full weight
        (``ridge / median(sigma)^2``).
    min_resolution
        Share of its own estimate a determined cell's correction must make.
    significance
        Family-wise probability of changing a cell where the flights show no error (Bonferroni
        over the determined cells); ignored when ``z_threshold`` is given.
    z_threshold
        Keep a correction when ``|delta| >= z_threshold * sigma`` (0: every determined cell).
    min_change
        Smallest effect on the coefficient a change may have (default: the coefficient's
        :data:`~highalpha.correlation.attribution.ACCURACY_FLOOR`; 0: none).
    max_lag_s
        Longest lag of the residual autocorrelation (s).
    """
    specs = _table_specs(model, tables)
    by_coefficient: dict[str, list[str]] = {}
    for name, users in specs.items():
        by_coefficient.setdefault(users[0].coefficient, []).append(name)
    sizes = {name: model.database.tables[name].values.size for name in tables}
    offsets = {}
    for names in by_coefficient.values():
        start = 0
        for name in names:
            offsets[name] = start
            start += sizes[name]
    rows = _chunks(model, slices, specs, by_coefficient, offsets)
    fits: dict[str, TableFit] = {}
    for coefficient, names in by_coefficient.items():
        total = sum(sizes[n] for n in names)
        solution = _solve(
            rows[coefficient],
            total,
            coefficient,
            smoothness=smoothness,
            ridge=ridge,
            min_resolution=min_resolution,
            min_information=min_information,
            significance=significance,
            z_threshold=z_threshold,
            min_change=min_change,
            max_lag_s=max_lag_s,
            shapes=[(offsets[n], model.database.tables[n].shape) for n in names],
        )
        for name in names:
            table = model.database.tables[name]
            block = slice(offsets[name], offsets[name] + sizes[name])
            arrays = {k: v[block].reshape(table.shape) for k, v in solution["arrays"].items()}
            fits[name] = TableFit(
                table=name,
                coefficient=coefficient,
                axes=tuple((a.variable, a.values.copy()) for a in table.axes),
                summary=dict(solution["summary"]),
                **arrays,
            )
    return fits


def _solve(
    chunks: list[_Chunk],
    total: int,
    coefficient: str,
    *,
    smoothness: float,
    ridge: float,
    min_resolution: float,
    min_information: float,
    significance: float,
    z_threshold: float | None,
    min_change: float | None,
    max_lag_s: float,
    shapes: Sequence[tuple[int, tuple[int, ...]]],
) -> dict[str, JsonValue]:
    """The joint fit of one coefficient's cells (see the module docstring)."""
    slices = int(sum(np.isfinite(c.residual).sum() for c in chunks))
    if slices == 0:
        raise FitError(f"no valid slices with residual.{coefficient}")
    sigmas, sigma_typical = _weights(chunks)
    # whitened rows and the cells they touch
    information = np.zeros(total)
    near = np.zeros(total)  # information of the slices nearer the cell than any other corner
    reach = np.zeros(total)  # largest |a| of a slice at the cell: its change's largest effect
    moments = np.zeros((3, total))  # count, sum a, sum a^2 of the slices at the cell
    squares = np.zeros((2, total))  # sum a^2, sum w^2 (w: interpolation weight) at the cell
    for chunk, sigma in zip(chunks, sigmas, strict=True):
        z = chunk.value / sigma[:, None]
        z[~np.isfinite(z)] = 0.0
        flat = chunk.index.ravel()
        np.add.at(information, flat, (z * z).ravel())
        np.add.at(near, flat, np.where(chunk.nearest, z * z, 0.0).ravel())
        np.maximum.at(reach, flat, np.abs(chunk.value).ravel())
        at = chunk.value.ravel() != 0.0
        np.add.at(moments[0], flat[at], 1.0)
        np.add.at(moments[1], flat[at], chunk.value.ravel()[at])
        np.add.at(moments[2], flat[at], chunk.value.ravel()[at] ** 2)
        np.add.at(squares[0], flat, (chunk.value * chunk.value).ravel())
        np.add.at(squares[1], flat, (chunk.weight * chunk.weight).ravel())
    # A slice's worth at full weight is interpolation weight 1 times the table's typical factor
    # (its information-weighted RMS over the flights): a rate derivative's factor (a
    # non-dimensional rate, ~0.01) would otherwise make its cells need 1e4 times the slices
    # of a table without one to be observed, and the pull towards zero 1e4 times stronger.
    unit = np.ones(total)
    for offset, shape in shapes:
        block = slice(offset, offset + int(np.prod(shape)))
        weights = float(squares[1, block].sum())
        if weights > 0 and squares[0, block].sum() > 0:
            unit[block] = float(squares[0, block].sum()) / weights
    touched = information > 1e-12 * max(float(information.max()), 1e-300)
    if not touched.any():
        raise FitError(f"the flights touch no free cell of the tables of {coefficient}")
    supported = near * sigma_typical**2 >= min_information * unit
    unknown = np.full(total, -1, dtype=np.int64)
    unknown[touched] = np.arange(int(touched.sum()))
    p = int(touched.sum())
    hessian = np.zeros((p, p))
    gradient = np.zeros(p)
    whitened_rows = []
    for chunk, sigma in zip(chunks, sigmas, strict=True):
        use = np.isfinite(chunk.residual)
        z = np.where(use[:, None], chunk.value / sigma[:, None], 0.0)
        r = np.where(use, chunk.residual / sigma, 0.0)
        index = unknown[chunk.index]
        index = np.where(z != 0.0, index, -1)
        whitened_rows.append((index, z, r, use, chunk.nearest))
        n, m = index.shape
        flat = index.ravel()
        keep = flat >= 0
        design = sparse.csr_matrix(
            (z.ravel()[keep], (np.repeat(np.arange(n), m)[keep], flat[keep])), shape=(n, p)
        )
        hessian += (design.T @ design).toarray()
        gradient += design.T @ r
    penalty = sparse.csr_matrix((p, p))
    for offset, shape in shapes:
        size = int(np.prod(shape))
        block = unknown[offset : offset + size]
        curvature = _second_differences(shape, block, p)
        if curvature.shape[0]:
            penalty = penalty + curvature.T @ curvature
    diagonal = np.diag(hessian)
    lambda_s = smoothness * float(diagonal.mean())
    smooth = hessian + lambda_s * penalty.toarray()
    pull = ridge * unit[touched] / sigma_typical**2
    inverse = np.linalg.inv(smooth + np.diag(pull))
    estimate = inverse @ gradient
    # residuals after the fit, whitened, for their autocorrelation
    residuals = []
    chi2_before = 0.0
    for index, z, r, use, _ in whitened_rows:
        predicted = np.where(index >= 0, z * estimate[np.maximum(index, 0)], 0.0).sum(axis=1)
        residuals.append(np.where(use, r - predicted, np.nan))
        chi2_before += float(np.sum(r[use] ** 2))
    dt = float(np.median([c.dt for c in chunks]))
    whitened = [(i, z) for i, z, *_ in whitened_rows]
    projection = projection_lags(whitened, inverse, dt, max_lag_s)
    autocorrelation = residual_autocorrelation(residuals, dt, max_lag_s, projection)
    middle = coloured_middle(whitened, p, autocorrelation)
    covariance = inverse @ middle @ inverse
    white = autocorrelation.rho[0] * (inverse @ hessian @ inverse)
    sigma = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    sigma_white = np.sqrt(np.clip(np.diag(white), 0.0, None))
    # own share: the part of a cell's estimate its own correction makes (the rest comes from
    # its neighbours through the smoothing); response to a correction of 1 everywhere (the
    # smoothing keeps constants, the pull towards zero does not): 1 where the data set it
    resolution = np.einsum("ij,ji->i", inverse, hessian)
    constant = inverse @ hessian.sum(axis=1)
    # determined: observed, set by its own data, unshrunk, and independent of what the cells
    # the flights barely see are taken to be (free, or pulled towards zero)
    # The same fit with each cell outside the support tied to its neighbours (it carries what
    # they carry, no trend of its own): a cell whose estimate moves is held up by a see-saw
    # with cells the flights barely see (a distant slice's small weight on them turns a small
    # systematic error of its record into large, opposite corrections), not by its own data.
    tied = smooth.copy()
    for offset, shape in shapes:
        size = int(np.prod(shape))
        ties = _ties(shape, unknown[offset : offset + size], supported[offset : offset + size], p)
        if ties.shape[0]:
            weight = TIE_WEIGHT * float(unit[offset]) / sigma_typical**2
            tied += weight * (ties.T @ ties).toarray()
    tied_estimate = np.linalg.solve(tied + np.diag(pull), gradient)
    consistent = np.abs(tied_estimate - estimate) <= np.maximum(2.0 * sigma, 0.2 * np.abs(estimate))
    determined = (
        supported[touched]
        & (resolution >= min_resolution)
        & (np.abs(constant - 1.0) <= 0.1)
        & consistent
    )
    count = int(determined.sum())
    if z_threshold is None:
        z_threshold = max(MIN_Z, float(norm.isf(significance / (2.0 * max(count, 1)))))
    floor = ACCURACY_FLOOR.get(coefficient, 0.0) if min_change is None else float(min_change)
    # a change whose effect averages out over the cell's slices (a control's or a rate's
    # increment) is no offset of the extraction: the lower floor of errors that follow one
    offset = np.abs(moments[1]) / np.sqrt(np.maximum(moments[0] * moments[2], 1e-300))
    floors = floor * (FOLLOWS_FLOOR + (1.0 - FOLLOWS_FLOOR) * np.clip(offset, 0.0, 1.0))
    changed = (
        determined
        & (np.abs(estimate) >= z_threshold * sigma)
        & (sigma > 0)
        & (np.abs(estimate) * reach[touched] >= floors[touched])
    )
    applied = np.where(changed, estimate, 0.0)

    def full(values: np.ndarray, fill: float) -> np.ndarray:
        out = np.full(total, fill)
        out[touched] = values
        return out

    chi2_after = 0.0
    for index, z, r, use, _ in whitened_rows:
        predicted = np.where(index >= 0, z * applied[np.maximum(index, 0)], 0.0).sum(axis=1)
        chi2_after += float(np.sum((r - predicted)[use] ** 2))
    return {
        "arrays": {
            "delta": full(applied, 0.0),
            "estimate": full(estimate, 0.0),
            "sigma": full(sigma, np.nan),
            "sigma_white": full(sigma_white, np.nan),
            "information": np.where(touched, information, 0.0),
            "resolution": full(resolution, 0.0),
            "determined": full(determined.astype(float), 0.0) > 0.5,
            "changed": full(changed.astype(float), 0.0) > 0.5,
        },
        "summary": {
            "slices": slices,
            "median_sigma": sigma_typical,
            "z_threshold": float(z_threshold),
            "min_change": floor,
            "colour": autocorrelation.to_dict(),
            "weighted_rms_before": float(np.sqrt(chi2_before / slices)),
            "weighted_rms_after": float(np.sqrt(chi2_after / slices)),
        },
    }


def fit_edits(
    fits: Mapping[str, TableFit], reason: str = "", flights: Sequence[str] = ()
) -> list[Edit]:
    """The fits as edits (one ``add_table`` per table)."""
    if not fits:
        raise EditError("no fits to turn into edits")
    return [fit.edit(reason, flights) for fit in fits.values()]
