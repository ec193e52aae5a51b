"""Build the default ``f16`` aerodynamic database from the three TP-1538 transcriptions.

Reproducible: ``build_f16_database(shared_data)`` always gives the same files, and the committed
copy in ``highalpha/data/databases/f16`` is its output (a test rebuilds it and compares bytes).

What it does, table by table (the provenance of each table records the same):

1. **Vote.** Every TP-1538 Table III table is read from the UMN, USU and MScSim transcriptions
   and voted cell by cell, 2 of 3 (:mod:`highalpha.builders.tp1538`); each resolved disagreement
   is listed in the table's provenance.
2. **Map to the non-linear structure** of the F-16/VISTA report (Kay, Ralston and Lash 1997):

   - basic tables keep their arguments, ``C(alpha, beta, dh)``;
   - leading-edge-flap increments ``dC_lef = C_lef(alpha, beta) - C(alpha, beta, dh=0)`` applied
     with ``1 - dlef/25``: TP-1538 defines the increment as the retraction of the flaps from 25 to
     0 deg, so the **basic tables are at LEF 25 deg** and the ``_lef`` tables at LEF 0 deg
     (docs/provenance/tp1538.md);
   - control increments become sign-mirrored tables ``dC_da(alpha, beta*sgn(da), |da|)*sgn(da)``
     with ``|da|`` breakpoints 0 and 20 deg (the one tested deflection) extended linearly to the
     21.5 deg limit, and likewise the rudder with 0 and 30 deg. For positive deflections this is
     exactly TP-1538's ``dC_da20 * da/20``; for negative ones it applies the mirror identity
     ``C(alpha, beta, d) = -C(alpha, -beta, -d)`` instead of flipping the sign alone;
   - forced-oscillation damping ``C_q(alpha)`` etc. multiplies the *oscillatory* rates of the
     Kalviste decomposition, and synthesised rotary tables (item 4) carry the wind-axis rotation.
3. **Close the envelope** to alpha -80..90 on one alpha breakpoint set (TP-1538 has -20..90, its
   LEF tables -20..45). All values in -20..90 (-20..45 for LEF) are the voted data; added cells
   are flagged ``estimated`` with their method:

   - basic static tables at alpha < -20 deg: the upright data reflected through the body x-y
     plane (``C(alpha, beta, dh) = s C(-alpha, beta, -dh)`` with s = -1 for CZ, Cl, Cm and +1 for
     CX, CY, Cn, the symmetry of a body whose upper and lower surfaces are alike), blended into
     the measured -20 deg values with a cosine ramp over -20..-40 deg. At large negative alpha the
     upper surface then takes the flat-plate-like normal force the data show at large positive
     alpha (|CZ| about 2), continuously;
   - LEF increments (static, aileron and damping) beyond the tested range: ramped linearly from
     their last tested value to zero over 45..60 deg and over -20..-30 deg (a stalled wing gains
     nothing from the flap; the scheduled flap is at 25 deg there anyway, where the factor is 0);
   - every other table at alpha < -20 deg: held at its -20 deg value.

4. **Rotary tables from the forced-oscillation data** (no rotary-balance data are public). For a
   steady wind-axis rotation Omega the body rates are Omega (cos a cos b, sin b, sin a cos b), so
   the classic damping model gives, per unit Omega b/2V,

   - lateral (CY, Cl, Cn): ``cos b (C_p cos a + C_r sin a)`` -> table of
     ``W' cos|b| (C_p cos a + C_r sin a)`` at ``W' = (Omega b/2V) sgn(b)``, times ``sgn(b)``;
   - longitudinal (CX, CZ, Cm): ``(cbar/b) sin b C_q`` -> ``W' sin|b| (cbar/b) C_q``, no sign.

   With the oscillatory parts on the damping tables, the Kalviste model then reproduces the
   TP-1538 damping build-up for any body rates, exactly at the rotary tables' breakpoints and to
   interpolation accuracy between them. The rotary tables are zero at Omega = 0, so they do not
   repeat the static values, and real rotary-balance tables drop in as replacement files.

The USU sheet ``dCn_da(alpha)`` is not used: TP-1538 Appendix B's equations have no such term.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from highalpha.builders.tp1538 import VotedTable, build_voted_tables
from highalpha.database import Database
from highalpha.jsonvalue import JsonValue
from highalpha.tables import Breakpoints, Table

REPORT = "NASA TP-1538 (Nguyen, Ogburn, Gilbert, Kibler, Brown, Deal 1979), Table III"
SOURCE_ORDER = ("usu", "mscsim", "umn")

ALPHA = np.array(
    [-80, -70, -60, -50, -40, -30, -20, -15, -10, -5, 0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55]
    + [60, 70, 80, 90],
    dtype=float,
)
ALPHA_ROTARY = np.arange(-80.0, 90.0 + 1e-9, 2.5)
BETA = np.array(
    [-30, -25, -20, -15, -10, -8, -6, -4, -2, 0, 2, 4, 6, 8, 10, 15, 20, 25, 30], dtype=float
)
ABS_BETA = np.arange(0.0, 30.0 + 1e-9, 2.5)
OMEGA_HAT = np.array([-0.3, -0.2, -0.1, -0.05, 0.0, 0.05, 0.1, 0.2, 0.3])
REFERENCE = {"S": 300.0, "b": 30.0, "cbar": 11.32, "xcg_ref": 0.35}

SETS = {
    "alpha": Breakpoints("alpha", ALPHA, "deg", "alpha"),
    "alpha_rotary": Breakpoints("alpha_rotary", ALPHA_ROTARY, "deg", "alpha"),
    "beta": Breakpoints("beta", BETA, "deg", "beta"),
    "beta_signed": Breakpoints("beta_signed", BETA, "deg", "beta_signed"),
    "abs_beta": Breakpoints("abs_beta", ABS_BETA, "deg", "abs_beta"),
    "omega_hat_signed": Breakpoints("omega_hat_signed", OMEGA_HAT, "1", "omega_hat_signed"),
    "dh5": Breakpoints("dh5", [-25, -10, 0, 10, 25], "deg", "dh"),
    "dh3": Breakpoints("dh3", [-25, 0, 25], "deg", "dh"),
    "dh_deep_stall": Breakpoints("dh_deep_stall", [-25, -10, 0, 10, 15, 20, 25], "deg", "dh"),
    "abs_da": Breakpoints("abs_da", [0.0, 20.0], "deg", "abs_da"),
    "abs_dr": Breakpoints("abs_dr", [0.0, 30.0], "deg", "abs_dr"),
}

BLEND_START, BLEND_END = -20.0, -40.0  # reflection blend of the basic tables
LEF_HIGH_TAPER = (45.0, 60.0)
LEF_LOW_TAPER = (-20.0, -30.0)


# -- provenance --------------------------------------------------------------------------------
def _provenance(
    voted: list[VotedTable], method: str, description: str, **extra: str | list[dict]
) -> dict:
    resolutions = [
        {
            "table": v.name,
            "point": r.point,
            "values": r.values,
            "chosen": r.chosen,
            "agreeing": list(r.agreeing),
            "note": r.note,
        }
        for v in voted
        for r in v.resolutions
    ]
    provenance = {
        "description": description,
        "source": REPORT,
        "transcriptions": {
            v.name: {s: v.sources[s] for s in SOURCE_ORDER if s in v.sources} for v in voted
        },
        "method": method,
        "vote": "cell-by-cell 2-of-3 majority, tolerance 5e-5",
        "resolutions": resolutions,
        "source_notes": {v.name: list(v.notes) for v in voted if v.notes},
    }
    provenance.update(extra)
    return provenance


def _estimated(alpha_low: float | None, alpha_high: float | None, method: str) -> dict:
    region = {"alpha_min": alpha_low, "alpha_max": alpha_high}
    return {"region": {k: v for k, v in region.items() if v is not None}, "method": method}


# -- alpha extension ---------------------------------------------------------------------------
def _on_alpha_grid(values: np.ndarray, source_alpha: np.ndarray) -> np.ndarray:
    """Place data tabulated on ``source_alpha`` (first axis) onto :data:`ALPHA`; NaN elsewhere."""
    out = np.full((ALPHA.size, *values.shape[1:]), np.nan)
    for k, a in enumerate(source_alpha):
        out[int(np.flatnonzero(ALPHA == a)[0])] = values[k]
    return out


def _hold_low(values: np.ndarray) -> np.ndarray:
    """Fill alpha < -20 with the -20 deg values."""
    out = values.copy()
    first = int(np.flatnonzero(ALPHA == -20.0)[0])
    out[:first] = out[first]
    return out


def _ramp_to_zero(values: np.ndarray, last: float, zero_at: float) -> np.ndarray:
    """Fill alpha beyond ``last`` with a linear ramp from its value to 0 at ``zero_at``."""
    out = values.copy()
    k_last = int(np.flatnonzero(ALPHA == last)[0])
    for k, a in enumerate(ALPHA):
        beyond = (a > last) if zero_at > last else (a < last)
        if beyond:
            weight = max(0.0, 1.0 - (a - last) / (zero_at - last))
            out[k] = weight * out[k_last]
    return out


def _reflect_blend(values: np.ndarray, sign: float, dh_axis: int | None) -> np.ndarray:
    """Basic tables below alpha -20: reflected upright data blended into the -20 deg values."""
    out = values.copy()
    k20 = int(np.flatnonzero(ALPHA == BLEND_START)[0])
    for k, a in enumerate(ALPHA[:k20]):
        mirrored = values[int(np.flatnonzero(ALPHA == -a)[0])]
        if dh_axis is not None:
            mirrored = np.flip(mirrored, axis=dh_axis - 1)  # dh -> -dh (symmetric breakpoints)
        reflected = sign * mirrored
        ramp = np.clip((a - BLEND_END) / (BLEND_START - BLEND_END), 0.0, 1.0)
        weight = 0.5 - 0.5 * np.cos(np.pi * ramp)  # 1 at -20, 0 at -40, smooth at both ends
        out[k] = weight * values[k20] + (1.0 - weight) * reflected
    return out


# -- builder -----------------------------------------------------------------------------------
class _Builder:
    def __init__(self, voted: dict[str, VotedTable]) -> None:
        self.voted = voted
        self.tables: dict[str, Table] = {}

    def add(
        self,
        name: str,
        axes: list[str],
        values: np.ndarray,
        provenance: dict,
        unit: str = "1",
        out_of_range: list[str] | None = None,
    ) -> None:
        self.tables[name] = Table(
            name,
            [SETS[a] for a in axes],
            values,
            unit=unit,
            out_of_range=out_of_range or ["clamp"] * len(axes),
            provenance=provenance,
        )

    def grid(self, name: str) -> np.ndarray:
        table = self.voted[name]
        return _on_alpha_grid(table.values, table.breakpoints[0])

    def basic(self, coefficient: str, dh_set: str | None, sign: float) -> None:
        name = f"{coefficient}_basic"
        values = _reflect_blend(self.grid(name), sign, 2 if dh_set else None)
        axes = ["alpha", "beta"] + ([dh_set] if dh_set else [])
        estimate = _estimated(
            -80.0,
            -30.0,
            f"upright data reflected through the body x-y plane (sign {sign:+g}"
            + (", dh -> -dh" if dh_set else "")
            + f"), cosine-blended into the measured -20 deg values over {BLEND_START:g}.."
            f"{BLEND_END:g} deg",
        )
        self.add(
            name,
            axes,
            values,
            _provenance(
                [self.voted[name]],
                "voted",
                f"{coefficient} basic static coefficient (LEF 25 deg, moments about 0.35 cbar)",
                estimated=[estimate],
            ),
        )

    def lef_increment(self, coefficient: str) -> None:
        lef = self.voted[f"{coefficient}_lef"]
        basic = self.voted[f"{coefficient}_basic"]
        base = basic.values if basic.values.ndim == 2 else basic.values[..., _dh_zero(basic)]
        base_lef_alpha = base[: lef.values.shape[0]]
        assert np.array_equal(basic.breakpoints[0][: lef.values.shape[0]], lef.breakpoints[0])
        increment = _on_alpha_grid(lef.values - base_lef_alpha, lef.breakpoints[0])
        increment = _taper_lef(increment)
        name = f"d{coefficient}_lef"
        self.add(
            name,
            ["alpha", "beta"],
            increment,
            _provenance(
                [lef, basic],
                "voted",
                f"{coefficient} increment for LEF retracted from 25 to 0 deg, applied with "
                "(1 - dlef/25): C_lef(alpha, beta) - C_basic(alpha, beta, dh=0)",
                estimated=_lef_estimates(),
            ),
        )

    def control(self, coefficient: str, control: str, lef: bool = False) -> None:
        """Sign-mirrored control increment over (alpha, beta*sgn(d), |d|)."""
        size = 20.0 if control == "da" else 30.0
        tag = f"{control}{int(size)}"
        basic = self.voted[f"{coefficient}_basic"]
        base = basic.values if basic.values.ndim == 2 else basic.values[..., _dh_zero(basic)]
        deflected = self.voted[f"{coefficient}_{tag}"]
        increment = deflected.values - base
        voted = [deflected, basic]
        name = f"d{coefficient}_{control}"
        description = (
            f"{coefficient} increment of {control} at |{control}| = {size:g} deg (TP-1538: "
            f"C_{tag}(alpha, beta) - C_basic(alpha, beta, dh=0)), zero at 0, linear in |{control}|"
        )
        estimates = [_estimated(-80.0, -30.0, "held at the alpha = -20 deg values")]
        if lef:
            lef_deflected = self.voted[f"{coefficient}_{tag}_lef"]
            lef_table = self.voted[f"{coefficient}_lef"]
            n = lef_table.values.shape[0]
            increment = (lef_deflected.values - lef_table.values) - increment[:n]
            voted = [lef_deflected, lef_table, deflected, basic]
            name += "_lef"
            description = (
                f"{coefficient} change of the {control} increment with LEF retracted "
                f"(C_{tag}_lef - C_lef) - (C_{tag} - C_basic(dh=0)), applied with (1 - dlef/25)"
            )
            values = _taper_lef(_on_alpha_grid(increment, lef_table.breakpoints[0]))
            estimates = _lef_estimates()
        else:
            values = _hold_low(_on_alpha_grid(increment, deflected.breakpoints[0]))
        stacked = np.stack([np.zeros_like(values), values], axis=-1)
        self.add(
            name,
            ["alpha", "beta_signed", f"abs_{control}"],
            stacked,
            _provenance(
                voted,
                "voted",
                description,
                estimated=estimates,
                sign_convention=f"TP-1538: positive {control} gives "
                + ("left roll" if control == "da" else "left yaw")
                + "; the table is used as T(alpha, beta*sgn(d), |d|)*sgn(d) (mirror identity)",
                extension=f"|{control}| beyond {size:g} deg: linear extrapolation",
            ),
            out_of_range=["clamp", "clamp", "extrapolate"],
        )

    def one_dimensional(
        self, name: str, description: str, unit: str = "1", lef: bool = False
    ) -> None:
        table = self.voted[name]
        values = _on_alpha_grid(table.values, table.breakpoints[0])
        if lef:
            values, estimates = _taper_lef(values), _lef_estimates()
        else:
            values = _hold_low(values)
            estimates = [_estimated(-80.0, -30.0, "held at the alpha = -20 deg value")]
        self.add(
            name,
            ["alpha"],
            values,
            _provenance([table], "voted", description, estimated=estimates),
            unit=unit,
        )

    def rotary(self, coefficient: str, lef: bool) -> None:
        """Synthesised rotary table (per unit W' = Omega b/2V sgn(beta)) from damping data."""
        suffix = "_lef" if lef else ""
        prefix = "d" if lef else ""
        a = np.deg2rad(ALPHA_ROTARY)[:, None, None]
        w = OMEGA_HAT[None, :, None]
        b = np.deg2rad(ABS_BETA)[None, None, :]

        def damping(name: str) -> np.ndarray:
            return self.tables[name](ALPHA_ROTARY)[:, None, None]

        if coefficient in ("CY", "Cl", "Cn"):
            p_name, r_name = f"{prefix}{coefficient}p{suffix}", f"{prefix}{coefficient}r{suffix}"
            values = w * np.cos(b) * (damping(p_name) * np.cos(a) + damping(r_name) * np.sin(a))
            used = [p_name, r_name]
            formula = "W' cos|beta| (C_p cos(alpha) + C_r sin(alpha))"
        else:
            q_name = f"{prefix}{coefficient}q{suffix}"
            ratio = REFERENCE["cbar"] / REFERENCE["b"]
            values = w * np.sin(b) * ratio * damping(q_name)
            used = [q_name]
            formula = "W' sin|beta| (cbar/b) C_q"
        name = f"{coefficient}_rotary{suffix}"
        self.add(
            name,
            ["alpha_rotary", "omega_hat_signed", "abs_beta"],
            values,
            {
                "description": f"{coefficient} rotary (wind-axis rotation) term"
                + (", change with LEF retracted" if lef else ""),
                "source": "synthesised from the forced-oscillation damping tables "
                + ", ".join(used)
                + " of this database (no public rotary-balance data)",
                "method": "estimated",
                "formula": f"{formula}, W' = (Omega b/2V) sgn(beta)",
                "estimated": [
                    {
                        "region": "all",
                        "method": "so that the Kalviste model "
                        "reproduces the body-axis damping build-up (DESIGN 1.2)",
                    }
                ],
                "replace_with": "rotary-balance data on the same breakpoints",
            },
            out_of_range=["clamp", "extrapolate", "clamp"],
        )


def _dh_zero(table: VotedTable) -> int:
    return int(np.flatnonzero(table.breakpoints[2] == 0.0)[0])


def _taper_lef(values: np.ndarray) -> np.ndarray:
    values = _ramp_to_zero(values, *LEF_HIGH_TAPER)
    return _ramp_to_zero(values, *LEF_LOW_TAPER)


def _lef_estimates() -> list[dict]:
    return [
        _estimated(50.0, 90.0, "ramped linearly from the 45 deg value to 0 at 60 deg"),
        _estimated(-80.0, -30.0, "ramped linearly from the -20 deg value to 0 at -30 deg"),
    ]


def build_f16_tables(data_dir: str | os.PathLike[str]) -> dict[str, Table]:
    """All tables of the ``f16`` database from ``<shared>/data/tp1538``."""
    voted = build_voted_tables(Path(data_dir))
    b = _Builder(voted)
    for coefficient, dh_set, sign in (
        ("CX", "dh5", 1.0),
        ("CZ", "dh5", -1.0),
        ("Cm", "dh5", -1.0),
        ("CY", None, 1.0),
        ("Cn", "dh3", 1.0),
        ("Cl", "dh3", -1.0),
    ):
        b.basic(coefficient, dh_set, sign)
        b.lef_increment(coefficient)
    for coefficient in ("CY", "Cn", "Cl"):
        b.control(coefficient, "da")
        b.control(coefficient, "da", lef=True)
        b.control(coefficient, "dr")
    damping = {
        "CXq": "CX",
        "CZq": "CZ",
        "Cmq": "Cm",
        "CYp": "CY",
        "CYr": "CY",
        "Cnp": "Cn",
        "Cnr": "Cn",
        "Clp": "Cl",
        "Clr": "Cl",
    }
    for name, coefficient in damping.items():
        rate = name[-1]
        scale = "cbar/2V" if rate == "q" else "b/2V"
        b.one_dimensional(
            name,
            f"{coefficient} forced-oscillation damping per unit {rate}*{scale} "
            "(in-phase combination; multiplies the oscillatory rate)",
            unit="1/rad",
        )
        b.one_dimensional(
            f"d{name}_lef",
            f"change of {name} with LEF retracted, applied with (1 - dlef/25)",
            unit="1/rad",
            lef=True,
        )
    for name, description in (
        ("dCX_sb", "CX speed-brake increment at 60 deg, applied with dsb/60"),
        ("dCZ_sb", "CZ speed-brake increment at 60 deg, applied with dsb/60"),
        ("dCm_sb", "Cm speed-brake increment at 60 deg, applied with dsb/60"),
        ("dCm", "Cm increment dCm(alpha) of TP-1538 Appendix B (added unconditionally)"),
        ("dCn_beta", "Cn sideslip correction per deg of beta (TP-1538: beta in deg)"),
        ("dCl_beta", "Cl sideslip correction per deg of beta (TP-1538: beta in deg)"),
    ):
        unit = "1/deg" if name.endswith("beta") else "1"
        b.one_dimensional(name, description, unit=unit)
    eta = voted["eta_dh"]
    b.add(
        "eta_dh",
        ["dh5"],
        eta.values,
        _provenance([eta], "voted", "stabilator effectiveness factor on Cm_basic"),
    )
    deep = voted["dCm_ds"]
    b.add(
        "dCm_ds",
        ["alpha", "dh_deep_stall"],
        _hold_low(_on_alpha_grid(deep.values, deep.breakpoints[0])),
        _provenance(
            [deep],
            "voted",
            "deep-stall pitching-moment increment",
            estimated=[_estimated(-80.0, -30.0, "held at the -20 deg value (zero)")],
        ),
    )
    for coefficient in ("CX", "CZ", "Cm", "CY", "Cn", "Cl"):
        b.rotary(coefficient, lef=False)
        b.rotary(coefficient, lef=True)
    return dict(sorted(b.tables.items()))


def f16_buildup() -> dict[str, JsonValue]:
    """The build-up definition of the ``f16`` database (TP-1538 mapped to DESIGN 1.1)."""

    def lateral(c: str) -> list[dict]:
        return [
            {
                "name": "basic",
                "table": f"{c}_basic",
                "args": ["alpha", "beta"] + (["dh"] if c != "CY" else []),
            },
            {
                "name": "lef",
                "table": f"d{c}_lef",
                "args": ["alpha", "beta"],
                "factor": "lef_factor",
            },
            {
                "name": "aileron",
                "table": f"d{c}_da",
                "args": ["alpha", "beta*sgn(da)", "abs(da)"],
                "factor": "sgn(da)",
            },
            {
                "name": "aileron_lef",
                "table": f"d{c}_da_lef",
                "args": ["alpha", "beta*sgn(da)", "abs(da)"],
                "factor": "sgn(da)*lef_factor",
            },
            {
                "name": "rudder",
                "table": f"d{c}_dr",
                "args": ["alpha", "beta*sgn(dr)", "abs(dr)"],
                "factor": "sgn(dr)",
            },
            {
                "name": "rotary",
                "table": f"{c}_rotary",
                "args": ["alpha", "Omega_hat*sgn(beta)", "abs(beta)"],
                "factor": "sgn(beta)",
            },
            {
                "name": "rotary_lef",
                "table": f"{c}_rotary_lef",
                "args": ["alpha", "Omega_hat*sgn(beta)", "abs(beta)"],
                "factor": "sgn(beta)*lef_factor",
            },
            {"name": "roll_damping", "table": f"{c}p", "args": ["alpha"], "factor": "p_osc_hat"},
            {
                "name": "roll_damping_lef",
                "table": f"d{c}p_lef",
                "args": ["alpha"],
                "factor": "lef_factor*p_osc_hat",
            },
            {"name": "yaw_damping", "table": f"{c}r", "args": ["alpha"], "factor": "r_osc_hat"},
            {
                "name": "yaw_damping_lef",
                "table": f"d{c}r_lef",
                "args": ["alpha"],
                "factor": "lef_factor*r_osc_hat",
            },
        ]

    def longitudinal(c: str) -> list[dict]:
        basic = {"name": "basic", "table": f"{c}_basic", "args": ["alpha", "beta", "dh"]}
        if c == "Cm":
            basic["factor"] = "eta_dh(dh)"
        return [
            basic,
            {
                "name": "lef",
                "table": f"d{c}_lef",
                "args": ["alpha", "beta"],
                "factor": "lef_factor",
            },
            {"name": "speed_brake", "table": f"d{c}_sb", "args": ["alpha"], "factor": "dsb/60"},
            {
                "name": "rotary",
                "table": f"{c}_rotary",
                "args": ["alpha", "Omega_hat*sgn(beta)", "abs(beta)"],
            },
            {
                "name": "rotary_lef",
                "table": f"{c}_rotary_lef",
                "args": ["alpha", "Omega_hat*sgn(beta)", "abs(beta)"],
                "factor": "lef_factor",
            },
            {"name": "pitch_damping", "table": f"{c}q", "args": ["alpha"], "factor": "q_osc_hat"},
            {
                "name": "pitch_damping_lef",
                "table": f"d{c}q_lef",
                "args": ["alpha"],
                "factor": "lef_factor*q_osc_hat",
            },
        ]

    cm = longitudinal("Cm") + [
        {"name": "alpha_increment", "table": "dCm", "args": ["alpha"]},
        {"name": "deep_stall", "table": "dCm_ds", "args": ["alpha", "dh"]},
        {
            "name": "cg_transfer",
            "factor": "CZ*(xcg_ref - xcg)",
            "description": "moment reference 0.35 cbar moved to the flight c.g.",
        },
    ]
    cn = lateral("Cn") + [
        {"name": "sideslip_correction", "table": "dCn_beta", "args": ["alpha"], "factor": "beta"},
        {
            "name": "cg_transfer",
            "factor": "-CY*(xcg_ref - xcg)*cbar/b",
            "description": "moment reference 0.35 cbar moved to the flight c.g.",
        },
    ]
    cl = lateral("Cl") + [
        {"name": "sideslip_correction", "table": "dCl_beta", "args": ["alpha"], "factor": "beta"},
    ]
    inf = float("inf")
    return {
        "format": "highalpha-buildup/1",
        "description": "F-16 low-speed non-linear aerodynamic model from NASA TP-1538, in the "
        "structure of the F-16/VISTA model (Kay, Ralston, Lash 1997)",
        "conventions": "body axes x forward, y right, z down; CZ positive down; moments about "
        "the flight c.g.; TP-1538 control signs: dh positive trailing edge down (nose down), da "
        "positive left roll, dr positive left yaw, dlef positive leading edge down",
        "reference": {
            "S": {"value": REFERENCE["S"], "unit": "ft^2"},
            "b": {"value": REFERENCE["b"], "unit": "ft"},
            "cbar": {"value": REFERENCE["cbar"], "unit": "ft"},
            "xcg_ref": {"value": REFERENCE["xcg_ref"], "unit": "cbar"},
        },
        "rates": {"method": "projection", "minimum_airspeed": 1.0},
        "inputs": [
            {
                "name": "alpha",
                "unit": "deg",
                "range": [-80.0, 90.0],
                "description": "angle of attack",
            },
            {
                "name": "beta",
                "unit": "deg",
                "range": [-30.0, 30.0],
                "default": 0.0,
                "description": "sideslip angle",
            },
            {
                "name": "dh",
                "unit": "deg",
                "range": [-25.0, 25.0],
                "default": 0.0,
                "description": "symmetric stabilator, positive trailing edge down",
            },
            {
                "name": "da",
                "unit": "deg",
                "range": [-21.5, 21.5],
                "default": 0.0,
                "description": "aileron (flaperon), positive for left roll",
            },
            {
                "name": "dr",
                "unit": "deg",
                "range": [-30.0, 30.0],
                "default": 0.0,
                "description": "rudder, positive for left yaw",
            },
            {
                "name": "dlef",
                "unit": "deg",
                "range": [0.0, 25.0],
                "default": 0.0,
                "description": "leading-edge flap, positive down",
            },
            {
                "name": "dsb",
                "unit": "deg",
                "range": [0.0, 60.0],
                "default": 0.0,
                "description": "speed brake",
            },
            {"name": "p", "unit": "rad/s", "range": [-inf, inf], "default": 0.0},
            {"name": "q", "unit": "rad/s", "range": [-inf, inf], "default": 0.0},
            {"name": "r", "unit": "rad/s", "range": [-inf, inf], "default": 0.0},
            {"name": "V", "unit": "ft/s", "range": [1.0, 3000.0], "description": "true airspeed"},
            {
                "name": "xcg",
                "unit": "cbar",
                "range": [0.0, 1.0],
                "default": 0.35,
                "description": "c.g. position, fraction of cbar",
            },
        ],
        "variables": [{"name": "lef_factor", "expression": "1 - dlef/25"}],
        "coefficients": {
            "CX": longitudinal("CX"),
            "CY": lateral("CY"),
            "CZ": longitudinal("CZ"),
            "Cl": cl,
            "Cm": cm,
            "Cn": cn,
        },
    }


def build_f16_database(data_dir: str | os.PathLike[str]) -> Database:
    """The ``f16`` database (version 1) from ``<shared>/data/tp1538``."""
    return Database(
        name="f16",
        version="1",
        description="F-16 low-speed aerodynamics, NASA TP-1538 voted from three transcriptions, "
        "extended to alpha -80..90 deg, with synthesised rotary tables",
        tables=build_f16_tables(data_dir),
        buildup=f16_buildup(),
        history=[
            {
                "version": "1",
                "parent": None,
                "description": "built by highalpha.builders.f16_database from the UMN, USU and "
                "MScSim transcriptions of TP-1538",
                "edits": [],
            }
        ],
    )
