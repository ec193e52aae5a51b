"""The cell-by-cell 2-of-3 vote between the TP-1538 transcriptions, and the whole voted set."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from highalpha.builders.tp1538.mscsim import read_mscsim
from highalpha.builders.tp1538.tables import (
    SOURCE_PRIORITY,
    TABLE_NAMES,
    TND8176_SUFFIX,
    Resolution,
    SourceTable,
    VotedTable,
    VoteError,
)
from highalpha.builders.tp1538.umn import UMN_UNMAPPED_FILES, read_umn, remove_umn_beta0_offsets
from highalpha.builders.tp1538.usu import read_usu

__all__ = ["build_voted_tables", "vote"]

# Vote
# --------------------------------------------------------------------------------------------


def _priority(source: str) -> tuple[int, str]:
    rank = SOURCE_PRIORITY.index(source) if source in SOURCE_PRIORITY else len(SOURCE_PRIORITY)
    return rank, source


def vote(candidates: Mapping[str, SourceTable], tolerance: float = 5e-5) -> VotedTable:
    """Vote cell by cell between transcriptions of one table.

    A cell is accepted when all candidates agree within `tolerance`.  Otherwise the value is
    the one of the unique majority: more than half of the candidates that agree pairwise within
    `tolerance`; the cell is recorded as a :class:`Resolution`.  The voted value is taken from
    the first agreeing source in :data:`SOURCE_PRIORITY` (never averaged, so printed values
    survive exactly).

    Parameters
    ----------
    candidates : mapping of str to SourceTable
        Source name -> its table; all on the same name, axes and breakpoints.
    tolerance : float, default 5e-5
        Largest absolute difference counted as agreement (half a unit of the 4th decimal).

    Returns
    -------
    VotedTable

    Raises
    ------
    VoteError
        No candidates, mismatched grids, or a cell without a unique majority (always the
        case when two candidates disagree).
    """
    if not candidates:
        raise VoteError("vote: no candidate tables")
    if not (tolerance >= 0.0 and math.isfinite(tolerance)):
        raise VoteError(f"vote: tolerance must be finite and >= 0, got {tolerance}")
    sources = sorted(candidates, key=_priority)
    first = candidates[sources[0]]
    for source in sources[1:]:
        other = candidates[source]
        same = (
            other.name == first.name
            and other.axes == first.axes
            and len(other.breakpoints) == len(first.breakpoints)
            and all(
                np.array_equal(a, b)
                for a, b in zip(other.breakpoints, first.breakpoints, strict=True)
            )
        )
        if not same:
            raise VoteError(
                f"vote {first.name}: {source} table ({other.name}, axes {other.axes}) is not on "
                f"the grid of {sources[0]} ({first.name}, axes {first.axes})"
            )
    name, n_sources = first.name, len(sources)
    stacked = np.stack([candidates[s].values for s in sources])
    # agree[i, j, cell]: sources i and j within tolerance at the cell
    agree = np.abs(stacked[:, None] - stacked[None, :]) <= tolerance
    unanimous = agree.all(axis=(0, 1))
    values = stacked[0].copy()  # highest-priority source where unanimous
    resolutions: list[Resolution] = []
    outvoted: dict[str, int] = {}
    for cell in map(tuple, np.argwhere(~unanimous)):
        cell_agree = agree[(slice(None), slice(None), *cell)]
        majorities = set()
        for i in range(n_sources):
            members = np.flatnonzero(cell_agree[i])
            is_clique = cell_agree[np.ix_(members, members)].all()
            if is_clique and 2 * members.size > n_sources:
                majorities.add(tuple(members.tolist()))
        point = {
            axis: float(points[index])
            for axis, points, index in zip(first.axes, first.breakpoints, cell, strict=True)
        }
        cell_values = {s: float(stacked[(k, *cell)]) for k, s in enumerate(sources)}
        if len(majorities) != 1:
            reason = "no majority" if not majorities else "ambiguous majority"
            raise VoteError(
                f"vote {name}: {reason} at {point}: {cell_values} (tolerance {tolerance:g})"
            )
        members = majorities.pop()
        agreeing = tuple(sources[k] for k in members)
        dissenting = tuple(s for s in sources if s not in agreeing)
        chosen = cell_values[agreeing[0]]
        values[cell] = chosen
        for s in dissenting:
            outvoted[s] = outvoted.get(s, 0) + 1
        note = (
            f"{'='.join(agreeing)} agree on {chosen:.6g}; "
            + ", ".join(f"{s} {cell_values[s]:.6g}" for s in dissenting)
            + " outvoted"
        )
        resolutions.append(Resolution(point, cell_values, chosen, agreeing, note))

    notes: list[str] = []
    if n_sources == 1:
        notes.append(f"single source ({sources[0]}): taken as transcribed, not cross-checked")
    elif not resolutions:
        notes.append(f"{'/'.join(sources)} agree at every cell within {tolerance:g}")
    else:
        notes.append(
            f"{len(resolutions)} of {values.size} cells resolved by majority of "
            f"{'/'.join(sources)} (tolerance {tolerance:g}); outvoted: "
            + ", ".join(
                f"{s} {k}" for s, k in sorted(outvoted.items(), key=lambda x: _priority(x[0]))
            )
        )
    return VotedTable(
        name=name,
        axes=first.axes,
        breakpoints=first.breakpoints,
        values=values,
        sources={s: candidates[s].locator for s in sources},
        resolutions=tuple(resolutions),
        notes=tuple(notes),
    )


# Context that the vote itself cannot know, attached to the table notes.
_TABLE_CONTEXT: dict[str, str] = {
    "Cmq": "UMN damping outliers (alpha >= 25 deg, e.g. Cmq(70) = +6.82) outvoted by USU/mscsim",
    "Cnr": "UMN damping outliers (9 alpha points) outvoted by USU/mscsim",
    "Cnp": "UMN damping outliers (13 alpha points) outvoted by USU/mscsim",
    "Clp": "UMN damping outliers (alpha >= 30 deg, e.g. Clp(45) = +0.594) outvoted by USU/mscsim",
    "dCn_da": "USU only: no UMN or mscsim counterpart",
    "dCm_ds": "UMN has no deep-stall table: voted between USU and mscsim only",
    "dCm": ("UMN CM1020_ALPHA1_103.dat not mapped: " + UMN_UNMAPPED_FILES["CM1020_ALPHA1_103.dat"]),
}


def build_voted_tables(data_dir: Path, tolerance: float = 5e-5) -> dict[str, VotedTable]:
    """Read the three transcriptions under `data_dir` and vote every TP-1538 table.

    UMN lateral statics are debiased first (:func:`remove_umn_beta0_offsets`); the MScSim
    speed-brake tables (NASA TN D-8176, alpha -10..90) are excluded.  Tables present in one
    source are taken as is, with a note.

    Parameters
    ----------
    data_dir : pathlib.Path
        The ``data/tp1538`` folder holding ``umn_dat/``, ``usu_csv/`` and
        ``mscsim_xml/f16_fdm.xml``.
    tolerance : float, default 5e-5
        Agreement tolerance passed to :func:`vote`.

    Returns
    -------
    dict of str to VotedTable
        Keyed by canonical name, in :data:`TABLE_NAMES` order.
    """
    data_dir = Path(data_dir)
    umn_raw = read_umn(data_dir / "umn_dat")
    umn, offsets = remove_umn_beta0_offsets(umn_raw)
    usu = read_usu(data_dir / "usu_csv")
    mscsim = read_mscsim(data_dir / "mscsim_xml" / "f16_fdm.xml")
    by_source = {"umn": umn, "usu": usu, "mscsim": mscsim}

    voted: dict[str, VotedTable] = {}
    for name in TABLE_NAMES:
        candidates = {s: tables[name] for s, tables in by_source.items() if name in tables}
        if not candidates:
            raise VoteError(f"{name}: no transcription provides it")
        table = vote(candidates, tolerance)
        notes = list(table.notes)
        if name in offsets:
            offset = offsets[name]
            notes.append(
                f"UMN beta=0 offset removed before the vote (alpha-wise constant, "
                f"max |offset| {np.abs(offset).max():.4g}; USU/mscsim are 0 at beta=0)"
            )
        tnd_name = f"{name}{TND8176_SUFFIX}"
        if tnd_name in mscsim:
            tnd_alpha = mscsim[tnd_name].breakpoints[0]
            notes.append(
                f"mscsim {mscsim[tnd_name].locator} excluded from the vote: NASA TN D-8176 data "
                f"({tnd_alpha.size} alpha points, {tnd_alpha.min():g}..{tnd_alpha.max():g} deg), "
                "not TP-1538"
            )
        if name in _TABLE_CONTEXT:
            notes.append(_TABLE_CONTEXT[name])
        voted[name] = VotedTable(
            name=table.name,
            axes=table.axes,
            breakpoints=table.breakpoints,
            values=table.values,
            sources=table.sources,
            resolutions=table.resolutions,
            notes=tuple(notes),
        )
    return voted
