"""Truth aircraft of synthetic flight tests: the VISTA truth database, the truth of a flight.

:func:`vista_truth_database` is the truth of the examples: the ``f16`` model changed the two ways
the 1997 F-16/VISTA low-speed flight tests found, normal force lowered (``CZ_basic`` + 0.25, i.e.
-CZ smaller) between 22.5 and 50 deg alpha, and the static rolling moment made asymmetric
(``Cl_basic`` at negative sideslip the mirror image of positive sideslip) between 35 and 45 deg
alpha.
"""

from __future__ import annotations

import os

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from highalpha.aero import AeroModel
from highalpha.aircraft import AircraftData
from highalpha.database import Database, load_database
from highalpha.database.edits import Edit, apply_edits
from highalpha.synthetic.errors import GenerationError
from highalpha.synthetic.flying import FlownManoeuvre

__all__ = [
    "TRUTH_STATE_CHANNELS",
    "Truth",
    "truth_database",
    "truth_frame",
    "truth_model",
    "vista_truth_database",
    "vista_truth_edits",
]

#: A truth aircraft's aerodynamics: a database name or folder, a database, or a model of one.
Truth = str | os.PathLike[str] | Database | AeroModel

#: Truth channels kept besides the components (units of the simulation history). Attitudes,
#: load factors, stability-axis CL/CD and the throttle are left out: the record or the inputs
#: file has them, and the truth file is the largest part of a campaign.
TRUTH_STATE_CHANNELS = (
    "time", "altitude", "V", "mach", "qbar", "alpha", "beta", "p", "q", "r",
    "pdot", "qdot", "rdot", "ax", "ay", "az", "dh", "da", "dr", "dlef", "dsb",
    "nozzle_pitch", "nozzle_yaw", "thrust", "xcg", "weight", "aero_flags",
    "CX", "CY", "CZ", "Cl", "Cm", "Cn",
)  # fmt: skip


#: Truth channels the inputs file holds at every simulation step (same float32 values): not


def vista_truth_edits(normal_force_loss: float = 0.25) -> list[Edit]:
    """The two differences between flight and the F-16 low-speed model found on VISTA (1997).

    ``CZ_basic`` + ``normal_force_loss`` (CZ is positive down, so the normal force -CZ drops) for
    alpha 22.5..50 deg, blended over 5 deg outside; ``Cl_basic`` mirrored from positive to
    negative sideslip (odd parity) for alpha 35..45 deg, blended over 5 deg.
    """
    if not 0.0 <= normal_force_loss <= 1.0:
        raise GenerationError(f"normal_force_loss must be within 0..1, got {normal_force_loss!r}")
    return [
        Edit(
            "add",
            "CZ_basic",
            region={"alpha": (22.5, 50.0)},
            value=float(normal_force_loss),
            blend={"alpha": 5.0},
            reason="synthetic truth: normal force lower than the model between 22.5 and 50 deg "
            "alpha, as found in the 1997 F-16/VISTA low-speed flight tests",
        ),
        Edit(
            "mirror_sideslip",
            "Cl_basic",
            region={"alpha": (35.0, 45.0), "beta": (-30.0, 0.0)},
            blend={"alpha": 5.0},
            parity="odd",
            reason="synthetic truth: static rolling moment asymmetric, negative sideslip the "
            "mirror of positive sideslip between 35 and 45 deg alpha (1997 F-16/VISTA finding)",
        ),
    ]


def vista_truth_database(base: str | os.PathLike[str] | Database = "f16") -> Database:
    """The truth of the examples: ``base`` with :func:`vista_truth_edits` applied."""
    database = base if isinstance(base, Database) else load_database(base)
    return apply_edits(
        database,
        vista_truth_edits(),
        "synthetic VISTA truth: F-16 low-speed model with the 1997 flight-test differences",
        version=f"{database.version}-vista-truth",
    )


def truth_database(truth_db: str | os.PathLike[str]) -> Database:
    """A truth given by name: ``vista-truth`` (the example truth), a bundled name or a folder."""
    if str(truth_db) in ("vista-truth", "vista_truth"):
        return vista_truth_database()
    return load_database(truth_db)


def truth_model(truth: Truth) -> tuple[AeroModel, dict[str, str]]:
    """An aerodynamic model of ``truth`` and its identity (name, version, digest)."""
    if isinstance(truth, AeroModel):
        database = truth.database
        model = truth
    elif isinstance(truth, Database):
        database = truth
        model = AeroModel(truth)
    elif isinstance(truth, str | os.PathLike):
        database = load_database(truth)
        model = AeroModel(database)
    else:
        raise GenerationError(
            f"truth must be a database name or folder, a Database or an AeroModel, not "
            f"{type(truth).__name__}"
        )
    identity = {
        "name": database.name,
        "version": database.version,
        "digest": database.digest,
        "description": database.description,
    }
    return model, identity


def truth_frame(
    flown: FlownManoeuvre, times: NDArray[np.float64], aircraft: AircraftData | None = None
) -> pd.DataFrame:
    """Truth states, coefficients and components at ``times`` (s) of a flight.

    Rows of the simulation are taken as they are where the times are simulation steps
    (record rates that divide the simulation rate); elsewhere channels are interpolated linearly.

    With ``aircraft`` (the flown vehicle's) whose c.g. is off the reference point laterally or
    vertically (``ycg``, ``zcg``), the moment coefficients are made those about the flight c.g.,
    ``L_aero / (qbar S b)``, ``M_aero / (qbar S cbar)``, ``N_aero / (qbar S b)`` (what an
    extraction measures): the model's build-up moves its moments along x only and the simulation
    adds ``(r_ref - r_cg) x F`` of the y, z offsets outside it, kept as the component
    ``<coefficient>.cg_offset_yz`` so that the components still sum to the total.
    """
    frame = flown.frame
    columns = [c for c in TRUTH_STATE_CHANNELS if c in frame.columns]
    columns += list(flown.history.components)
    sim_time = frame["time"].to_numpy()
    index = np.rint(times / flown.dt).astype(np.int64)
    exact = (
        np.all(np.abs(index * flown.dt - times) < 1e-9)
        and index.min() >= 0
        and index.max() < sim_time.size
    )
    offset = aircraft is not None and (aircraft.mass.ycg != 0.0 or aircraft.mass.zcg != 0.0)
    if offset:
        columns += ["L_aero", "M_aero", "N_aero"]
    if exact:
        out = frame[columns].iloc[index].reset_index(drop=True)
        out["time"] = times
    else:
        data = {"time": times}
        for name in columns[1:]:
            data[name] = np.interp(times, sim_time, frame[name].to_numpy())
        out = pd.DataFrame(data)
    if offset:
        geometry = aircraft.geometry
        force_scale = out["qbar"].to_numpy() * geometry.wing_area
        lengths = {"Cl": geometry.span, "Cm": geometry.mean_aerodynamic_chord, "Cn": geometry.span}
        for name, moment in (("Cl", "L_aero"), ("Cm", "M_aero"), ("Cn", "N_aero")):
            about_cg = out.pop(moment).to_numpy() / (force_scale * lengths[name])
            out[f"{name}.cg_offset_yz"] = about_cg - out[name].to_numpy()
            out[name] = about_cg
    return out
