"""Fit corrections to table values from flight-minus-model residuals.

The model is linear in each table's values: a component is ``table(args) * factor`` and the
table's value at a slice is a weighted sum of its cell corners (:meth:`Table.corner_weights`).
So the residual of a coefficient over many slices and records is, to first order,
``r = A delta + noise`` with ``delta`` the corrections to the chosen tables' cells. The fit
minimises

    sum_k (r_k - (A delta)_k)^2 / sigma_k^2  +  lambda * |D delta|^2

where ``D`` takes second differences along each table axis (the correction stays smooth from
cell to cell) and ``lambda`` is set relative to the data's information. The system is solved
for every cell, so the smoothing carries the data's correction across thinly observed cells
(pinning the unobserved ones at zero during the solve biased the observed cells next to them:
on a 9-point campaign the worst well-observed CZ_basic cell was 18% off the truth that way, 9%
this way). Only cells the flights excite take the correction: a cell whose information (the
diagonal of ``A^T W A``) is below a threshold keeps its value (delta 0). Tables are multilinear,
so the corrected model stays continuous. Each fitted cell carries a 1-sigma uncertainty from the
posterior covariance. The result is an :class:`~highalpha.database.edits.Edit` to review before
applying.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import sparse

from highalpha.aero.model import AeroModel
from highalpha.database.edits import Edit, EditError


class FitError(ValueError):
    """A correction fit cannot run: unknown table, no excitation, no data."""


@dataclass
class TableFit:
    """The fitted correction of one table."""

    table: str
    coefficient: str
    delta: np.ndarray  # table shape; 0 where not observed
    sigma: np.ndarray  # table shape; NaN where not observed
    observed: np.ndarray  # table shape, bool
    information: np.ndarray  # table shape: diagonal of A^T W A
    summary: dict[str, Any] = field(default_factory=dict)

    def edit(self, reason: str = "", flights: Sequence[str] = ()) -> Edit:
        """The correction as a reviewable ``add_table`` edit."""
        return Edit(
            "add_table",
            self.table,
            value=self.delta.tolist(),
            reason=reason or f"fitted from {self.summary.get('slices', 0)} flight slices",
            flights=tuple(flights),
        )

    def report(self) -> dict[str, Any]:
        """Which cells were observed, how well, and how much the fit explains."""
        table_cells = int(self.observed.size)
        return {
            "table": self.table,
            "coefficient": self.coefficient,
            "cells": table_cells,
            "observed_cells": int(self.observed.sum()),
            "max_abs_delta": float(np.max(np.abs(self.delta))) if self.delta.size else 0.0,
            "median_sigma_observed": float(np.nanmedian(self.sigma[self.observed]))
            if self.observed.any()
            else None,
            **self.summary,
        }


def _second_differences(shape: tuple[int, ...]) -> sparse.csr_matrix:
    """Rows of second differences along every axis of a grid of ``shape``."""
    size = int(np.prod(shape))
    index = np.arange(size).reshape(shape)
    rows, columns, values = [], [], []
    count = 0
    for axis in range(len(shape)):
        if shape[axis] < 3:
            continue
        moved = np.moveaxis(index, axis, 0)
        for k in range(shape[axis] - 2):
            for j, weight in enumerate((1.0, -2.0, 1.0)):
                cells = moved[k + j].ravel()
                rows.append(count + np.arange(cells.size))
                columns.append(cells)
                values.append(np.full(cells.size, weight))
            count += moved[k].size
    if not rows:
        return sparse.csr_matrix((0, size))
    return sparse.csr_matrix(
        (np.concatenate(values), (np.concatenate(rows), np.concatenate(columns))),
        shape=(count, size),
    )


def fit_corrections(
    model: AeroModel,
    slices: Iterable[Mapping[str, Any]],
    tables: Sequence[str],
    smoothness: float = 1e-4,
    min_information: float = 0.1,
    well_observed: float = 50.0,
) -> dict[str, TableFit]:
    """Fit corrections of ``tables`` to the residuals of many slices (e.g. Overdrive output).

    Parameters
    ----------
    model
        The model the residuals were computed against.
    slices
        Chunks (e.g. one per record), each a mapping with the model inputs (``alpha``,
        ``beta``, ...), ``residual.<C>`` (flight minus model) and ``sigma.<C>`` for the
        coefficients of the chosen tables, and optionally ``valid``. A pandas DataFrame works.
    tables
        Tables to correct; tables of the same coefficient are fitted jointly.
    smoothness
        Weight of the second-difference penalty relative to the mean information per cell.
        On the bundled 24-point campaign 1e-4 (the default) leaves a Cl model error of 9e-5
        RMS at the flown states against 1.7e-4 with 1e-3 (smoothing blurs the mirrored
        rolling moment, which is rough in beta); below 1e-4 nothing improves.
    min_information
        A cell is observed (it takes the fitted correction) when its information reaches this
        many slices' worth at full weight (``sum (w factor)^2 / sigma^2 >= min_information /
        median(sigma)^2``); the smoothing sets the thinly observed ones. The default, a tenth
        of a slice, takes every cell the flights touch: on the 9-point campaign a threshold
        of one slice left corrected cells next to uncorrected ones inside the changed region
        (a 0.10 CZ residual at alpha 50..55 deg) and a model-error RMS of 0.013 in CZ against
        0.007 with the default.
    well_observed
        Cells with this much information are reported as well observed: there the fit is
        set by the data rather than by the smoothing. (The 1-sigma uncertainties are from
        the measurement noise; the smoothing's bias near sharp changes is not in them.)
    """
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
    normal = {
        c: np.zeros((sum(sizes[n] for n in names),) * 2) for c, names in by_coefficient.items()
    }
    rhs = {c: np.zeros(normal[c].shape[0]) for c in by_coefficient}
    totals = {c: [0.0, 0, []] for c in by_coefficient}  # sum r^2/s^2, n, sigmas

    for chunk in slices:
        inputs = {k: np.asarray(chunk[k], float) for k in model.inputs if k in chunk}
        valid = np.asarray(chunk["valid"], bool) if "valid" in chunk else None
        variables = model.variables(**inputs)
        for coefficient, names in by_coefficient.items():
            residual = np.asarray(chunk[f"residual.{coefficient}"], float)
            sigma = np.asarray(chunk[f"sigma.{coefficient}"], float)
            use = np.isfinite(residual) & np.isfinite(sigma) & (sigma > 0)
            if valid is not None:
                use &= valid
            if not use.any():
                continue
            weight = 1.0 / sigma[use] ** 2
            columns, values = [], []
            for name in names:
                table = model.database.tables[name]
                for spec in specs[name]:
                    terms = model.component_terms(spec.key, variables)
                    args = [np.asarray(a)[use] for a in terms["args"]]
                    index, w = table.corner_weights(*args)
                    columns.append(index + offsets[name])
                    values.append(w * terms["factor"][use][:, None])
            index = np.concatenate(columns, axis=1)
            value = np.concatenate(values, axis=1)
            r = residual[use]
            size = normal[coefficient].shape[0]
            rows = np.repeat(np.arange(r.size), index.shape[1])
            design = sparse.csr_matrix((value.ravel(), (rows, index.ravel())), shape=(r.size, size))
            weighted = sparse.diags(weight) @ design
            normal[coefficient] += (design.T @ weighted).toarray()
            rhs[coefficient] += weighted.T @ r
            totals[coefficient][0] += float(np.sum(r * r * weight))
            totals[coefficient][1] += int(r.size)
            totals[coefficient][2].append(sigma[use])

    fits: dict[str, TableFit] = {}
    for coefficient, names in by_coefficient.items():
        n_slices = totals[coefficient][1]
        if n_slices == 0:
            raise FitError(f"no valid slices with residual.{coefficient}")
        ata, atr = normal[coefficient], rhs[coefficient]
        sigma_typical = float(np.median(np.concatenate(totals[coefficient][2])))
        information = np.diag(ata)
        observed = information >= min_information / sigma_typical**2
        if not observed.any():
            raise FitError(f"the flights excite no cell of {names} enough to fit")
        penalty = np.zeros_like(ata)
        for name in names:
            shape = model.database.tables[name].shape
            curvature = _second_differences(shape)
            block = slice(offsets[name], offsets[name] + sizes[name])
            penalty[block, block] += (curvature.T @ curvature).toarray()
        scale = smoothness * float(information[observed].mean())
        # Solve for every cell, so the smoothing carries the data's correction across thinly
        # observed cells instead of tying them to zeros next door; then keep only the
        # observed cells (the rest of the table stays as it is).
        system = ata + scale * penalty + 1e-9 * scale * np.eye(ata.shape[0])
        covariance = np.linalg.inv(system)
        delta = np.where(observed, covariance @ atr, 0.0)
        sigma_delta = np.where(observed, np.sqrt(np.clip(np.diag(covariance), 0.0, None)), np.nan)
        chi2_before = totals[coefficient][0]
        chi2_after = chi2_before - 2 * delta @ atr + delta @ ata @ delta
        for name in names:
            block = slice(offsets[name], offsets[name] + sizes[name])
            shape = model.database.tables[name].shape
            fits[name] = TableFit(
                table=name,
                coefficient=coefficient,
                delta=delta[block].reshape(shape),
                sigma=sigma_delta[block].reshape(shape),
                observed=observed[block].reshape(shape),
                information=information[block].reshape(shape),
                summary={
                    "slices": n_slices,
                    "well_observed_cells": int(
                        np.sum(information[block] * sigma_typical**2 >= well_observed)
                    ),
                    "weighted_rms_before": float(np.sqrt(chi2_before / n_slices)),
                    "weighted_rms_after": float(np.sqrt(max(chi2_after, 0.0) / n_slices)),
                },
            )
    return fits


def fit_edits(
    fits: Mapping[str, TableFit], reason: str = "", flights: Sequence[str] = ()
) -> list[Edit]:
    """The fits as edits (one ``add_table`` per table)."""
    if not fits:
        raise EditError("no fits to turn into edits")
    return [fit.edit(reason, flights) for fit in fits.values()]
