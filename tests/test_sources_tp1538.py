"""Tests of the TP-1538 transcription readers and the 2-of-3 vote.

References are independent of the readers: the cross-source notes CSVs in ../shared, and
values parsed here straight from the raw files with their own small parsers.
"""

from __future__ import annotations

import csv
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from highalpha.builders.tp1538 import (
    SourceFormatError,
    SourceTable,
    VoteError,
    read_mscsim,
    read_umn,
    read_usu,
    remove_umn_beta0_offsets,
    vote,
)

# Folders and files of the TP-1538 transcriptions (under the tp1538_dir fixture's folder).
UMN = "umn_dat"
USU = "usu_csv"
MSCSIM = "mscsim_xml/f16_fdm.xml"
NOTES = "notes"

# Breakpoints written out from the report (deg)
ALPHA1 = [-20, -15, -10, -5, 0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 70, 80, 90]
ALPHA2 = [-20, -15, -10, -5, 0, 5, 10, 15, 20, 25, 30, 35, 40, 45]
BETA1 = [-30, -25, -20, -15, -10, -8, -6, -4, -2, 0, 2, 4, 6, 8, 10, 15, 20, 25, 30]
DH1 = [-25, -10, 0, 10, 25]
DH2 = [-25, 0, 25]
DH_DS = [-25, -10, 0, 10, 15, 20, 25]

EXPECTED_GRIDS: dict[str, tuple[tuple[str, list[int]], ...]] = {
    "CX_basic": (("alpha", ALPHA1), ("beta", BETA1), ("dh", DH1)),
    "CZ_basic": (("alpha", ALPHA1), ("beta", BETA1), ("dh", DH1)),
    "Cm_basic": (("alpha", ALPHA1), ("beta", BETA1), ("dh", DH1)),
    "CY_basic": (("alpha", ALPHA1), ("beta", BETA1)),
    "Cn_basic": (("alpha", ALPHA1), ("beta", BETA1), ("dh", DH2)),
    "Cl_basic": (("alpha", ALPHA1), ("beta", BETA1), ("dh", DH2)),
    **{f"{c}_lef": (("alpha", ALPHA2), ("beta", BETA1)) for c in "CX CZ Cm CY Cn Cl".split()},
    **{f"{c}_da20": (("alpha", ALPHA1), ("beta", BETA1)) for c in "CY Cn Cl".split()},
    **{f"{c}_da20_lef": (("alpha", ALPHA2), ("beta", BETA1)) for c in "CY Cn Cl".split()},
    **{f"{c}_dr30": (("alpha", ALPHA1), ("beta", BETA1)) for c in "CY Cn Cl".split()},
    **{d: (("alpha", ALPHA1),) for d in "CXq CZq Cmq CYp CYr Cnp Cnr Clp Clr".split()},
    **{f"d{d}_lef": (("alpha", ALPHA2),) for d in "CXq CZq Cmq CYp CYr Cnp Cnr Clp Clr".split()},
    **{
        d: (("alpha", ALPHA1),) for d in "dCX_sb dCZ_sb dCm_sb dCm dCn_beta dCl_beta dCn_da".split()
    },
    "eta_dh": (("dh", DH1),),
    "dCm_ds": (("alpha", ALPHA1), ("dh", DH_DS)),
}

# mscsim tag in the discrepancy CSV -> (canonical table, dh of the tag or None)
CSV_TAG_TO_TABLE = {
    "cx_dh_n25": ("CX_basic", -25.0),
    "cz_dh_n25": ("CZ_basic", -25.0),
    "cz_dh_n10": ("CZ_basic", -10.0),
    "cm_dh_n10": ("Cm_basic", -10.0),
    "cn_dh_n25": ("Cn_basic", -25.0),
    "cl_dh_n25": ("Cl_basic", -25.0),
    "cl_dh_p25": ("Cl_basic", 25.0),
    "cz_lef": ("CZ_lef", None),
    "cy_da_20": ("CY_da20", None),
    "cy_da_20_lef": ("CY_da20_lef", None),
    "cy_dr_30": ("CY_dr30", None),
    "cl_da_20": ("Cl_da20", None),
    "cl_da_20_lef": ("Cl_da20_lef", None),
    "cm_q": ("Cmq", None),
    "cn_r": ("Cnr", None),
    "cn_p": ("Cnp", None),
    "cl_p": ("Clp", None),
    "cy_r": ("CYr", None),
}

