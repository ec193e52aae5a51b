"""Which model component, and where in the envelope, explains a flight-minus-model residual.

Overdrive evaluates the model on the recorded states, so a residual at a slice is a local model
error. For each coefficient this module answers "CZ is 0.25 too large between 25 and 50 deg
alpha, and it is the basic normal-force table":

1. **Where**: residuals are binned in alpha and beta; a bin is significant when its mean differs
   from zero by more than three standard errors *and* more than a floor (the extraction
   uncertainty, so noise alone does not make a finding). Adjacent significant alpha bins with a
   residual of the same sign form the worst region.
2. **Which component**: a local error in component j's table shows in the coefficient as
   ``delta_j(alpha, sign of beta) * s_j`` where ``s_j`` is the component's *sensitivity*: its
   factor times the interpolation weight of the table's non-structural cells (cells that are
   zero across a whole axis, like a control table at zero deflection or a rotary table at zero
   rate, are the structure of the data and not free to change). Each component is fitted to the
   residual with hat functions of alpha (on the component's own alpha breakpoints) for each sign
   of beta; components are ranked by the share of the residual they explain, adjusted for the
   number of parameters, and discounted when the correction they would need is larger than the
   whole range of their table's values (a weakly excited term can fit anything with a large
   enough change, but such a change is not a plausible explanation).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from highalpha.aero.model import AeroModel
from highalpha.database import Database
from highalpha.tables import Table

ALPHA_BIN_WIDTH = 5.0
BETA_BIN_EDGES = (-30.0, -10.0, -4.0, 0.0, 4.0, 10.0, 30.0)  # split at 0: asymmetries
BETA_EDGES = np.array(BETA_BIN_EDGES)
MOMENT_COEFFICIENTS = ("Cl", "Cm", "Cn")
#: Residuals smaller than these are not findings, whatever the statistics (forces, moments).
ABSOLUTE_FLOOR = {"force": 5e-3, "moment": 5e-4}
#: The accuracy of flight-extracted coefficients beyond their noise, per coefficient: a model
#: error (or a correction's effect) smaller than this is not a finding, however significant.
ACCURACY_FLOOR = {"CX": 5e-3, "CY": 5e-3, "CZ": 5e-3, "Cl": 2e-4, "Cm": 2e-3, "Cn": 1e-3}


def _structural_mask(table: Table) -> np.ndarray:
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
    cached = getattr(model, "_sensitivity_model", None)
    if cached is not None:
        return cached
    tables = {
        name: table.replace(values=_structural_mask(table))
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
    model._sensitivity_model = result  # type: ignore[attr-defined]
    return result


@dataclass
class ComponentFit:
    """How well one component's table correction explains a residual."""

    component: str
    explained: float  # adjusted share of the residual's sum of squares, discounted, 0..1
    parameters: int
    correction: dict[str, Any] = field(default_factory=dict)  # side -> {alpha: fitted delta}
    plausibility: float = 1.0  # table value range / largest correction, at most 1
    standard_error: dict[str, Any] = field(default_factory=dict)  # side -> {alpha: 1 sigma}

    def main_correction(self) -> dict[str, Any]:
        """Where the fitted table correction is at least half its largest value, and its size.

        Only corrections at least three standard errors from zero count (all of them if none
        is): a barely excited breakpoint can take a large, meaningless value.
        """
        entries = [
            (side, a, d) for side, values in self.correction.items() for a, d in values.items()
        ]
        significant = [
            (side, a, d)
            for side, a, d in entries
            if abs(d) >= 3.0 * self.standard_error.get(side, {}).get(a, 0.0)
        ]
        entries = significant or entries
        if not entries:
            return {}
        largest = max(abs(d) for _, _, d in entries)
        sign = np.sign(max(entries, key=lambda e: abs(e[2]))[2])
        main = [
            (side, a, d) for side, a, d in entries if abs(d) >= 0.5 * largest and np.sign(d) == sign
        ]
        sides = sorted({side for side, _, _ in main})
        return {
            "alpha": (min(a for _, a, _ in main), max(a for _, a, _ in main)),
            "beta_side": sides[0] if len(sides) == 1 else "both",
            "delta": float(np.mean([d for _, _, d in main])),
        }


