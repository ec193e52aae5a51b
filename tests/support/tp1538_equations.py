"""A straightforward TP-1538 build-up with scipy, as its users code it (nlplant.c, USU).

Independent of highalpha's builder and kernel: it takes plain tables (name -> (breakpoints,
values)) on their own TP-1538 grids and applies the Appendix B equations literally, with
``scipy.interpolate.RegularGridInterpolator``. Used as the reference in tests and as the peer
in the model benchmark. Outside the tabulated ranges it holds the end values (as nlplant does).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.interpolate import RegularGridInterpolator

B, CBAR, XCG_REF = 30.0, 11.32, 0.35


class TP1538Equations:
    """TP-1538 Appendix B coefficient equations over plain tables."""

    def __init__(self, tables: Mapping[str, tuple[tuple[np.ndarray, ...], np.ndarray]]):
        self.interpolators = {}
        self.ranges = {}
        for name, (breakpoints, values) in tables.items():
            self.interpolators[name] = RegularGridInterpolator(
                breakpoints, values, method="linear", bounds_error=False, fill_value=None
            )
            self.ranges[name] = [(b[0], b[-1]) for b in breakpoints]

    def __call__(self, name: str, *args: np.ndarray) -> np.ndarray:
        clipped = [np.clip(a, lo, hi) for a, (lo, hi) in zip(args, self.ranges[name], strict=True)]
        return self.interpolators[name](np.column_stack(clipped))

    def evaluate(self, alpha, beta, dh, da, dr, dlef, dsb, p, q, r, V, xcg) -> dict:
        """Totals of the six coefficients (TP-1538 control signs; beta in deg)."""
        t = self
        zero = np.zeros_like(alpha)
        lef = 1.0 - dlef / 25.0
        lat, lon = B / (2.0 * V), CBAR / (2.0 * V)
        out = {}
        for c in ("CX", "CZ"):
            d_lef = t(f"{c}_lef", alpha, beta) - t(f"{c}_basic", alpha, beta, zero)
            out[c] = (
                t(f"{c}_basic", alpha, beta, dh)
                + d_lef * lef
                + t(f"d{c}_sb", alpha) * dsb / 60.0
                + lon * (t(f"{c}q", alpha) + t(f"d{c}q_lef", alpha) * lef) * q
            )
        d_lef = t("Cm_lef", alpha, beta) - t("Cm_basic", alpha, beta, zero)
        out["Cm"] = (
            t("Cm_basic", alpha, beta, dh) * t("eta_dh", dh)
            + out["CZ"] * (XCG_REF - xcg)
            + d_lef * lef
            + t("dCm_sb", alpha) * dsb / 60.0
            + lon * (t("Cmq", alpha) + t("dCmq_lef", alpha) * lef) * q
            + t("dCm", alpha)
            + t("dCm_ds", alpha, dh)
        )
        for c in ("CY", "Cn", "Cl"):
            if c == "CY":
                base = t("CY_basic", alpha, beta)
                static = base
            else:
                base = t(f"{c}_basic", alpha, beta, zero)
                static = t(f"{c}_basic", alpha, beta, dh)
            base_lef = t(f"{c}_lef", alpha, beta)
            d_da = t(f"{c}_da20", alpha, beta) - base
            d_da_lef = t(f"{c}_da20_lef", alpha, beta) - base_lef - d_da
            d_dr = t(f"{c}_dr30", alpha, beta) - base
            out[c] = (
                static
                + (base_lef - base) * lef
                + (d_da + d_da_lef * lef) * da / 20.0
                + d_dr * dr / 30.0
                + lat * (t(f"{c}r", alpha) + t(f"d{c}r_lef", alpha) * lef) * r
                + lat * (t(f"{c}p", alpha) + t(f"d{c}p_lef", alpha) * lef) * p
            )
        out["Cn"] = out["Cn"] + t("dCn_beta", alpha) * beta - out["CY"] * (XCG_REF - xcg) * CBAR / B
        out["Cl"] = out["Cl"] + t("dCl_beta", alpha) * beta
        return out


def from_voted(voted) -> TP1538Equations:
    """The reference over voted source tables (``highalpha.builders.tp1538.build_voted_tables``)."""
    return TP1538Equations({name: (v.breakpoints, v.values) for name, v in voted.items()})