# UMN file in the offsets CSV -> canonical table
UMN_FILE_TO_TABLE = {
    "CN0120_ALPHA1_BETA1_DH2_501.dat": "Cn_basic",
    "CL0120_ALPHA1_BETA1_DH2_601.dat": "Cl_basic",
    "CY0320_ALPHA1_BETA1_401.dat": "CY_basic",
    "CY0820_ALPHA2_BETA1_402.dat": "CY_lef",
    "CN0820_ALPHA2_BETA1_502.dat": "Cn_lef",
    "CL0820_ALPHA2_BETA1_602.dat": "Cl_lef",
    "CY0620_ALPHA1_BETA1_403.dat": "CY_da20",
    "CN0620_ALPHA1_BETA1_504.dat": "Cn_da20",
    "CL0620_ALPHA1_BETA1_604.dat": "Cl_da20",
    "CY0920_ALPHA2_BETA1_404.dat": "CY_da20_lef",
    "CN0920_ALPHA2_BETA1_505.dat": "Cn_da20_lef",
    "CL0920_ALPHA2_BETA1_605.dat": "Cl_da20_lef",
    "CY0720_ALPHA1_BETA1_405.dat": "CY_dr30",
    "CN0720_ALPHA1_BETA1_503.dat": "Cn_dr30",
    "CL0720_ALPHA1_BETA1_603.dat": "Cl_dr30",
}


@pytest.fixture(scope="module")
def voted(voted_tables):
    return voted_tables


@pytest.fixture(scope="module")
def raw_tables(tp1538_dir):
    return read_umn(tp1538_dir / UMN), read_usu(tp1538_dir / USU), read_mscsim(tp1538_dir / MSCSIM)


# ---- independent raw-file parsers (deliberately not the module's code) ----------------------


def raw_umn_cell(
    tp1538: Path, stem: str, alpha: float, beta: float | None = None, dh_index: int = 0
) -> float:
    """Value of a UMN file at a cell: alpha fastest, then beta, then dh."""
    tokens = (tp1538 / UMN / f"{stem}.dat").read_text().split()
    alphas = ALPHA2 if "ALPHA2" in stem else ALPHA1
    flat_index = alphas.index(alpha)
    if beta is not None:
        flat_index += len(alphas) * (BETA1.index(beta) + len(BETA1) * dh_index)
    return float(tokens[flat_index])


def raw_usu_cell(tp1538: Path, file: str, alpha: float, column: float | None = None) -> float:
    with (tp1538 / USU / file).open(newline="") as handle:
        rows = list(csv.reader(handle))
    header = [float(c) for c in rows[0][1:]] if column is not None else None
    for row in rows[1:]:
        if float(row[0]) == alpha:
            return float(row[1 if header is None else 1 + header.index(column)])
    raise AssertionError(f"alpha {alpha} not in {file}")


def raw_mscsim_cell(tp1538: Path, tag: str, alpha: float, column: float | None = None) -> float:
    text = (tp1538 / MSCSIM).read_text(encoding="utf-8")
    body = re.search(rf"<{tag}>(.*?)</{tag}>", text, re.DOTALL).group(1)
    lines = [line.split() for line in body.strip().splitlines()]
    if column is None:
        rows = lines
    else:
        header, rows = [float(t) for t in lines[0]], lines[1:]
    for row in rows:
        if float(row[0]) == alpha:
            return float(row[1 if column is None else 1 + header.index(column)])
    raise AssertionError(f"alpha {alpha} not in <{tag}>")


