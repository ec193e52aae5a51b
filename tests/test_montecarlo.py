"""Monte Carlo replays: the dispersion against its declared statistics, reproducibility on every
executor (bit for bit), and the command."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from concurrent.futures import Executor
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from highalpha.aero import AeroModel
from highalpha.cli import app
from highalpha.flight import read_record
from highalpha.parallel import SerialExecutor, resolve_executor
from highalpha.synthetic import bundled_campaign
from highalpha.validation.montecarlo import (
    Dispersion,
    DispersionError,
    TableSpread,
    dispersed_model,
    dispersion_from,
    draw,
    load_dispersion,
    run_montecarlo,
    run_seed,
)

RECORD = ("F01", "TP01")  # a pitch doublet in the linear range: every replay stays finite


def test_run_seeds_are_the_spawned_children() -> None:
    root = np.random.SeedSequence(1234)
    for k, child in enumerate(root.spawn(5)):
        assert np.array_equal(child.generate_state(4), run_seed(1234, k).generate_state(4))


def test_declared_dispersion_has_its_sigmas(f16_model: AeroModel) -> None:
    """Mean and standard deviation of N draws: within 3 standard errors of the declared ones
    (the mean's standard error sigma/sqrt(N), the standard deviation's sigma/sqrt(2N))."""
    declared = Dispersion(
        tables={"CZ_basic": TableSpread("sigma", 0.02), "Cl_basic": TableSpread("band", 0.003)},
        mass={"weight": 300.0, "xcg": 0.005},
        sensors={"alpha_vane": 0.1},
    )
    spread = dispersion_from(f16_model, declared)
    n = 4000
    draws = [draw(spread, run_seed(7, k)) for k in range(n)]
    samples = {
        "CZ_basic": (np.array([float(d.tables["CZ_basic"]) for d in draws]), 0.02),
        "Cl_basic": (np.array([float(d.tables["Cl_basic"]) for d in draws]), 0.003 / math.sqrt(3)),
        "weight": (np.array([d.mass["weight"] for d in draws]), 300.0),
        "xcg": (np.array([d.mass["xcg"] for d in draws]), 0.005),
        "alpha_vane": (np.array([d.sensors["alpha_vane"] for d in draws]), 0.1),
    }
    for name, (values, sigma) in samples.items():
        assert abs(values.mean()) < 3.0 * sigma / math.sqrt(n), name
        assert abs(values.std() - sigma) < 3.0 * sigma / math.sqrt(2 * n), name
    band = samples["Cl_basic"][0]
    assert band.min() >= -0.003 and band.max() <= 0.003
    # the dispersed model's table is the base table plus the draw, exactly
    one = draws[0]
    model = dispersed_model(f16_model, spread, one)
    base = f16_model.database.tables["CZ_basic"].values
    assert np.array_equal(
        model.database.tables["CZ_basic"].values, base + float(one.tables["CZ_basic"])
    )


def test_a_fit_disperses_its_changed_cells_by_their_sigmas(f16_model: AeroModel) -> None:
    table = f16_model.database.tables["CZ_basic"]
    at = []
    for flat in (7, 23):  # two distinct cells
        index = np.unravel_index(flat, table.values.shape)
        pairs = zip(table.axes, index, strict=True)
        at.append({axis.variable: float(axis.values[i]) for axis, i in pairs})
    cells = [
        {"at": at[0], "correction": 0.01, "sigma": 0.004},
        {"at": at[1], "correction": -0.02, "sigma": 0.009},
    ]
    fitted = AeroModel(
        f16_model.database.derive(
            "fitted", edits=[{"kind": "add_table", "table": "CZ_basic", "cells": cells}]
        )
    )
    spread = dispersion_from(fitted)
    assert spread.tables["CZ_basic"].kind == "cells" and set(spread.tables) == {"CZ_basic"}
    n = 4000
    offsets = np.array([draw(spread, run_seed(11, k)).tables["CZ_basic"] for k in range(n)])
    for column, sigma in zip(offsets.T, (0.004, 0.009), strict=True):
        assert abs(column.mean()) < 3.0 * sigma / math.sqrt(n)
        assert abs(column.std() - sigma) < 3.0 * sigma / math.sqrt(2 * n)
    changed = dispersed_model(fitted, spread, draw(spread, run_seed(11, 0)))
    difference = changed.database.tables["CZ_basic"].values - table.values
    assert np.count_nonzero(difference) == 2


def test_nothing_to_disperse_is_refused(f16_model: AeroModel, tmp_path: Path) -> None:
    with pytest.raises(DispersionError, match="nothing to disperse"):
        dispersion_from(f16_model)
    bad = tmp_path / "bad.yaml"
    bad.write_text("tables:\n  CZ_basic: -0.1\n")
    with pytest.raises(DispersionError, match=">= 0"):
        load_dispersion(bad)
    bad.write_text("tables:\n  CZ_nothing: 0.1\n")
    with pytest.raises(DispersionError, match="no table 'CZ_nothing'"):
        dispersion_from(f16_model, load_dispersion(bad))


DECLARED = """\
tables:
  CZ_basic: 0.01
  Cm_basic: {band: 0.004}
