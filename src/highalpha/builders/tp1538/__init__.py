"""Readers for three transcriptions of NASA TP-1538 Table III and a cell-by-cell 2-of-3 vote.

NASA TP-1538 (Nguyen et al., 1979) tabulates the low-speed F-16 aerodynamic data used by most
public high-angle-of-attack F-16 models.  Three independent transcriptions exist:

``umn``
    The University of Minnesota ("hifi", R. S. Russell) ``.dat`` files: whitespace-separated
    numbers without a header, flattened with alpha varying fastest, then beta, then dh.  Its
    lateral statics carry an alpha-wise constant at beta = 0 that the other two do not (see
    :func:`remove_umn_beta0_offsets`), and a few damping entries are known outliers.
``usu``
    The Utah State University AeroLab digitization (workbook sheets exported to CSV): alpha rows
    and beta (or dh) columns with a header row; one CSV per sheet table.
``mscsim``
    MScSim ``f16_fdm.xml``: one XML element per table, a header row of beta (or dh) values then
    one row per alpha that starts with the alpha value; 1-D tables are ``alpha value`` rows.

Every table is returned as a :class:`SourceTable` on canonical axes ``("alpha", "beta", "dh")``
(subsets thereof) in degrees, values in C order over the axes.  :func:`vote` compares the
candidates cell by cell and keeps the value that at least two transcriptions agree on;
:func:`build_voted_tables` does the whole job for the ``data/tp1538`` folder and records every
disagreement as a :class:`Resolution`.

Conventions (all angles in degrees):

* ``*_basic`` tables are the TP-1538 C(alpha, beta, dh) tables; ``*_lef`` tables are the *total*
  coefficient at the other leading-edge-flap setting, as tabulated (the build-up uses
  ``C_lef - C_basic(dh=0)`` with the factor ``1 - dlef/25``).  Their alpha axis is also named
  ``"alpha"`` but spans -20..45 deg only.
* ``*_da20`` / ``*_dr30`` are the total coefficients with 20 deg aileron / 30 deg rudder.
* Damping derivatives are per unit ``q cbar / 2V`` or ``p b / 2V``, ``r b / 2V``; speed-brake
  increments per ``dsb / 60``; ``dCn_beta`` and ``dCl_beta`` per degree of beta (as the UMN
  ``nlplant.c`` uses them).
"""

from highalpha.builders.tp1538.mscsim import read_mscsim
from highalpha.builders.tp1538.tables import (
    ALPHA1,
    ALPHA2,
    BETA1,
    DH1,
    DH2,
    DH_DEEP_STALL,
    SOURCE_PRIORITY,
    TABLE_NAMES,
    Resolution,
    SourceFormatError,
    SourceTable,
    VotedTable,
    VoteError,
)
from highalpha.builders.tp1538.umn import UMN_UNMAPPED_FILES, read_umn, remove_umn_beta0_offsets
from highalpha.builders.tp1538.usu import read_usu
from highalpha.builders.tp1538.voting import build_voted_tables, vote

__all__ = [
    "ALPHA1",
    "ALPHA2",
    "BETA1",
    "DH1",
    "DH2",
    "DH_DEEP_STALL",
    "SOURCE_PRIORITY",
    "TABLE_NAMES",
    "UMN_UNMAPPED_FILES",
    "Resolution",
    "SourceFormatError",
    "SourceTable",
    "VoteError",
    "VotedTable",
    "build_voted_tables",
    "read_mscsim",
    "read_umn",
    "read_usu",
    "remove_umn_beta0_offsets",
    "vote",
]
