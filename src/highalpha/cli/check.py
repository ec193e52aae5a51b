"""``highalpha check``: data compatibility of a record (sensor errors from the kinematics)."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Annotated

import pandas as pd
import typer

from highalpha.cli.common import JsonOption, fail, guarded, strict_json
from highalpha.flight import batch_ids, read_record
from highalpha.identification.reconstruction import corrected_record, reconstruct

__all__ = ["check"]


@guarded
def check(
    record: Annotated[Path, typer.Argument(help="Flight record file.")],
    out: Annotated[
        Path, typer.Option(help="New folder for the corrected record and the report.")
    ] = Path("check"),
    channel_map: Annotated[
        Path | None, typer.Option(help="Channel map (default: the record's sidecar).")
    ] = None,
    aircraft: Annotated[
        str | None, typer.Option(help="Aircraft data name or file (default: the record's).")
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Estimate the biases, scale factors and time shifts of the record's sensors from its
    kinematic consistency; write the corrected record (a new file) and the report."""
    if out.exists():
        fail(f"{out}: exists; the check writes to a new folder")
    loaded = read_record(record, channel_map)
    (identifier,) = batch_ids([loaded], [record])
    result = reconstruct(loaded, aircraft)
    corrected = corrected_record(loaded, result)
    text = strict_json(result.to_dict(identifier))
    staging = out.with_name(f".{out.name}.partial")
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir(parents=True)
    try:
        corrected.write(staging / "record.parquet")
        (staging / "check.json").write_text(text + "\n")
        residuals = pd.DataFrame({"time": loaded.time} | result.residuals)
        residuals.to_csv(staging / "residuals.csv", index=False)
        staging.rename(out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if as_json:
        typer.echo(text)
        return
    for name, estimate in result.estimates.items():
        parts = []
        if estimate.bias_sigma is not None:
            parts.append(f"bias {estimate.bias:.4g} +- {estimate.bias_sigma:.2g}")
        if estimate.scale_sigma is not None:
            parts.append(f"scale {estimate.scale:.4f} +- {estimate.scale_sigma:.2g}")
        if estimate.time_shift_determined:
            sigma = estimate.time_shift_sigma_s or 0.0
            parts.append(f"shift {estimate.time_shift_s:+.3g} +- {sigma:.2g} s")
        elif estimate.time_shift_determined is False:
            parts.append(f"shift not determined (1-sigma {estimate.time_shift_sigma_s:.2g} s)")
        typer.echo(f"{name:10s} {result.units[name]:8s} {', '.join(parts)}")
    for name, before in result.consistency_rms_before.items():
        after = result.consistency_rms_after[name]
        unit = result.units[f"consistency.{name}"]
        typer.echo(f"consistency {name}: rms {before:.4g} -> {after:.4g} {unit}")
    typer.echo(f"wrote {out}")