mass:
  weight: 300.0
  xcg: 0.005
sensors:
  alpha_vane: 0.1
  dh: 0.1
"""


@pytest.fixture(scope="module")
def record_path() -> Path:
    return bundled_campaign() / RECORD[0] / RECORD[1] / "record.parquet"


@pytest.fixture(scope="module")
def setting(f16_model: AeroModel, record_path: Path, tmp_path_factory) -> tuple:
    path = tmp_path_factory.mktemp("mc") / "dispersion.yaml"
    path.write_text(DECLARED)
    record = read_record(record_path)
    first = record.window(None, record.time[0] + 10.0)  # two 5 s segments: a short run
    return first, dispersion_from(f16_model, load_dispersion(path))


def percentiles_of(result) -> dict[str, np.ndarray]:
    return {name: bands.copy() for name, bands in result.percentiles().items()}


def assert_same(a, b) -> None:
    pa, pb = percentiles_of(a), percentiles_of(b)
    assert list(pa) == list(pb)
    for name in pa:  # byte for byte
        assert np.array_equal(pa[name].view(np.uint8), pb[name].view(np.uint8)), name
    assert np.array_equal(a.passed, b.passed)
    assert a.probability_outside() == b.probability_outside()


@pytest.fixture(scope="module")
def cluster() -> Iterator[Executor]:
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
            host="127.0.0.1",
        ) as local,
        distributed.Client(local) as client,
    ):  # fmt: skip
        yield client.get_executor()


def _runs(setting, model, n, executor, batch_size=None):
    record, spread = setting
    return run_montecarlo(
        record, model, spread, n, seed=2024, executor=executor, batch_size=batch_size
    )


def test_montecarlo_is_the_same_on_every_executor(setting, f16_model, cluster) -> None:
    n = 40
    serial = _runs(setting, f16_model, n, SerialExecutor())
    assert serial.n == n and serial.runs["alpha"].shape[0] == n
    # the runs differ (the dispersion acts) and the envelope brackets its median
    low, median, high = serial.percentiles()["alpha"]
    assert np.all(low <= median) and np.all(median <= high) and np.any(high - low > 0.0)
    with resolve_executor(2) as pool:
        assert_same(serial, _runs(setting, f16_model, n, pool, batch_size=3))
    assert_same(serial, _runs(setting, f16_model, n, cluster, batch_size=7))


@pytest.mark.slow
def test_a_thousand_replays_are_the_same_on_a_pool_and_a_cluster(
    setting, f16_model, cluster
) -> None:
    n = 1000
    record, spread = setting
    short = (record.window(None, record.time[0] + 5.0), spread)  # one 5 s segment per run
    with resolve_executor(2) as pool:
        local = _runs(short, f16_model, n, pool)
    assert_same(local, _runs(short, f16_model, n, cluster))
    outside = local.probability_outside()
    assert 0.0 <= outside["any"] <= 1.0 and outside["any_sigma"] <= 0.5 / math.sqrt(n) + 1e-12


def test_montecarlo_command(record_path: Path, tmp_path: Path) -> None:
    dispersion = tmp_path / "dispersion.yaml"
    dispersion.write_text(DECLARED)
    out = tmp_path / "mc"
    args = ["montecarlo", str(record_path), "--out", str(out), "--runs", "3"]
    args += ["--dispersion", str(dispersion), "--workers", "1", "--json"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["runs"] == 3 and (out / "envelopes.png").exists()
    envelopes = (out / "envelopes.csv").read_text().splitlines()
    assert envelopes[0].startswith("time,alpha.flight,alpha.p5,alpha.p50,alpha.p95")
    again = CliRunner().invoke(app, [*args[:3], str(tmp_path / "mc2"), *args[4:]])
    assert again.exit_code == 0
    assert (tmp_path / "mc2" / "envelopes.csv").read_text() == "\n".join(envelopes) + "\n"
    refused = CliRunner().invoke(app, ["montecarlo", str(record_path), "--out", str(out)])
    assert refused.exit_code == 1 and "exists" in refused.output