@dataclass
class Finding:
    """The attribution of one coefficient's residual in one record or campaign."""

    coefficient: str
    rms: float
    bias: float
    significant: bool
    floor: float
    worst_region: dict[str, Any] | None
    ranking: list[ComponentFit]
    bins: list[dict[str, Any]]

    @property
    def top_component(self) -> str | None:
        """The component that best explains the residual (None without a finding)."""
        return self.ranking[0].component if self.significant and self.ranking else None

    def sentence(self) -> str:
        """The finding as a sentence an engineer would write."""
        if not self.significant:
            return f"{self.coefficient}: no significant residual (RMS {self.rms:.4f})"
        region = self.worst_region or {}
        size = -region.get("mean_residual", 0.0)
        direction = "too large" if size > 0 else "too small"
        beta = region.get("beta")
        beta_text = f", beta {beta[0]:g}..{beta[1]:g} deg" if beta else ""
        alpha = region.get("alpha", (np.nan, np.nan))
        top = self.ranking[0]
        text = (
            f"{self.coefficient} of the model is {abs(size):.3g} {direction} between alpha "
            f"{alpha[0]:g} and {alpha[1]:g} deg{beta_text}; best explained by "
            f"{self.coefficient}.{top.component} ({top.explained:.0%} of the residual)"
        )
        main = top.main_correction()
        if main:
            side = "" if main["beta_side"] == "both" else f" for {main['beta_side']}"
            text += (
                f": its table needs {main['delta']:+.3g} at alpha {main['alpha'][0]:g}.."
                f"{main['alpha'][1]:g} deg{side}"
            )
        return text

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly summary."""
        return {
            "rms": self.rms,
            "bias": self.bias,
            "significant": self.significant,
            "top_component": self.top_component,
            "worst_region": self.worst_region,
            "ranking": [
                {"component": f.component, "explained": f.explained} for f in self.ranking[:5]
            ],
            "table_correction": self.ranking[0].main_correction() if self.significant else {},
            "finding": self.sentence(),
        }


ALPHA_BIN_EDGES = np.arange(-80.0, 90.0 + ALPHA_BIN_WIDTH, ALPHA_BIN_WIDTH)
_N_ALPHA_BINS, _N_BETA_BINS = ALPHA_BIN_EDGES.size - 1, len(BETA_BIN_EDGES) - 1


def _bins(stats: np.ndarray, floor: float) -> list[dict[str, Any]]:
    """Bins from accumulated (count, sum r, sum r^2, sum sigma^2) per alpha/beta bin."""
    bins = []
    for index in np.flatnonzero(stats[0] >= 5):
        n, total, squares, variance = stats[:, index]
        mean = total / n
        scatter = np.sqrt(max(squares / n - mean * mean, 0.0) * n / max(n - 1, 1))
        # Standard error from the scatter or the extraction uncertainty, whichever is larger;
        # slices within a differentiation window are correlated, so count about n/10 samples.
        spread = max(scatter, np.sqrt(variance / n))
        error = spread / np.sqrt(max(n / 10.0, 1.0))
        a, b = divmod(int(index), _N_BETA_BINS)
        bins.append(
            {
                "alpha": (float(ALPHA_BIN_EDGES[a]), float(ALPHA_BIN_EDGES[a + 1])),
                "beta": (BETA_BIN_EDGES[b], BETA_BIN_EDGES[b + 1]),
                "n": int(n),
                "mean_residual": float(mean),
                "standard_error": float(error),
                "significant": bool(abs(mean) > max(3.0 * error, floor)),
            }
        )
    return bins


def _worst_region(bins: list[dict[str, Any]]) -> dict[str, Any] | None:
    significant = [b for b in bins if b["significant"]]
    if not significant:
        return None
    worst = max(significant, key=lambda b: abs(b["mean_residual"]) * np.sqrt(b["n"]))
    sign = np.sign(worst["mean_residual"])
    same = [b for b in significant if np.sign(b["mean_residual"]) == sign]
    # Grow the alpha range through adjacent significant bins of the same sign.
    alpha_low, alpha_high = worst["alpha"]
    changed = True
    while changed:
        changed = False
        for b in same:
            if b["alpha"][1] == alpha_low or b["alpha"][0] == alpha_high:
                alpha_low, alpha_high = (
                    min(alpha_low, b["alpha"][0]),
                    max(alpha_high, b["alpha"][1]),
                )
                changed = True
                same = [x for x in same if x is not b]
                break
    members = [
        b
        for b in significant
        if np.sign(b["mean_residual"]) == sign
        and b["alpha"][0] >= alpha_low
        and b["alpha"][1] <= alpha_high
    ]
    beta_low = min(b["beta"][0] for b in members)
    beta_high = max(b["beta"][1] for b in members)
    n = sum(b["n"] for b in members)
    mean = sum(b["mean_residual"] * b["n"] for b in members) / n
    region: dict[str, Any] = {"alpha": (alpha_low, alpha_high), "mean_residual": mean, "n": n}
    all_beta = (BETA_BIN_EDGES[0], BETA_BIN_EDGES[-1])
    if (beta_low, beta_high) != all_beta:
        region["beta"] = (beta_low, beta_high)
    return region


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

    def fit(self, total: float, n: int) -> ComponentFit | None:
        used = np.flatnonzero(np.diag(self.gram) > 1e-18 * max(np.diag(self.gram).max(), 1e-300))
        if used.size == 0 or total <= 0:
            return None
        gram = self.gram[np.ix_(used, used)]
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
        variance = max(ssr, 0.0) / max(n - used.size, 1)  # of one residual, unweighted fit
        errors = np.sqrt(variance * np.clip(np.diag(inverse), 0.0, None)) / scale
        correction: dict[str, Any] = {}
        standard_error: dict[str, Any] = {}
        for column, value, error in zip(used, coefficients, errors, strict=True):
            j, side = divmod(int(column), 2)
            label = "beta>=0" if side else "beta<0"
            correction.setdefault(label, {})[float(self.breakpoints[j])] = float(value)
            standard_error.setdefault(label, {})[float(self.breakpoints[j])] = float(error)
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
):
    """One chunk: bin statistics, then each component's normal equations.

    Loops run component by component over contiguous rows of ``matrix``, and each distinct
    alpha breakpoint set is located once per slice.
    """
    n = residual.shape[0]
    n_beta = BETA_EDGES.shape[0] - 1
    use = np.empty(n, np.bool_)
    side = np.empty(n, np.int64)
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
        stats[0, index] += 1.0
        stats[1, index] += r
        stats[2, index] += r * r
        stats[3, index] += s * s
        sums[0] += 1.0
        sums[1] += r
        sums[2] += r * r
        side[k] = 1 if b >= 0.0 else 0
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
            cell = 0
            for m in range(first + 1, first + length - 1):
                if bp[m] <= a:
                    cell += 1
            left = bp[first + cell]
            cells[which, k] = cell
            fractions[which, k] = min(max((a - left) / (bp[first + cell + 1] - left), 0.0), 1.0)
    for j in range(rows.shape[0]):
        row = matrix[rows[j]]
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


class Attribution:
    """Accumulates one coefficient's residual statistics over chunks of slices.

    ``add`` (or ``add_matrix``, without copies) takes a chunk: residual, sigma, alpha, beta
    and every component's sensitivity; ``finding`` gives the :class:`Finding` for everything
    added so far. Memory does not grow with the number of slices.
    """

    def __init__(self, coefficient: str, model: AeroModel) -> None:
        self.coefficient = coefficient
        kind = "moment" if coefficient in MOMENT_COEFFICIENTS else "force"
        self.floor = ABSOLUTE_FLOOR[kind]
        self.stats = np.zeros((4, _N_ALPHA_BINS * _N_BETA_BINS))
        self.sums = np.zeros(3)  # count, sum r, sum r^2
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
        self.grams = np.zeros((len(sets), width, width))
        self.moments = np.zeros((len(sets), width))
        self.n_model_components = len(model.component_keys)

    @property
    def n(self) -> int:
        """Slices added (valid ones)."""
        return int(self.sums[0])

    def add_matrix(self, residual, sigma, alpha, beta, matrix: np.ndarray) -> None:
        """Add a chunk whose sensitivities are the rows of ``matrix`` in model component order.

        ``matrix`` is what the sensitivity model writes (n_components x n); no copy is made.
        """
        arrays = [np.ascontiguousarray(x, dtype=float) for x in (residual, sigma, alpha, beta)]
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
        )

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
            return Finding(self.coefficient, np.nan, np.nan, False, self.floor, None, [], [])
        bins = _bins(self.stats, self.floor)
        region = _worst_region(bins)
        total = float(self.sums[2])
        ranking = []
        for j, key in enumerate(self.keys):
            accumulator = self.components[key]
            size = 2 * accumulator.breakpoints.size
            accumulator.gram = self.grams[j, :size, :size].copy()
            accumulator.moment = self.moments[j, :size].copy()
            fit = accumulator.fit(total, self.n)
            if fit is not None:
                ranking.append(fit)
        ranking.sort(key=lambda f: f.explained, reverse=True)
        return Finding(
            coefficient=self.coefficient,
            rms=float(np.sqrt(total / self.n)),
            bias=float(self.sums[1] / self.n),
            significant=region is not None,
            floor=self.floor,
            worst_region=region,
            ranking=ranking,
            bins=bins,
        )
