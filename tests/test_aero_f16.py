"""The default F-16 model against TP-1538: source tables, equations, mirror identities, envelope."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from highalpha.aero import COEFFICIENTS
from support.tp1538_equations import from_voted


def _random_inputs(
    rng: np.random.Generator, n: int, alpha: tuple[float, float], **fixed
) -> dict[str, np.ndarray]:
    inputs = {
        "alpha": rng.uniform(*alpha, n),
        "beta": rng.uniform(-30, 30, n),
        "dh": rng.uniform(-25, 25, n),
        "da": rng.uniform(0, 21.5, n),
        "dr": rng.uniform(0, 30, n),
        "dlef": rng.uniform(0, 25, n),
        "dsb": rng.uniform(0, 60, n),
        "p": rng.uniform(-1.5, 1.5, n),
        "q": rng.uniform(-0.6, 0.6, n),
        "r": rng.uniform(-0.8, 0.8, n),
        "V": rng.uniform(150, 900, n),
        "xcg": rng.uniform(0.2, 0.45, n),
    }
    inputs.update({k: np.full(n, v, dtype=float) for k, v in fixed.items()})
    return inputs


def _usu_csv(folder: Path, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read one USU CSV directly: (row breakpoints, column breakpoints, values)."""
    with open(folder / "usu_csv" / name, newline="") as handle:
        rows = list(csv.reader(handle))
    columns = np.array([float(x) for x in rows[0][1:]])
    body = np.array([[float(x) for x in row] for row in rows[1:]])
    return body[:, 0], columns, body[:, 1:]


def _overrides(folder: Path) -> dict[tuple[int, float, float, int], float]:
    """Cells where the USU digitisation lost the vote: (sheet, alpha, beta, dh index) -> value."""
    out = {}
    with open(folder / "notes" / "cross_source_cell_discrepancies.csv", newline="") as handle:
        for row in csv.DictReader(handle):
            if "USU" not in row["agreeing_pair"]:
                key = (int(row["usu_sheet"]), float(row["alpha_deg"]), float(row["beta_deg"]))
                out[key] = float(row["mscsim"])
    return out


@pytest.mark.parametrize(
    ("coefficient", "sheets", "dh_values"),
    [
        ("CX", (1, 2, 3, 4, 5), (-25, -10, 0, 10, 25)),
        ("CZ", (8, 9, 10, 11, 12), (-25, -10, 0, 10, 25)),
        ("Cn", (30, 31, 32), (-25, 0, 25)),
        ("Cl", (39, 40, 41), (-25, 0, 25)),
    ],
)
def test_basic_tables_equal_the_source_at_grid_points(
    f16_model, tp1538_dir, coefficient, sheets, dh_values
) -> None:
    overrides = _overrides(tp1538_dir)
    files = sorted(p.name for p in (tp1538_dir / "usu_csv").glob("*.csv"))
    for sheet, dh in zip(sheets, dh_values, strict=True):
        name = next(f for f in files if f.startswith(f"{sheet:02d}_"))
        alpha, beta, values = _usu_csv(tp1538_dir, name)
        for (s, a, b), value in overrides.items():
            if s == sheet:
                values[np.flatnonzero(alpha == a)[0], np.flatnonzero(beta == b)[0]] = value
        grid_alpha, grid_beta = np.meshgrid(alpha, beta, indexing="ij")
        result = f16_model.evaluate(
            keep=[f"{coefficient}.basic"], alpha=grid_alpha, beta=grid_beta, dh=float(dh), V=500.0
        )
        np.testing.assert_allclose(
            result.components[coefficient]["basic"],
            values,
            rtol=0,
            atol=1e-12,
            err_msg=f"{coefficient} at dh={dh} ({name})",
        )