# ---- tests -------------------------------------------------------------------------------


def test_every_table_has_report_grid(voted):
    assert set(voted) == set(EXPECTED_GRIDS)
    for name, grid in EXPECTED_GRIDS.items():
        table = voted[name]
        assert table.axes == tuple(axis for axis, _ in grid), name
        for (_, points), found in zip(grid, table.breakpoints, strict=True):
            np.testing.assert_array_equal(found, np.array(points, dtype=float), err_msg=name)
        assert table.values.shape == tuple(len(points) for _, points in grid), name
        assert np.all(np.isfinite(table.values)), name


def test_sources_per_table(voted):
    single_usu = {"dCX_sb", "dCZ_sb", "dCm_sb", "dCn_da"}
    for name, table in voted.items():
        if name in single_usu:
            expected = {"usu"}
        elif name == "dCm_ds":
            expected = {"usu", "mscsim"}
        else:
            expected = {"umn", "usu", "mscsim"}
        assert set(table.sources) == expected, name
    for name in ("dCX_sb", "dCZ_sb", "dCm_sb"):
        assert any("TN D-8176" in note for note in voted[name].notes), name
        assert any("single source" in note for note in voted[name].notes), name
    assert any("CM1020" in note for note in voted["dCm"].notes)


def test_vote_reproduces_discrepancy_list(voted, tp1538_dir):
    with (tp1538_dir / NOTES / "cross_source_cell_discrepancies.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 67
    expected = {}
    for row in rows:
        name, dh = CSV_TAG_TO_TABLE[row["mscsim_tag"]]
        point = {"alpha": float(row["alpha_deg"])}
        if row["beta_deg"]:
            point["beta"] = float(row["beta_deg"])
        if dh is not None:
            point["dh"] = dh
        key = (name, tuple(sorted(point.items())))
        values = {
            "umn": float(row["UMN(debiased if lateral)"]),
            "usu": float(row["USU"]),
            "mscsim": float(row["mscsim"]),
        }
        pair = frozenset(s.lower() for s in row["agreeing_pair"].split("="))
        expected[key] = (values, pair)

    found = {}
    for name, table in voted.items():
        for resolution in table.resolutions:
            found[(name, tuple(sorted(resolution.point.items())))] = resolution
    assert set(found) == set(expected)
    for key, (values, pair) in expected.items():
        resolution = found[key]
        assert frozenset(resolution.agreeing) == pair, key
        for source, value in values.items():
            assert resolution.values[source] == pytest.approx(value, abs=1e-9), (key, source)
        majority_value = values[next(iter(pair))]
        assert resolution.chosen == pytest.approx(majority_value, abs=1e-12), key
        # the voted table holds the chosen value at that cell
        table = voted[key[0]]
        index = tuple(
            int(np.flatnonzero(points == resolution.point[axis])[0])
            for axis, points in zip(table.axes, table.breakpoints, strict=True)
        )
        assert table.values[index] == resolution.chosen


@pytest.mark.parametrize(
    ("name", "point", "expected", "raw"),
    [
        # USU slips outvoted: raw UMN/mscsim values vs the literal report value
        ("CZ_basic", (50, 10, -10), -2.129, ("umn", "CZ0120_ALPHA1_BETA1_DH1_301", 1)),
        ("Cm_basic", (10, 4, -10), 0.053, ("mscsim", "cm_dh_n10")),
        ("Cl_basic", (30, 30, -25), -0.0943, ("mscsim", "cl_dh_n25")),
        # mscsim slip outvoted (0.157 in the XML)
        ("CY_da20", (-15, 0), 0.0157, ("usu", "26_C_Y,d_a=20(a,b).csv")),
        # plain cells, asymmetric in alpha/beta so that a transposition would show
        ("CX_basic", (-15, -30, -25), -0.1714, ("usu", "01_C_X(a,b,d_h=-25).csv")),
        ("CX_basic", (30, 6, -25), 0.1379, ("umn", "CX0120_ALPHA1_BETA1_DH1_201", 0)),
        ("CX_lef", (-15, -30), -0.0314, ("mscsim", "cx_lef")),
        ("Cmq", (70,), -3.5, ("usu", "22_C_m_q(a).csv")),
        ("Clp", (45,), -0.1, ("mscsim", "cl_p")),
        ("CXq", (70,), 3.43, ("umn", "CX1120_ALPHA1_204")),
        ("dCm_ds", (50, 0), 0.105, ("mscsim", "delta_cm_ds")),
        ("dCm_ds", (70, 15), 0.02875, ("usu", "23_DC_m,ds(a,d_h).csv")),
        ("dCX_sb", (20,), -0.1827, ("usu", "07_DC_X,sb(a).csv")),
        ("dCn_da", (10,), 0.00016, ("usu", "37_DC_n_d_a(a).csv")),
        ("dCn_beta", (25,), -0.0008, ("umn", "CN9999_ALPHA1_brett")),
    ],
)
def test_spot_cells_against_raw_files(voted, name, point, expected, raw, tp1538_dir):
    table = voted[name]
    index = tuple(
        int(np.flatnonzero(points == value)[0])
        for points, value in zip(table.breakpoints, point, strict=True)
    )
    assert table.values[index] == pytest.approx(expected, abs=1e-12)
    source, locator, *extra = raw
    if source == "umn":
        beta = point[1] if len(point) > 1 else None
        raw_value = raw_umn_cell(tp1538_dir, locator, point[0], beta, *extra)
    elif source == "usu":
        raw_value = raw_usu_cell(
            tp1538_dir, locator, point[0], point[1] if len(point) > 1 else None
        )
    else:
        raw_value = raw_mscsim_cell(
            tp1538_dir, locator, point[0], point[1] if len(point) > 1 else None
        )
    assert raw_value == pytest.approx(expected, abs=1e-12)


def test_known_slips_seen_in_raw_files(tp1538_dir):
    assert raw_usu_cell(tp1538_dir, "09_C_Z(a,b,d_h=-10).csv", 50, 10) == -2.192
    assert raw_usu_cell(tp1538_dir, "16_C_m(a,b,d_h=-10).csv", 10, 4) == 0.051
    assert raw_usu_cell(tp1538_dir, "39_C_l(a,b,d_h=-25).csv", 30, 30) == -0.0843
    assert raw_mscsim_cell(tp1538_dir, "cy_da_20", -15, 0) == 0.157
    assert raw_umn_cell(tp1538_dir, "CM1120_ALPHA1_104", 70) == 6.82


def test_eta_dh(voted):
    np.testing.assert_array_equal(voted["eta_dh"].values, [1.0, 1.0, 1.0, 1.0, 0.95])


def test_umn_reader_order_matches_flat_file(raw_tables, tp1538_dir):
    umn, _, _ = raw_tables
    for name, stem in (
        ("CX_basic", "CX0120_ALPHA1_BETA1_DH1_201"),
        ("Cn_basic", "CN0120_ALPHA1_BETA1_DH2_501"),
        ("CZ_lef", "CZ0820_ALPHA2_BETA1_302"),
    ):
        flat = np.array((tp1538_dir / UMN / f"{stem}.dat").read_text().split(), dtype=float)
        shape = umn[name].values.shape
        ia, ib, *idh = np.indices(shape)
        flat_index = ia + shape[0] * ib + shape[0] * shape[1] * (idh[0] if idh else 0)
        np.testing.assert_array_equal(umn[name].values, flat[flat_index])


def test_umn_offsets_match_notes(raw_tables, tp1538_dir):
    umn, usu, _ = raw_tables
    debiased, offsets = remove_umn_beta0_offsets(umn)
    with (tp1538_dir / NOTES / "umn_lateral_beta0_offsets.csv").open(newline="") as handle:
        reader = csv.reader(handle)
        next(reader)
        rows = list(reader)
    assert set(offsets) == set(UMN_FILE_TO_TABLE.values())
    seen = set()
    for umn_file, dh_index, alpha, offset, max_residual in rows:
        name = UMN_FILE_TO_TABLE[umn_file]
        table = umn[name]
        ia = int(np.flatnonzero(table.breakpoints[0] == float(alpha))[0])
        removed = offsets[name][ia] if dh_index == "" else offsets[name][ia, int(dh_index)]
        assert removed == pytest.approx(float(offset), abs=1e-12), (umn_file, dh_index, alpha)
        residual = debiased[name].values[ia] - usu[name].values[ia]
        if dh_index != "":
            residual = residual[:, int(dh_index)]
        assert np.abs(residual).max() == pytest.approx(float(max_residual), abs=1e-9)
        seen.add((name, dh_index, ia))
    # every alpha of every debiased table (and every dh) is listed in the notes
    assert len(seen) == sum(o.size for o in offsets.values())


def test_lateral_tables_zero_at_beta0(voted):
    beta0 = BETA1.index(0)
    for name in ("CY_basic", "Cn_basic", "Cl_basic", "CY_lef", "Cn_lef", "Cl_lef"):
        assert np.all(voted[name].values[:, beta0] == 0.0), name
        assert any("beta=0 offset removed" in note for note in voted[name].notes), name


def test_damping_outliers_lose_to_usu_mscsim(voted):
    for name, count in (("Cmq", 9), ("Cnr", 9), ("Cnp", 13), ("Clp", 10)):
        resolutions = voted[name].resolutions
        assert len(resolutions) == count, name
        assert all(set(r.agreeing) == {"usu", "mscsim"} for r in resolutions), name
    assert all(r.point["alpha"] >= 25 for r in voted["Cmq"].resolutions)


def test_mscsim_speed_brake_kept_apart(raw_tables, tp1538_dir):
    _, usu, mscsim = raw_tables
    assert "dCX_sb" not in mscsim
    tn = mscsim["dCX_sb_tnd8176"]
    np.testing.assert_array_equal(tn.breakpoints[0], np.array(ALPHA1[2:], dtype=float))
    assert tn.values[0] == raw_mscsim_cell(tp1538_dir, "delta_cx_sb", -10)
    with pytest.raises(VoteError, match="grid"):
        vote({"usu": usu["dCX_sb"], "mscsim": tn})


def test_umn_unmapped_file_not_read(raw_tables):
    umn, _, _ = raw_tables
    assert all("CM1020" not in table.locator for table in umn.values())


def test_malformed_umn_file_names_file(tmp_path, tp1538_dir):
    copy = tmp_path / "umn_dat"
    shutil.copytree(tp1538_dir / UMN, copy)
    target = copy / "CZ0120_ALPHA1_BETA1_DH1_301.dat"
    target.write_text(" ".join(target.read_text().split()[:-1]))  # one value short
    with pytest.raises(ValueError, match=r"CZ0120_ALPHA1_BETA1_DH1_301\.dat"):
        read_umn(copy)
    target.write_text("0.1 abc")
    with pytest.raises(SourceFormatError, match=r"CZ0120_ALPHA1_BETA1_DH1_301\.dat.*'abc'"):
        read_umn(copy)
    target.unlink()
    with pytest.raises(SourceFormatError, match=r"CZ0120_ALPHA1_BETA1_DH1_301\.dat"):
        read_umn(copy)


def test_malformed_usu_file_names_file(tmp_path, tp1538_dir):
    copy = tmp_path / "usu_csv"
    shutil.copytree(tp1538_dir / USU, copy)
    target = copy / "22_C_m_q(a).csv"
    target.write_text(target.read_text().replace("-6.84", "-6,84", 1))  # extra column
    with pytest.raises(ValueError, match=re.escape("22_C_m_q(a).csv")):
        read_usu(copy)
    target = copy / "24_C_Y(a,b).csv"
    lines = target.read_text().splitlines()
    target.write_text("\n".join([lines[0], *lines[2:]]))  # alpha -20 row dropped
    with pytest.raises(SourceFormatError, match=re.escape("24_C_Y(a,b).csv")):
        read_usu(copy)


def test_malformed_mscsim_file_names_file(tmp_path, tp1538_dir):
    text = (tp1538_dir / MSCSIM).read_text(encoding="utf-8")
    broken = tmp_path / "f16_fdm.xml"
    broken.write_text(text.replace("-0.1714  -0.1765", "-0.1714", 1), encoding="utf-8")
    with pytest.raises(ValueError, match=r"f16_fdm\.xml <cx_dh_n25>"):
        read_mscsim(broken)
    broken.write_text(text.replace("</cx_q>", "", 1), encoding="utf-8")
    with pytest.raises(SourceFormatError, match=r"f16_fdm\.xml"):
        read_mscsim(broken)


# ---- vote on synthetic tables ------------------------------------------------------------


def _table(values, source, name="T"):
    alpha = np.array([0.0, 10.0])
    beta = np.array([-5.0, 0.0, 5.0])
    return SourceTable(name, ("alpha", "beta"), (alpha, beta), np.array(values), source, source)


BASE = [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]]


