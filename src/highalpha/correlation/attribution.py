"""Which model component, and where in the envelope, explains a flight-minus-model residual.

Overdrive evaluates the model on the recorded states, so a residual at a slice is a local model
error. For each coefficient this module answers "between alpha 25 and 50 deg the model's CZ is
0.25 too negative (its normal force too large), and it is the basic normal-force table":

1. **Where**: residuals are binned in alpha (5 deg) and beta; a bin is significant when its
   mean differs from zero by more than ``z*`` standard errors *and* more than the accuracy of
   flight-extracted coefficients (:data:`ACCURACY_FLOOR`, so that neither noise nor the
   extraction's own systematic errors make a finding). ``z*`` is 3, or the Bonferroni bound for
   a family-wise false-finding probability of 5 % over the bins tested when that is larger. The
   standard errors come from coloured residuals: the autocorrelation of the residual about its
   bin means, pooled over bins, over pairs of slices in the same bin (Morelli and Klein; see
   :mod:`highalpha.correlation.colour`). Every set of connected significant bins of one sign
   (neighbours in alpha or in beta) is a **region**, reported with its mean residual and the
   95 % interval of it.
2. **Which component**, region by region: a local error in component j's table shows in the
   coefficient as ``delta_j * s_j`` where ``s_j`` is the component's *sensitivity*: its factor
   times the interpolation weight of the table's non-structural cells (cells that are zero
   across a whole axis, like a control table at zero deflection or a rotary table at zero rate,
   are the structure of the data and not free to change). Over a region each component's
   constant correction ``c_j = sum(s_j r) / sum(s_j^2)`` explains ``sum(s_j r)^2 / sum(s_j^2)``
   of the region's sum of squares; components are ranked by that share, discounted when the
   correction they would need is larger than the whole range of their table's values (a weakly
   excited term can fit anything with a large enough change, but such a change is not a
   plausible explanation). Components whose sensitivities correlate at least 0.9 over the
   region and explain within 5 % of the best are one **ambiguous group**: the flights cannot
   tell them apart. The correction the best one needs, and where, comes from its fit over the
   whole record with hat functions of alpha (on its own alpha breakpoints) for each sign of
   beta, taken over the region's alpha range and side.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import norm

from highalpha.aero.model import AeroModel
from highalpha.correlation.colour import lag_weights
from highalpha.correlation.findings import (
    AMBIGUOUS_CORRELATION,
    AMBIGUOUS_SHARE,
    ComponentFit,
    Finding,
    Region,
    RegionFit,
)
from highalpha.database import Database
from highalpha.jsonvalue import JsonValue
from highalpha.tables import Table

ALPHA_BIN_WIDTH = 5.0
BETA_BIN_EDGES = (-30.0, -10.0, -4.0, 0.0, 4.0, 10.0, 30.0)  # split at 0: asymmetries
BETA_EDGES = np.array(BETA_BIN_EDGES)
MOMENT_COEFFICIENTS = ("Cl", "Cm", "Cn")
#: Residuals smaller than these are not findings, whatever the statistics (forces, moments).
ABSOLUTE_FLOOR = {"force": 5e-3, "moment": 5e-4}
#: An error that follows a control or a rate (zero on average) is a finding from this share of
#: the accuracy floor: the extraction's systematic errors are mostly offsets of the flight
#: condition (on flights without model error, a tenth as many bins show one that follows a
#: component as show an offset, with no floor at all).
FOLLOWS_FLOOR = 0.5
#: The accuracy of flight-extracted coefficients beyond their noise, per coefficient: a model
#: error (or a correction's effect) smaller than this is not a finding, however significant.
ACCURACY_FLOOR = {"CX": 1e-2, "CY": 1e-2, "CZ": 1e-2, "Cl": 5e-4, "Cm": 3e-3, "Cn": 2.5e-3}


def structural_mask(table: Table) -> np.ndarray:
    """1 for cells free to change, 0 for cells zero across a whole breakpoint hyperplane."""
    mask = np.ones(table.shape)
    for axis in range(table.ndim):
        moved = np.moveaxis(table.values, axis, 0)
        for index in range(moved.shape[0]):
            if np.all(moved[index] == 0.0):
                view = np.moveaxis(mask, axis, 0)
                view[index] = 0.0
    return mask


def sensitivity_model(model: AeroModel) -> AeroModel:
    """The model with every table replaced by its mask of free cells (see module docstring).

    Its components are the sensitivities ``s_j``: factor times interpolation weight of the
    free cells.
    """
    cached = model.derived.get("sensitivity")
    if isinstance(cached, AeroModel):
        return cached
    tables = {
        name: table.replace(values=structural_mask(table))
        for name, table in model.database.tables.items()
    }
    database = Database(
        name=model.database.name,
        version=f"{model.database.version}-sensitivity",
        description="masks of free cells, for attribution",
        tables=tables,
        buildup=model.database.buildup,
    )
    result = AeroModel(database)
    model.derived["sensitivity"] = result
    return result


ALPHA_BIN_EDGES = np.arange(-80.0, 90.0 + ALPHA_BIN_WIDTH, ALPHA_BIN_WIDTH)
_N_ALPHA_BINS, _N_BETA_BINS = ALPHA_BIN_EDGES.size - 1, len(BETA_BIN_EDGES) - 1
#: Lags (samples) of the within-bin residual autocorrelation: 1 s at the usual 50 Hz.
LAGS = 50
#: Bins need this many slices to be judged.
MIN_BIN_SLICES = 5


def _bin_threshold(tested: int, significance: float = 0.05) -> float:
    """Standard errors a bin's mean must differ from zero by: 3, or the Bonferroni bound for a
    family-wise false-finding probability of ``significance`` over the bins tested."""
    return max(3.0, float(norm.isf(significance / (2.0 * max(tested, 1)))))


def _pooled_autocorrelation(stats: np.ndarray, lagged: np.ndarray) -> tuple[np.ndarray, int]:
    """Autocovariance of the residual about its bin means, pooled over bins (lag 0..LAGS)."""
    n = stats[0]
    mean = np.divide(stats[1], n, out=np.zeros_like(n), where=n > 0)
    products, sums, counts = lagged
    numerator = (products - mean[:, None] * sums + mean[:, None] ** 2 * counts).sum(axis=0)
    pairs = counts.sum(axis=0)
    rho = np.divide(numerator, pairs, out=np.zeros_like(numerator), where=pairs > 0)
    return rho, int(pairs[0])


def _regions(bins: list[dict[str, JsonValue]]) -> list[list[dict[str, JsonValue]]]:
    """Connected significant bins of one sign (neighbours in alpha or in beta)."""
    significant = {b["index"]: b for b in bins if b["significant"]}
    seen: set[tuple[int, int]] = set()
    groups = []
    for start in significant:
        if start in seen:
            continue
        sign = significant[start]["sign"]
        stack, members = [start], []
        seen.add(start)
        while stack:
            a, b = stack.pop()
            members.append(significant[(a, b)])
            for near in ((a - 1, b), (a + 1, b), (a, b - 1), (a, b + 1)):
                if near in significant and near not in seen and significant[near]["sign"] == sign:
                    seen.add(near)
                    stack.append(near)
        groups.append(members)
    return sorted(
        groups,
        key=lambda g: (
            -abs(sum(b["mean_residual"] * b["n"] for b in g)) / np.sqrt(sum(b["n"] for b in g))
        ),
    )


class _ComponentAccumulator:
    """Normal equations of one component's table-correction fit, summed chunk by chunk.

    The columns are hat functions of alpha on the component's alpha breakpoints, one set per
    sign of beta, times the component's sensitivity: each slice touches two alpha hats of one
    side, so :func:`_accumulate_chunk` adds to the Gram matrix in O(n), never forming the
    n x k design matrix.
    """

    def __init__(self, name: str, alpha_breakpoints: np.ndarray, value_range: float) -> None:
        self.name = name
        self.breakpoints = np.asarray(alpha_breakpoints, float)
        self.value_range = value_range
        k = 2 * self.breakpoints.size
        self.gram = np.zeros((k, k))
        self.moment = np.zeros(k)

    def fit(self, total: float, n: int, colour: float = 1.0) -> ComponentFit | None:
        """The fit; ``colour`` scales the white standard errors' variance (at least 1)."""
        diagonal = np.diag(self.gram)
        used = np.flatnonzero(diagonal > 1e-18 * max(diagonal.max(), 1e-300))
        if used.size == 0 or total <= 0:
            return None
        gram = self.gram[used[:, None], used]
        moment = self.moment[used]
        # Light ridge regularisation on scaled columns: a barely excited column cannot claim
        # a large correction by itself.
        scale = np.sqrt(np.diag(gram))
        scaled = gram / np.outer(scale, scale) + 1e-6 * np.eye(used.size)
        inverse = np.linalg.inv(scaled)
        coefficients = inverse @ (moment / scale) / scale
        ssr = total - 2.0 * coefficients @ moment + coefficients @ gram @ coefficients
        explained = 1.0 - max(ssr, 0.0) / total
        adjusted = 1.0 - (1.0 - explained) * (n - 1) / max(n - used.size - 1, 1)
        variance = max(ssr, 0.0) / max(n - used.size, 1) * max(colour, 1.0)
        errors = np.sqrt(variance * np.clip(np.diag(inverse), 0.0, None)) / scale
        correction: dict[str, dict[float, float]] = {}
        standard_error: dict[str, dict[float, float]] = {}
        side = used % 2  # column 2 j + side: breakpoint j, beta < 0 (0) or beta >= 0 (1)
        for first in (side[0], 1 - side[0]):  # the side of the first used column first
            on = side == first
            if on.any():
                label = "beta>=0" if first else "beta<0"
                at = self.breakpoints[used[on] // 2].tolist()
                correction[label] = dict(zip(at, coefficients[on].tolist(), strict=True))
                standard_error[label] = dict(zip(at, errors[on].tolist(), strict=True))
        largest = float(np.max(np.abs(coefficients)))
        plausibility = min(1.0, self.value_range / largest) if largest > 0 else 1.0
        return ComponentFit(
            self.name,
            float(adjusted) * plausibility,
            int(used.size),
            correction,
            plausibility,
            standard_error,
        )


@numba.njit(cache=True, nogil=True)  # coefficients accumulate in parallel threads
def _accumulate_chunk(
    residual,
    sigma,
    alpha,
    beta,
    matrix,
    rows,
    bp,
    bp_start,
    bp_length,
    bp_set,
    stats,
    grams,
    moments,
    sums,
    lagged,
    cross,
    region_moments,
    sensitivity_lags,
    sensitivity_sums,
    lag_rows,
):
    """One chunk: bin statistics and their lagged products, each component's normal equations
    (hat functions of alpha), and per bin the components' cross products and lagged products.

    Loops run component by component over contiguous rows of ``matrix``, and each distinct
    alpha breakpoint set is located once per slice. Every sum takes its terms in slice order
    (the same bits whatever the loop structure): a slice whose next ``LAGS`` slices stay in
    its bin takes its lagged products without a bin test per lag (a loop the compiler turns
    into vector instructions), and a non-finite sensitivity enters as a zero, which leaves a
    sum that starts at +0 unchanged (no sum here can become -0). Components whose
    ``lag_rows`` entry is False leave their lagged products to the caller.
    """
    n = residual.shape[0]
    n_beta = BETA_EDGES.shape[0] - 1
    use = np.empty(n, np.bool_)
    side = np.empty(n, np.int64)
    where = np.full(n, -1, np.int64)
    for k in range(n):
        r, a, b = residual[k], alpha[k], beta[k]
        use[k] = np.isfinite(r) and np.isfinite(a) and np.isfinite(b)
        if not use[k]:
            continue
        s = sigma[k] if np.isfinite(sigma[k]) else 0.0
        ia = int((a - ALPHA_BIN_EDGES[0]) // ALPHA_BIN_WIDTH)
        ia = min(max(ia, 0), ALPHA_BIN_EDGES.shape[0] - 2)
        ib = 0
        for edge in range(1, n_beta):
            if b >= BETA_EDGES[edge]:
                ib = edge
        index = ia * n_beta + ib
        where[k] = index
        stats[0, index] += 1.0
        stats[1, index] += r
        stats[2, index] += r * r
        stats[3, index] += s * s
        sums[0] += 1.0
        sums[1] += r
        sums[2] += r * r
        side[k] = 1 if b >= 0.0 else 0
    n_lags = lagged.shape[2]
    # run[k]: consecutive slices from k on in k's bin (k included)
    run = np.zeros(n, np.int64)
    for k in range(n - 1, -1, -1):
        if where[k] < 0:
            continue
        run[k] = 1 + run[k + 1] if k + 1 < n and where[k + 1] == where[k] else 1
    for k in range(n):
        index = where[k]
        if index < 0:
            continue
        span = min(n_lags, n - k)
        r = residual[k]
        if run[k] >= span:
            products, sums_of, counts = lagged[0, index], lagged[1, index], lagged[2, index]
            later = residual[k : k + span]
            for lag in range(span):
                products[lag] += r * later[lag]
                sums_of[lag] += r + later[lag]
                counts[lag] += 1.0
            continue
        for lag in range(span):
            if where[k + lag] != index:
                continue
            lagged[0, index, lag] += r * residual[k + lag]
            lagged[1, index, lag] += r + residual[k + lag]
            lagged[2, index, lag] += 1.0
    n_sets = bp_set.max() + 1 if bp_set.shape[0] else 0
    cells = np.zeros((n_sets, n), np.int64)
    fractions = np.zeros((n_sets, n))
    for j in range(rows.shape[0]):
        which = bp_set[j]
        if j > 0 and bp_set[:j].max() >= which:
            continue  # this set is located already
        first, length = bp_start[j], bp_length[j]
        for k in range(n):
            if not use[k]:
                continue
            a = alpha[k]
            # the number of inner breakpoints at or below a (breakpoints strictly increase)
            low, high = first + 1, first + length - 1
            while low < high:
                middle = (low + high) // 2
                if bp[middle] <= a:
                    low = middle + 1
                else:
                    high = middle
            cell = low - first - 1
            left = bp[first + cell]
            cells[which, k] = cell
            fractions[which, k] = min(max((a - left) / (bp[first + cell + 1] - left), 0.0), 1.0)
    m_components = rows.shape[0]
    # the coefficient's sensitivities, non-finite ones as zeros
    finite = np.empty((m_components, n))
    for i in range(m_components):
        source = matrix[rows[i]]
        target = finite[i]
        for k in range(n):
            h = source[k]
            target[k] = h if np.isfinite(h) else 0.0
    for j in range(m_components):
        row = matrix[rows[j]]
        later_row = finite[j]
        cell_row = cells[bp_set[j]]
        fraction_row = fractions[bp_set[j]]
        gram = grams[j]
        moment = moments[j]
        for k in range(n):
            g = row[k]
            if not use[k] or g == 0.0 or not np.isfinite(g):
                continue
            c0 = 2 * cell_row[k] + side[k]
            c1 = c0 + 2
            t = fraction_row[k]
            v0 = (1.0 - t) * g
            v1 = t * g
            r = residual[k]
            moment[c0] += v0 * r
            moment[c1] += v1 * r
            gram[c0, c0] += v0 * v0
            gram[c1, c1] += v1 * v1
            gram[c0, c1] += v0 * v1
            gram[c1, c0] += v0 * v1
            index = where[k]
            region_moments[index, j] += g * r
            sensitivity_sums[index, j] += g
            # the upper triangle only: the lower one is the same sums (below)
            for i in range(j, m_components):
                cross[index, j, i] += g * finite[i, k]
            if not lag_rows[j]:
                continue
            span = min(n_lags, n - k)
            if run[k] >= LAGS + 1 and n_lags == LAGS + 1:  # a known trip count: unrolled
                for lag in range(LAGS + 1):
                    sensitivity_lags[index, j, lag] += g * later_row[k + lag]
            elif run[k] >= span:
                for lag in range(span):
                    sensitivity_lags[index, j, lag] += g * later_row[k + lag]
            else:
                for lag in range(span):
                    if where[k + lag] == index:
                        sensitivity_lags[index, j, lag] += g * later_row[k + lag]
    for index in range(cross.shape[0]):
        for j in range(m_components):
            for i in range(j + 1, m_components):
                cross[index, i, j] = cross[index, j, i]


def _read_only(values: ArrayLike) -> NDArray[np.float64]:
    """A contiguous float view that cannot be written: the kernel then has one signature
    (numba compiles once per signature) whether a caller passes its own arrays or a data
    frame's read-only columns."""
    view = np.ascontiguousarray(values, dtype=float).view()
    view.flags.writeable = False
    return view


#: The sums an :class:`Attribution` accumulates (all zero until slices are added).
_SUMS = (
    "sums",
    "stats",
    "lagged",
    "grams",
    "moments",
    "cross",
    "region_moments",
    "sensitivity_lags",
    "sensitivity_sums",
)


@dataclass(frozen=True)
class AttributionSums:
    """The sums of an :class:`Attribution` (:meth:`Attribution.partial`), sparse: the
    positions of the non-zero entries in the accumulators laid end to end (in the order of
    ``shapes``), and their values (a record visits a few bins and alpha cells, so these are a
    small part of the accumulators, and one pair of arrays is merged in one operation)."""

    coefficient: str
    shapes: tuple[tuple[int, ...], ...]
    positions: NDArray[np.int64]
    values: NDArray[np.float64]


class Attribution:
    """Accumulates one coefficient's residual statistics over chunks of slices.

    ``add`` (or ``add_matrix``, without copies) takes a chunk in time order: residual, sigma,
    alpha, beta and every component's sensitivity; ``finding`` gives the :class:`Finding` for
    everything added so far. Memory does not grow with the number of slices.
    """

    def __init__(self, coefficient: str, model: AeroModel) -> None:
        self.coefficient = coefficient
        self.floor = ACCURACY_FLOOR.get(coefficient, ABSOLUTE_FLOOR["force"])
        n_bins = _N_ALPHA_BINS * _N_BETA_BINS
        self.components: dict[str, _ComponentAccumulator] = {}
        for spec in model.compiled.components:
            if spec.coefficient != coefficient or spec.table is None:
                continue
            table = model.database.tables[spec.table]
            if table.variables[0] == "alpha":
                breakpoints = table.axes[0].values
            else:
                breakpoints = np.array([-80.0, 90.0])
            value_range = float(np.ptp(table.values)) or 1.0
            self.components[spec.key] = _ComponentAccumulator(spec.name, breakpoints, value_range)
        self.keys = list(self.components)
        self.model_rows = np.array(
            [model.component_keys.index(k) for k in self.keys], dtype=np.int64
        )
        sets = [self.components[k].breakpoints for k in self.keys]
        self.bp = np.concatenate(sets) if sets else np.zeros(2)
        self.bp_length = np.array([b.size for b in sets], dtype=np.int64)
        self.bp_start = np.concatenate([[0], np.cumsum(self.bp_length)[:-1]]).astype(np.int64)
        distinct: dict[bytes, int] = {}  # most components share the alpha breakpoint set
        self.bp_set = np.array(
            [distinct.setdefault(b.tobytes(), len(distinct)) for b in sets], dtype=np.int64
        )
        width = 2 * int(self.bp_length.max()) if sets else 2
        m = len(sets)
        shapes = {
            "sums": (3,),  # count, sum r, sum r^2
            "stats": (4, n_bins),
            "lagged": (3, n_bins, LAGS + 1),
            "grams": (m, width, width),
            "moments": (m, width),
            "cross": (n_bins, m, m),
            "region_moments": (n_bins, m),
            "sensitivity_lags": (n_bins, m, LAGS + 1),
            "sensitivity_sums": (n_bins, m),
        }
        self.shapes = tuple(shapes[name] for name in _SUMS)
        # every accumulator a view of one buffer: a record's sums are found and merged at once
        self.buffer = np.zeros(sum(math.prod(shape) for shape in self.shapes))
        start = 0
        for name, shape in zip(_SUMS, self.shapes, strict=True):
            size = math.prod(shape)
            setattr(self, name, self.buffer[start : start + size].reshape(shape))
            start += size
        self.n_model_components = len(model.component_keys)

    @property
    def n(self) -> int:
        """Slices added (valid ones)."""
        return int(self.sums[0])

    def add_matrix(
        self,
        residual,
        sigma,
        alpha,
        beta,
        matrix: np.ndarray,
        lag_rows: np.ndarray | None = None,
    ) -> None:
        """Add a chunk whose sensitivities are the rows of ``matrix`` in model component order.

        ``matrix`` is what the sensitivity model writes (n_components x n); no copy is made.
        ``lag_rows`` (bool, one per component of :attr:`keys`; default all): the components
        whose lagged products are accumulated here; the others' are left unchanged, for the
        caller to set with :meth:`copy_lags` from an attribution that accumulated the same.
        """
        arrays = [_read_only(x) for x in (residual, sigma, alpha, beta)]
        if lag_rows is None:
            lag_rows = np.ones(len(self.keys), np.bool_)
        _accumulate_chunk(
            *arrays,
            matrix,
            self.model_rows,
            self.bp,
            self.bp_start,
            self.bp_length,
            self.bp_set,
            self.stats,
            self.grams,
            self.moments,
            self.sums,
            self.lagged,
            self.cross,
            self.region_moments,
            self.sensitivity_lags,
            self.sensitivity_sums,
            np.asarray(lag_rows, np.bool_),
        )

    def partial(self) -> AttributionSums:
        """Everything added so far, as sums another attribution can :meth:`merge`."""
        where = np.flatnonzero(self.buffer)
        return AttributionSums(self.coefficient, self.shapes, where, self.buffer[where])

    def merge(self, other: AttributionSums) -> None:
        """Add another attribution's sums (of the same coefficient and model) to these.

        No sum spans two chunks (a lag pairs slices of one chunk), so merging the records'
        sums equals adding their slices, up to the order of the additions; merged in a fixed
        order, the result is the same bits wherever the records were processed.
        """
        if other.coefficient != self.coefficient or other.shapes != self.shapes:
            raise ValueError(
                f"sums of {other.coefficient} cannot be merged into an attribution of "
                f"{self.coefficient} (another coefficient or model)"
            )
        self.buffer[other.positions] += other.values  # positions are distinct

    def copy_lags(self, component: int, source: Attribution, source_component: int) -> None:
        """Set one component's lagged sensitivity products to those of another attribution's.

        For a component skipped by :meth:`add_matrix` (``lag_rows``) whose sensitivity and
        valid slices were, in every chunk so far, those of ``source_component`` of ``source``:
        its sums would be the same numbers.
        """
        self.sensitivity_lags[:, component, :] = source.sensitivity_lags[:, source_component, :]

    def add(self, residual, sigma, alpha, beta, sensitivities: Mapping[str, np.ndarray]) -> None:
        """Add a chunk of slices (NaN residuals or states are left out)."""
        n = np.size(residual)
        matrix = np.zeros((self.n_model_components, n))
        for key, row in zip(self.keys, self.model_rows, strict=True):
            if key in sensitivities:
                matrix[row] = np.broadcast_to(np.asarray(sensitivities[key], float), (n,))
        self.add_matrix(residual, sigma, alpha, beta, matrix)

    def finding(self) -> Finding:
        """The attribution of everything added so far."""
        if self.n == 0:
            return Finding(self.coefficient, np.nan, np.nan, self.floor, [], [], [])
        rho, pairs = _pooled_autocorrelation(self.stats, self.lagged)
        weights = lag_weights(rho, pairs)
        factor = float((weights[0] + 2.0 * weights[1:].sum()) / rho[0]) if rho[0] > 0 else 1.0
        tested = int(np.count_nonzero(self.stats[0] >= MIN_BIN_SLICES)) * (1 + len(self.keys))
        threshold = _bin_threshold(tested)
        bins = self._bins(weights, threshold)
        total = float(self.sums[2])
        ranking = []
        for j, key in enumerate(self.keys):
            accumulator = self.components[key]
            size = 2 * accumulator.breakpoints.size
            accumulator.gram = self.grams[j, :size, :size].copy()
            accumulator.moment = self.moments[j, :size].copy()
            fit = accumulator.fit(total, self.n, factor)
            if fit is not None:
                ranking.append(fit)
        ranking.sort(key=lambda f: f.explained, reverse=True)
        hats = {f.component: f for f in ranking}
        regions = [self._region(members, rho, weights, hats) for members in _regions(bins)]
        return Finding(
            coefficient=self.coefficient,
            rms=float(np.sqrt(total / self.n)),
            bias=float(self.sums[1] / self.n),
            floor=self.floor,
            regions=regions,
            ranking=ranking,
            bins=[{k: v for k, v in b.items() if k not in ("index", "sign")} for b in bins],
            colour={
                "lag_s_samples": int(weights.size - 1),
                "variance_factor": factor,
                "bin_threshold": threshold,
            },
        )

    def _bins(self, weights: np.ndarray, threshold: float) -> list[dict[str, JsonValue]]:
        """Bins of at least :data:`MIN_BIN_SLICES` slices: the mean residual and each
        component's constant correction, with coloured standard errors and their tests."""
        normalised = weights / weights[0] if weights[0] > 0 else np.ones(1)
        floor = self.floor
        lags = normalised.size
        index = np.flatnonzero(self.stats[0] >= MIN_BIN_SLICES)
        n, total, squares, variance = self.stats[:, index]
        mean = total / n
        scatter = np.maximum(squares / n - mean * mean, 0.0) * n / np.maximum(n - 1, 1)
        # per-slice variance: the scatter about the bin mean or the extraction's stated
        # uncertainty, whichever is larger; correlated slices (the pooled autocorrelation over
        # pairs within the bin) make a mean's variance larger or smaller than n of them
        spread = np.maximum(scatter, variance / n)
        factor = np.maximum(1.0, n + 2.0 * (self.lagged[2, index, 1:lags] @ normalised[1:]))
        # the extraction's systematic errors are no noise: a third of the accuracy floor is
        # counted as their 1-sigma (so that a bin needs more than the floor and its noise)
        error = np.hypot(np.sqrt(spread * factor) / n, floor / 3.0)
        offset = np.abs(mean) > np.maximum(threshold * error, floor)
        # a component's constant correction over a bin: an error that follows a control or a
        # rate (zero on average) shows there and not in the mean (bins x components)
        q = np.diagonal(self.cross[index], axis1=1, axis2=2)
        lagged = self.sensitivity_lags[index]
        middle = lagged[..., 0] + 2.0 * (lagged[..., 1:lags] @ normalised[1:])
        with np.errstate(divide="ignore", invalid="ignore"):  # q = 0: no sensitivity
            correction = self.region_moments[index] / q
            rms = np.sqrt(q / n[:, None])  # the sensitivity's RMS over the bin
            # the floor (and the systematic term) of an offset for a sensitivity that does not
            # average out, the lower one of errors that follow a control or a rate
            share = np.minimum(np.abs(self.sensitivity_sums[index]) / n[:, None] / rms, 1.0)
            own = floor * (FOLLOWS_FLOOR + (1.0 - FOLLOWS_FLOOR) * share)
            noise = np.sqrt(spread[:, None] * np.maximum(middle, lagged[..., 0] / n[:, None]))
            effect_error = np.hypot(noise / q * rms, share * floor / 3.0)
            effect = np.abs(correction) * rms
            z = effect / effect_error
        follows = (q > 0) & (effect > own) & (z > threshold)
        # the first of equal ones (a model without components: none)
        best = (
            np.argmax(np.where(follows, z, -np.inf), axis=1)
            if follows.size
            else np.zeros(index.size, np.int64)
        )
        bins = []
        for k, flat in enumerate(index.tolist()):
            a, b = divmod(flat, _N_BETA_BINS)
            j = int(best[k]) if follows[k].any() else None
            signed = mean[k] if offset[k] else 0.0 if j is None else correction[k, j]
            bins.append(
                {
                    "index": (a, b),
                    "alpha": (float(ALPHA_BIN_EDGES[a]), float(ALPHA_BIN_EDGES[a + 1])),
                    "beta": (BETA_BIN_EDGES[b], BETA_BIN_EDGES[b + 1]),
                    "n": int(n[k]),
                    "mean_residual": float(mean[k]),
                    "standard_error": float(error[k]),
                    "offset": bool(offset[k]),
                    "follows": None if j is None else self.components[self.keys[j]].name,
                    "significant": bool(offset[k]) or j is not None,
                    "sign": float(np.sign(signed)),
                }
            )
        return bins

    def _region(self, members, rho, weights, hats) -> Region:
        """One region: statistics, each component's constant correction, ambiguous group."""
        index = np.array([b["index"][0] * _N_BETA_BINS + b["index"][1] for b in members])
        n = sum(b["n"] for b in members)
        mean = sum(b["mean_residual"] * b["n"] for b in members) / n
        error = float(np.sqrt(sum((b["standard_error"] * b["n"]) ** 2 for b in members)) / n)
        alpha = (min(b["alpha"][0] for b in members), max(b["alpha"][1] for b in members))
        beta = (min(b["beta"][0] for b in members), max(b["beta"][1] for b in members))
        squares = float(self.stats[2, index].sum())
        noise = max(float(rho[0]), float(self.stats[3, index].sum() / n))
        normalised = weights / weights[0] if weights[0] > 0 else np.ones(1)
        cross = self.cross[index].sum(axis=0)
        moments = self.region_moments[index].sum(axis=0)
        lags = self.sensitivity_lags[index].sum(axis=0)
        fits, used = [], []
        for j, key in enumerate(self.keys):
            q = cross[j, j]
            if not q > 1e-12 * max(float(np.max(np.diag(cross))), 1e-300):
                continue
            correction = float(moments[j] / q)
            explained = float(moments[j] ** 2 / q / squares) if squares > 0 else 0.0
            middle = lags[j, 0] + 2.0 * float(normalised[1:] @ lags[j, 1 : normalised.size])
            sigma = float(np.sqrt(noise * max(middle, lags[j, 0] / max(n, 1))) / q)
            value_range = self.components[key].value_range
            plausibility = min(1.0, value_range / abs(correction)) if correction else 1.0
            fits.append(
                RegionFit(
                    self.components[key].name,
                    explained * plausibility,
                    correction,
                    sigma,
                    plausibility,
                )
            )
            used.append(j)
        order = np.argsort([-f.explained for f in fits], kind="stable")
        fits = [fits[k] for k in order]
        used = [used[k] for k in order]
        group, correlation, members_used = [], 1.0, []
        if fits:
            top = used[0]
            group, members_used = [fits[0].component], [top]
            for fit, j in zip(fits[1:], used[1:], strict=True):
                r = cross[top, j] / np.sqrt(cross[top, top] * cross[j, j])
                if abs(r) >= AMBIGUOUS_CORRELATION and fit.explained >= (
                    fits[0].explained - AMBIGUOUS_SHARE
                ):
                    group.append(fit.component)
                    members_used.append(j)
                    correlation = min(correlation, float(abs(r)))
        factor = float((weights[0] + 2.0 * weights[1:].sum()) / rho[0]) if rho[0] > 0 else 1.0
        sides: tuple[str, ...] = ()
        if beta[1] <= 0.0:
            sides = ("beta<0",)
        elif beta[0] >= 0.0:
            sides = ("beta>=0",)
        shape = {}
        if fits and fits[0].component in hats:
            shape = hats[fits[0].component].main_correction(alpha, sides)
        whole = (BETA_BIN_EDGES[0], BETA_BIN_EDGES[-1])
        return Region(
            kind="offset" if any(b["offset"] for b in members) else "follows",
            alpha=alpha,
            beta=None if beta == whole else beta,
            n=int(n),
            mean_residual=float(mean),
            standard_error=error,
            bins=len(members),
            ranking=fits,
            group=group,
            correlation=correlation,
            shape=shape,
            group_gram=cross[np.ix_(members_used, members_used)].tolist(),
            noise_variance=noise * max(factor, 1.0),
        )