def test_deep_stall_and_eta_from_the_source(f16_model, tp1538_dir) -> None:
    alpha, dh, values = _usu_csv(tp1538_dir, "23_DC_m,ds(a,d_h).csv")
    grid_alpha, grid_dh = np.meshgrid(alpha, dh, indexing="ij")
    result = f16_model.evaluate(alpha=grid_alpha, dh=grid_dh, V=500.0)
    np.testing.assert_allclose(result.components["Cm"]["deep_stall"], values, atol=1e-12)
    table = f16_model.database.tables["eta_dh"]
    np.testing.assert_array_equal(table.values, [1.0, 1.0, 1.0, 1.0, 0.95])


@pytest.mark.parametrize(
    ("alpha_range", "fixed"),
    [((-20.0, 45.0), {}), ((45.0, 90.0), {"dlef": 25.0})],
    ids=["alpha-20..45", "alpha45..90-lef25"],
)
def test_totals_equal_the_tp1538_equations(
    rng: np.random.Generator, f16_model, voted_tables, alpha_range, fixed
) -> None:
    """Positive deflections, any dh, dlef, dsb, rates: body-axis damping, to 1e-9."""
    reference = from_voted(voted_tables)
    inputs = _random_inputs(rng, 20000, alpha_range, **fixed)
    expected = reference.evaluate(**inputs)
    model = f16_model.with_rate_method("body")
    result = model.evaluate(keep="totals", **inputs)
    for c in COEFFICIENTS:
        np.testing.assert_allclose(result.total[c], expected[c], rtol=0, atol=1e-9, err_msg=c)


def test_kalviste_model_reproduces_tp1538_damping(
    rng: np.random.Generator, f16_model, voted_tables
) -> None:
    """Rotary tables + oscillatory damping = TP-1538 body-axis damping, for any body rates."""
    reference = from_voted(voted_tables)
    n = 20000
    inputs = _random_inputs(rng, n, (-20.0, 45.0))
    # Rates of up to |Omega b/2V| = 0.1 with oscillation on top.
    inputs["V"] = np.full(n, 300.0)
    scale = 0.1 * 2 * 300.0 / 30.0
    a, b = np.deg2rad(inputs["alpha"]), np.deg2rad(inputs["beta"])
    omega = rng.uniform(-scale, scale, n)
    inputs["p"] = omega * np.cos(a) * np.cos(b) + rng.normal(0, 0.3, n)
    inputs["q"] = omega * np.sin(b) + rng.normal(0, 0.2, n)
    inputs["r"] = omega * np.sin(a) * np.cos(b) + rng.normal(0, 0.3, n)
    expected = reference.evaluate(**inputs)
    for method in ("projection", "case_logic"):
        model = f16_model if method == "projection" else f16_model.with_rate_method(method)
        result = model.evaluate(keep="totals", **inputs)
        for c in COEFFICIENTS:
            # Between the rotary breakpoints (2.5 deg in alpha and |beta|) the product of the
            # piecewise-linear damping and cos/sin is interpolated linearly: measured at most
            # 9e-4 (CY near alpha 36 deg, where CYr changes fastest) at |Omega b/2V| = 0.1.
            error = np.abs(result.total[c] - expected[c])
            assert np.max(error) < 1.5e-3, (method, c, np.max(error))
    # At the rotary breakpoints the reproduction is exact.
    inputs["alpha"] = rng.choice(np.arange(-20.0, 45.1, 2.5), n)
    inputs["beta"] = rng.choice(np.arange(-30.0, 30.1, 2.5), n)
    a, b = np.deg2rad(inputs["alpha"]), np.deg2rad(inputs["beta"])
    inputs["p"] = omega * np.cos(a) * np.cos(b) + rng.normal(0, 0.3, n)
    inputs["q"] = omega * np.sin(b) + rng.normal(0, 0.2, n)
    inputs["r"] = omega * np.sin(a) * np.cos(b) + rng.normal(0, 0.3, n)
    expected = reference.evaluate(**inputs)
    result = f16_model.evaluate(keep="totals", **inputs)
    for c in COEFFICIENTS:
        np.testing.assert_allclose(result.total[c], expected[c], rtol=0, atol=1e-9, err_msg=c)