def test_vote_majority_and_priority():
    odd = [[0.1, 0.2, 0.3], [0.4, 0.9, 0.6]]
    near = [[0.1 + 2e-5, 0.2, 0.3], [0.4, 0.5, 0.6]]  # within tolerance everywhere
    result = vote(
        {"umn": _table(near, "umn"), "usu": _table(BASE, "usu"), "mscsim": _table(odd, "mscsim")}
    )
    np.testing.assert_array_equal(result.values, BASE)  # USU supplies agreeing values
    assert len(result.resolutions) == 1
    resolution = result.resolutions[0]
    assert resolution.point == {"alpha": 10.0, "beta": 0.0}
    assert resolution.agreeing == ("usu", "umn")
    assert resolution.chosen == 0.5
    assert resolution.values == {"usu": 0.5, "mscsim": 0.9, "umn": 0.5}
    assert not result.values.flags.writeable


def test_vote_two_sources_disagree_raises():
    odd = [[0.1, 0.2, 0.3], [0.4, 0.9, 0.6]]
    with pytest.raises(VoteError, match=r"no majority.*'alpha': 10\.0, 'beta': 0\.0"):
        vote({"usu": _table(BASE, "usu"), "mscsim": _table(odd, "mscsim")})


def test_vote_three_way_split_and_chain_raise():
    a = [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]]
    b = [[0.1, 0.2, 0.3], [0.4, 0.5 + 4e-5, 0.6]]
    c = [[0.1, 0.2, 0.3], [0.4, 0.5 + 8e-5, 0.6]]  # a~b, b~c, a!~c
    with pytest.raises(VoteError, match="ambiguous"):
        vote({"umn": _table(a, "umn"), "usu": _table(b, "usu"), "mscsim": _table(c, "mscsim")})
    c = [[0.1, 0.2, 0.3], [0.4, 0.7, 0.6]]
    b = [[0.1, 0.2, 0.3], [0.4, 0.6, 0.6]]
    with pytest.raises(VoteError, match="no majority"):
        vote({"umn": _table(a, "umn"), "usu": _table(b, "usu"), "mscsim": _table(c, "mscsim")})


def test_vote_single_source_is_noted():
    result = vote({"usu": _table(BASE, "usu")})
    np.testing.assert_array_equal(result.values, BASE)
    assert result.resolutions == ()
    assert "single source" in result.notes[0]


def test_source_table_rejects_bad_shape():
    with pytest.raises(ValueError, match="shape"):
        _table([[0.1, 0.2], [0.3, 0.4]], "usu")
