"""What the attribution found, and how an engineer would say it.

A :class:`Finding` holds one coefficient's residual statistics and every significant
:class:`Region` of the alpha/beta plane (connected significant bins of one sign). Each region
carries its own explanation (:class:`RegionFit` per component: the constant correction of the
component's table over the region that removes most of the region's residual, with its 95 %
interval from coloured residuals), the group of components the flights cannot tell apart there
(sensitivities correlated at least :data:`AMBIGUOUS_CORRELATION`, explaining within
:data:`AMBIGUOUS_SHARE` of the best), and, once a design study has looked
(:func:`highalpha.synthetic.design.annotate_findings`), the library manoeuvre that would
separate them.

Wording names the physical direction of the model's error: residual = flight minus model, so a
positive CZ residual means the model's CZ is too negative, i.e. its normal force (-CZ) is too
large.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from highalpha.jsonvalue import JsonValue

__all__ = [
    "AMBIGUOUS_CORRELATION",
    "AMBIGUOUS_SHARE",
    "DIRECTIONS",
    "ComponentFit",
    "Finding",
    "Region",
    "RegionFit",
    "direction_text",
]

#: Components whose sensitivities over a region correlate at least this much ...
AMBIGUOUS_CORRELATION = 0.9
#: ... and that explain the region's residual within this share of the best one are reported
#: as one ambiguous group: the flights cannot tell them apart.
AMBIGUOUS_SHARE = 0.05
#: Coefficient -> (what its positive direction is, what the model has too much of when the
#: coefficient is too large, too small).
DIRECTIONS: dict[str, tuple[str, str, str]] = {
    "CX": ("forward", "its forward (X) force is {size} too large", "its drag-wise (-X) force is "
           "{size} too large"),
    "CY": ("right", "its side force to the right is {size} too large", "its side force to the "
           "left is {size} too large"),
    "CZ": ("down", "its normal force is {size} too small", "its normal force is {size} too "
           "large"),
    "Cl": ("right wing down", "its rolling moment is {size} too far right-wing-down", "its "
           "rolling moment is {size} too far left-wing-down"),
    "Cm": ("nose up", "its pitching moment is {size} too nose-up", "its pitching moment is "
           "{size} too nose-down"),
    "Cn": ("nose right", "its yawing moment is {size} too far nose-right", "its yawing moment "
           "is {size} too far nose-left"),
}  # fmt: skip


def direction_text(coefficient: str, model_error: float) -> str:
    """``"the model's CZ is 0.23 too negative: its normal force is 0.23 too large"``.

    ``model_error`` is model minus flight (minus the residual).
    """
    size = f"{abs(model_error):.3g}"
    sign = "positive" if model_error > 0 else "negative"
    text = f"the model's {coefficient} is {size} too {sign}"
    if coefficient in DIRECTIONS:
        _, larger, smaller = DIRECTIONS[coefficient]
        text += ": " + (larger if model_error > 0 else smaller).format(size=size)
    return text


@dataclass
class ComponentFit:
    """How well one component's table correction (hat functions of alpha for each sign of
    beta, fitted to the whole residual) explains it: the correction's shape in alpha."""

    component: str
    explained: float  # adjusted share of the residual's sum of squares, discounted, 0..1
    parameters: int
    correction: dict[str, dict[float, float]] = field(
        default_factory=dict
    )  # side -> {alpha: fitted delta}
    plausibility: float = 1.0  # table value range / largest correction, at most 1
    standard_error: dict[str, dict[float, float]] = field(
        default_factory=dict
    )  # side -> {alpha: 1 sigma}

    def main_correction(
        self, alpha_range: tuple[float, float] | None = None, sides: tuple[str, ...] = ()
    ) -> dict[str, JsonValue]:
        """Where the fitted table correction is at least half its largest value, and its size.

        Only corrections at least three standard errors from zero count (all of them if none
        is): a barely excited breakpoint can take a large, meaningless value. With
        ``alpha_range`` (and ``sides``), only the breakpoints of a region.
        """
        entries = [
            (side, a, d)
            for side, values in self.correction.items()
            for a, d in values.items()
            if (not sides or side in sides)
            and (alpha_range is None or alpha_range[0] <= a <= alpha_range[1])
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
        used = sorted({side for side, _, _ in main})
        errors = [self.standard_error.get(side, {}).get(a, np.nan) for side, a, _ in main]
        return {
            "alpha": (min(a for _, a, _ in main), max(a for _, a, _ in main)),
            "beta_side": used[0] if len(used) == 1 else "both",
            "delta": float(np.mean([d for _, _, d in main])),
            "sigma": float(np.sqrt(np.nanmean(np.square(errors)) / len(main))),
        }


@dataclass
class RegionFit:
    """One component as the explanation of one region's residual.

    ``correction`` is the constant change of the component's table over the region that
    removes most of the residual there, ``sigma`` its 1-sigma from coloured residuals;
    ``explained`` the share of the region's residual sum of squares it removes (discounted by
    ``plausibility`` when the change would exceed the table's whole range of values).
    """

    component: str
    explained: float
    correction: float
    sigma: float
    plausibility: float = 1.0

    @property
    def interval95(self) -> tuple[float, float]:
        """95 % interval of the correction."""
        return (self.correction - 1.96 * self.sigma, self.correction + 1.96 * self.sigma)


@dataclass
class Region:
    """A significant region of one coefficient's residual (connected bins of one sign).

    ``kind`` is ``"offset"`` when the residual's mean is significant there, ``"follows"`` when
    only a component's correction is (an error that follows a control or a rate, zero on
    average).
    """

    kind: str
    alpha: tuple[float, float]
    beta: tuple[float, float] | None  # None: every sideslip bin the region spans is included
    n: int
    mean_residual: float
    standard_error: float  # of the mean, coloured residuals
    bins: int
    ranking: list[RegionFit] = field(default_factory=list)
    group: list[str] = field(default_factory=list)  # the top one and those it cannot be told from
    correlation: float = 1.0  # smallest |correlation| of the group's sensitivities
    shape: dict[str, JsonValue] = field(default_factory=dict)  # the top component's correction here
    # the group's sensitivities over the region: sum of s_j s_l, and the variance of a slice's
    # noise (coloured, for slowly varying sensitivities) they are measured against
    group_gram: list[list[float]] = field(default_factory=list)
    noise_variance: float = 0.0
    separating: str | None = None  # manoeuvre that would separate an ambiguous group
    inseparable: str | None = None  # why no manoeuvre of the design set separates it

    @property
    def interval95(self) -> tuple[float, float]:
        """95 % interval of the mean residual."""
        return (
            self.mean_residual - 1.96 * self.standard_error,
            self.mean_residual + 1.96 * self.standard_error,
        )

    @property
    def ambiguous(self) -> bool:
        """True when several components explain the region and the flights cannot tell them
        apart."""
        return len(self.group) > 1

    @property
    def top(self) -> RegionFit | None:
        """The best explanation."""
        return self.ranking[0] if self.ranking else None

    def sentence(self, coefficient: str) -> str:
        """The region as a sentence (direction, size and interval, explanation, correction)."""
        low, high = self.interval95
        beta = f", beta {self.beta[0]:g}..{self.beta[1]:g} deg" if self.beta else ""
        where = f"between alpha {self.alpha[0]:g} and {self.alpha[1]:g} deg{beta}"
        if self.kind == "offset":
            text = (
                f"{where} {direction_text(coefficient, -self.mean_residual)} (95 % interval of "
                f"the residual {low:+.3g}..{high:+.3g})"
            )
        else:
            text = (
                f"{where} the residual of {coefficient} follows a component (its mean is not off)"
            )
        top = self.top
        if top is None:
            return text + "; no component explains it"
        if self.ambiguous:
            names = ", ".join(f"{coefficient}.{c}" for c in self.group)
            text += (
                f"; explained equally by {names} ({top.explained:.0%} of the region's residual;"
                f" their sensitivities correlate {self.correlation:.3f}: these flights cannot "
                "tell them apart"
            )
            if self.separating:
                text += f"; {self.separating} would)"
            elif self.inseparable:
                text += f"; {self.inseparable})"
            else:
                text += ")"
        else:
            text += (
                f"; best explained by {coefficient}.{top.component} ({top.explained:.0%} of the "
                "region's residual)"
            )
        shape = self.shape
        if shape:
            side = "" if shape["beta_side"] == "both" else f" for {shape['beta_side']}"
            place = (
                f"alpha {shape['alpha'][0]:g}"
                if shape["alpha"][0] == shape["alpha"][1]
                else f"alpha {shape['alpha'][0]:g}..{shape['alpha'][1]:g}"
            )
            text += (
                f": its table needs {shape['delta']:+.3g} (+-{1.96 * shape['sigma']:.2g}) at "
                f"{place} deg{side}"
            )
        else:
            lo, hi = top.interval95
            text += f": its table needs {top.correction:+.3g} ({lo:+.3g}..{hi:+.3g}) there"
        return text

    def to_dict(self) -> dict[str, JsonValue]:
        """JSON-friendly form."""
        return {
            "kind": self.kind,
            "alpha": list(self.alpha),
            "beta": list(self.beta) if self.beta else None,
            "n": self.n,
            "mean_residual": self.mean_residual,
            "standard_error": self.standard_error,
            "interval95": list(self.interval95),
            "ranking": [
                {
                    "component": f.component,
                    "explained": f.explained,
                    "correction": f.correction,
                    "interval95": list(f.interval95),
                }
                for f in self.ranking[:5]
            ],
            "group": list(self.group),
            "ambiguous": self.ambiguous,
            "correlation": self.correlation,
            "table_correction": dict(self.shape),
            "separating_manoeuvre": self.separating,
            "inseparable": self.inseparable,
        }


@dataclass
class Finding:
    """The attribution of one coefficient's residual in one record or campaign."""

    coefficient: str
    rms: float
    bias: float
    floor: float
    regions: list[Region]
    ranking: list[ComponentFit]
    bins: list[dict[str, JsonValue]]
    colour: dict[str, float] = field(default_factory=dict)

    @property
    def significant(self) -> bool:
        """True when the residual has a significant region."""
        return bool(self.regions)

    @property
    def worst_region(self) -> dict[str, JsonValue] | None:
        """The largest region (by ``|mean| sqrt(n)``) as a dict, or None."""
        return self.regions[0].to_dict() if self.regions else None

    @property
    def top_component(self) -> str | None:
        """The component that best explains the largest region (None without a finding)."""
        if not self.regions or self.regions[0].top is None:
            return None
        return self.regions[0].top.component

    def components(self) -> list[str]:
        """Every component the regions name (each region's group), largest region first."""
        out: list[str] = []
        for region in self.regions:
            out += [c for c in region.group if c not in out]
        return out

    def sentence(self) -> str:
        """The finding as the sentences an engineer would write, one per region."""
        if not self.significant:
            return f"{self.coefficient}: no significant residual (RMS {self.rms:.4f})"
        parts = [region.sentence(self.coefficient) for region in self.regions]
        if len(parts) == 1:
            return f"{self.coefficient}: {parts[0]}"
        return f"{self.coefficient}: " + "; ".join(
            f"({k}) {text}" for k, text in enumerate(parts, start=1)
        )

    def to_dict(self) -> dict[str, JsonValue]:
        """JSON-friendly summary."""
        return {
            "rms": self.rms,
            "bias": self.bias,
            "significant": self.significant,
            "top_component": self.top_component,
            "worst_region": self.worst_region,
            "regions": [r.to_dict() for r in self.regions],
            "ranking": [
                {"component": f.component, "explained": f.explained} for f in self.ranking[:5]
            ],
            "table_correction": self.regions[0].shape if self.regions else {},
            "colour": dict(self.colour),
            "finding": self.sentence(),
        }