def test_negative_deflections_follow_the_mirror_identity(
    rng: np.random.Generator, f16_model, voted_tables
) -> None:
    n = 5000
    alpha = rng.uniform(-20, 90, n)
    beta = rng.uniform(-30, 30, n)
    da = rng.uniform(0.5, 21.5, n)
    dr = rng.uniform(0.5, 30.0, n)
    plus = f16_model.evaluate(alpha=alpha, beta=beta, da=da, dr=dr, dlef=25.0, V=500.0)
    minus = f16_model.evaluate(alpha=alpha, beta=-beta, da=-da, dr=-dr, dlef=25.0, V=500.0)
    for c in ("CY", "Cn", "Cl"):
        for part in ("aileron", "rudder"):
            np.testing.assert_allclose(
                minus.components[c][part], -plus.components[c][part], rtol=0, atol=1e-12
            )
    # Against TP-1538's linear sign flip: the difference is dC20(alpha, -beta) - dC20(alpha, beta)
    # scaled by |da|/20, zero at beta = 0 and as large as the increment's asymmetry elsewhere.
    reference = from_voted(voted_tables)
    negative = f16_model.evaluate(alpha=alpha, beta=beta, da=-da, dlef=25.0, V=500.0)
    increment = {}
    for sign in (1.0, -1.0):
        base = reference("Cl_basic", alpha, sign * beta, np.zeros(n))
        increment[sign] = reference("Cl_da20", alpha, sign * beta) - base
    linear_flip = -increment[1.0] * da / 20.0
    mirror = -increment[-1.0] * da / 20.0  # T(alpha, -beta, |da|) * sgn(da)
    np.testing.assert_allclose(negative.components["Cl"]["aileron"], mirror, atol=1e-12)
    difference = negative.components["Cl"]["aileron"] - linear_flip
    np.testing.assert_allclose(
        difference, (increment[1.0] - increment[-1.0]) * da / 20.0, atol=1e-12
    )
    assert np.max(np.abs(difference)) > 5e-3  # the asymmetry is real in the data
    at_zero = f16_model.evaluate(alpha=alpha, beta=0.0, da=-da, dlef=25.0, V=500.0)
    flip_zero = (
        -(
            reference("Cl_da20", alpha, np.zeros(n))
            - reference("Cl_basic", alpha, np.zeros(n), np.zeros(n))
        )
        * da
        / 20.0
    )
    np.testing.assert_allclose(at_zero.components["Cl"]["aileron"], flip_zero, atol=1e-12)


def test_control_signs_follow_tp1538(f16_model) -> None:
    """TP-1538: positive da rolls left, positive dr yaws left, positive dh pitches nose down."""
    result = f16_model.evaluate(alpha=5.0, da=20.0, dr=30.0, dh=10.0, V=500.0)
    assert result.components["Cl"]["aileron"] < -0.02
    assert result.components["Cn"]["rudder"] < -0.02
    base = f16_model.evaluate(alpha=5.0, V=500.0)
    assert result.components["Cm"]["basic"] < base.components["Cm"]["basic"] - 0.05


def test_sideslip_corrections_take_beta_in_degrees(f16_model, voted_tables) -> None:
    assert f16_model.database.tables["dCn_beta"].unit == "1/deg"
    result = f16_model.evaluate(alpha=25.0, beta=10.0, V=500.0)
    expected = voted_tables["dCn_beta"].values[voted_tables["dCn_beta"].breakpoints[0] == 25.0]
    assert result.components["Cn"]["sideslip_correction"] == pytest.approx(expected[0] * 10.0)


