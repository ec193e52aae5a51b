"""The design set is brought up to the library: matching records kept, stale ones flown again."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from highalpha.database import load_database
from highalpha.synthetic.design import design_data, update_design_data, write_design_data


def test_update_keeps_matching_records_and_flies_stale_and_missing_ones(tmp_path: Path) -> None:
    database = load_database("f16")
    assert write_design_data(tmp_path, database, ["doublets-5", "doublets-10"]) == []
    flown = design_data(database, fly_missing=False, folder=tmp_path)
    # mark the stored slices (a kept record keeps the mark) and make doublets-10 stale (its
    # digest no longer that of the library's manoeuvre: it must be flown again)
    table = pd.read_parquet(tmp_path / "slices.parquet")
    marked = table["manoeuvre"] == "doublets-5"
    table.loc[marked, "alpha"] = table.loc[marked, "alpha"] + np.float32(1.0)
    table.to_parquet(tmp_path / "slices.parquet", index=False)
    document = json.loads((tmp_path / "design.json").read_text(encoding="utf-8"))
    document["records"]["doublets-10"]["digest"] = "stale"
    (tmp_path / "design.json").write_text(json.dumps(document), encoding="utf-8")

    names = ["doublets-5", "doublets-10", "doublets-15"]
    assert update_design_data(tmp_path, database, names) == []
    records = design_data(database, fly_missing=False, folder=tmp_path)
    assert list(records) == names  # the missing one added, nothing else
    assert records["doublets-10"].digest == flown["doublets-10"].digest
    kept = records["doublets-5"].slices["alpha"].to_numpy()
    # float32 storage: the mark is 1 deg exactly up to the rounding of a 5-deg float32
    np.testing.assert_allclose(kept - flown["doublets-5"].slices["alpha"], 1.0, atol=1e-5)
    # re-flown: the flight again, not the stored copy (same seed, same slices)
    np.testing.assert_allclose(
        records["doublets-10"].slices["alpha"], flown["doublets-10"].slices["alpha"], atol=0
    )