def test_rotary_term_is_continuous_at_zero_sideslip(f16_model) -> None:
    table = f16_model.database.tables["Cl_rotary"]
    at_zero = table.values[:, :, 0]
    np.testing.assert_allclose(at_zero, -at_zero[:, ::-1], atol=1e-15)  # T(a,W,0) = -T(a,-W,0)
    for beta_side in (1e-9, -1e-9):
        result = f16_model.evaluate(alpha=30.0, beta=beta_side, p=0.3, r=0.4, V=300.0)
        if beta_side > 0:
            first = result.total["Cl"]
        else:
            assert result.total["Cl"] == pytest.approx(first, abs=1e-9)


def test_continuous_over_the_whole_envelope(f16_model) -> None:
    """Fine alpha and beta scans: no step larger than the data's own cell-to-cell changes."""
    alpha = np.linspace(-80, 90, 3401)
    for beta in (-30.0, -7.0, 0.0, 3.0, 22.0):
        for dh in (-25.0, 0.0, 17.0):
            result = f16_model.evaluate(
                alpha=alpha,
                beta=beta,
                dh=dh,
                da=-9.0,
                dr=12.0,
                dlef=10.0,
                p=0.2,
                q=0.1,
                r=-0.2,
                V=400.0,
            )
            for c in COEFFICIENTS:
                steps = np.abs(np.diff(result.total[c]))
                # A 0.05 deg step of a piecewise-linear function of alpha changes it by at most
                # 0.05/5 of the largest change between two alpha breakpoints 5 deg apart.
                cells = np.abs(
                    np.diff(
                        f16_model.evaluate(
                            alpha=np.array(
                                [
                                    -80,
                                    -70,
                                    -60,
                                    -50,
                                    -40,
                                    -30,
                                    -20,
                                    -15,
                                    -10,
                                    -5,
                                    0,
                                    5,
                                    10,
                                    15,
                                    20,
                                    25,
                                    30,
                                    35,
                                    40,
                                    45,
                                    50,
                                    55,
                                    60,
                                    70,
                                    80,
                                    90.0,
                                ]
                            ),
                            beta=beta,
                            dh=dh,
                            da=-9.0,
                            dr=12.0,
                            dlef=10.0,
                            p=0.2,
                            q=0.1,
                            r=-0.2,
                            V=400.0,
                        ).total[c]
                    )
                )
                assert steps.max() <= cells.max() * 0.05 / 5.0 * 1.01 + 1e-9, (c, beta, dh)
    beta = np.linspace(-30, 30, 2401)
    for alpha_value in (-60.0, 10.0, 37.0, 85.0):
        result = f16_model.evaluate(alpha=alpha_value, beta=beta, da=7.0, p=0.3, r=0.2, V=350.0)
        for c in COEFFICIENTS:
            assert np.max(np.abs(np.diff(result.total[c]))) < 0.01, (c, alpha_value)
    assert not np.any(np.isnan(result.total["Cl"]))


def test_outside_the_envelope_clamps_and_flags(f16_model) -> None:
    result = f16_model.evaluate(
        alpha=np.array([10.0, 95.0, -85.0]), beta=np.array([0, 40, 0]), V=500.0
    )
    assert list(result.outside_envelope) == [False, True, True]
    assert np.all(np.isfinite(result.total["CZ"]))
    edge = f16_model.evaluate(alpha=90.0, beta=30.0, V=500.0)
    assert result.total["CZ"][1] == pytest.approx(edge.total["CZ"])
    text = f16_model.describe_flags(int(result.flags[1]))
    assert any("alpha outside" in t for t in text) and any("beta outside" in t for t in text)


def test_estimated_regions_are_flagged_in_provenance(f16_model) -> None:
    tables = f16_model.database.tables
    assert "estimated" in tables["CZ_basic"].provenance
    assert tables["Cl_rotary"].provenance["method"] == "estimated"
    lef = tables["dCZ_lef"]
    assert np.all(lef.values[lef.axes[0].values >= 60.0] == 0.0)
    assert np.all(np.abs(f16_model.evaluate(alpha=-80.0, V=500).total["CZ"]) > 1.5)
