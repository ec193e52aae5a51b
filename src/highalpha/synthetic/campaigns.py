"""Synthetic flight-test campaigns: several test points flown with one truth, indexed.

A *campaign* is several flights of several test points (a
:class:`~highalpha.synthetic.plans.CampaignPlan`), written as ``<campaign>/<flight>/<test
point>/`` folders (each a :class:`~highalpha.synthetic.flight_test_point.TestPoint`) with a
``campaign.json`` index and the truth database itself (``<campaign>/truth_database/``, a
:class:`~highalpha.database.Database` folder), so a demonstration can show the truth the update
should find.

The bundled example, :data:`~highalpha.synthetic.plans.VISTA_DEMO_PLAN` (24 test points in six
flights, built up from the linear range to the departures) generated into
``highalpha/data/campaigns/vista_demo`` by :func:`write_demo_campaign`, is flown with
:func:`~highalpha.synthetic.truth.vista_truth_database`.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

from highalpha import compilation
from highalpha.aero import AeroModel
from highalpha.jsonvalue import JsonValue
from highalpha.parallel import executor_scope, map_batches
from highalpha.sim.vehicle import Vehicle
from highalpha.synthetic.errors import GenerationError
from highalpha.synthetic.flight_test_point import TestPoint, load_test_point
from highalpha.synthetic.generation import DEFAULT_DT, generate, json_fallback
from highalpha.synthetic.manoeuvres import manoeuvre, vehicle_for
from highalpha.synthetic.plans import VISTA_DEMO_PLAN, CampaignPlan
from highalpha.synthetic.sensors import SensorSuite, describe
from highalpha.synthetic.truth import Truth, truth_model, vista_truth_database

__all__ = [
    "CAMPAIGN_FORMAT",
    "TRUTH_DATABASE_FOLDER",
    "bundled_campaign",
    "generate_campaign",
    "load_campaign",
    "write_demo_campaign",
]

CAMPAIGN_FORMAT = "highalpha-synthetic-campaign/1"
TRUTH_DATABASE_FOLDER = "truth_database"


def _prepare_campaign_folder(folder: Path, overwrite: bool) -> None:
    if folder.exists() and any(folder.iterdir()):
        if not overwrite:
            raise GenerationError(f"{folder}: exists and is not empty (pass overwrite)")
        if not (folder / "campaign.json").is_file():
            raise GenerationError(
                f"{folder}: not a synthetic campaign; refusing to replace its contents"
            )
        shutil.rmtree(folder)


@dataclass(frozen=True)
class _CampaignShared:
    model: AeroModel
    sensors: SensorSuite
    rate_hz: float
    dt: float


@dataclass(frozen=True)
class _PointWork:
    manoeuvre: str
    folder: str
    seed: int
    flight: str
    test_point: str


#: A worker's vehicles, one per FCS setting of the manoeuvres it flew (made once, reused).
_VEHICLES: dict[tuple[str, tuple], Vehicle] = {}


def _fly_point(shared: _CampaignShared, work: _PointWork) -> TestPoint:
    """One test point, in whichever process flies it."""
    item = manoeuvre(work.manoeuvre)
    key = (shared.model.database.digest, tuple(sorted(dict(item.fcs).items())))
    if key not in _VEHICLES:
        _VEHICLES.clear()  # vehicles of another model (an earlier campaign) are not reused
        _VEHICLES[key] = vehicle_for(item, shared.model)
    return generate(
        shared.model,
        item,
        work.folder,
        sensors=shared.sensors,
        rate_hz=shared.rate_hz,
        seed=work.seed,
        flight=work.flight,
        test_point=work.test_point,
        dt=shared.dt,
        vehicle=_VEHICLES[key],
    )


def generate_campaign(
    truth: Truth,
    plan: CampaignPlan | str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    sensors: SensorSuite | None = None,
    overwrite: bool = False,
    dt: float = DEFAULT_DT,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[TestPoint]:
    """Fly and record every test point of a plan; write the index and the truth database.

    ``plan`` is a :class:`CampaignPlan`, a plan file, or ``"vista-demo"``. ``sensors`` (default:
    the standard suite, or ideal sensors when the plan says ``noise: false``) gets the plan's
    rate and each point's seed. The points are flown on ``executor`` (default: ``workers``
    local processes, one per core when None; :func:`highalpha.parallel.resolve_executor`),
    each writing its own folder; the files are the same on every executor. ``progress`` is
    called with the number of points flown (:func:`highalpha.parallel.progress_lines`).
    """
    if isinstance(plan, str) and plan in ("vista-demo", "vista_demo"):
        plan = VISTA_DEMO_PLAN
    elif not isinstance(plan, CampaignPlan):
        plan = CampaignPlan.load(plan)
    folder = Path(out_dir)
    _prepare_campaign_folder(folder, overwrite)
    model, identity = truth_model(truth)
    if sensors is None:
        sensors = SensorSuite() if plan.noise else SensorSuite.ideal()
    folder.mkdir(parents=True, exist_ok=True)
    work = []
    for index, point in enumerate(plan.points):
        seed = point.seed if point.seed is not None else plan.seed + index
        work.append(
            _PointWork(
                point.manoeuvre,
                str(folder / point.flight / point.test_point),
                seed,
                point.flight,
                point.test_point,
            )
        )
    shared = _CampaignShared(model, sensors, plan.rate_hz, dt)
    with executor_scope(executor, workers) as pool:
        points = map_batches(
            _fly_point,
            work,
            pool,
            shared=shared,
            names=[f"{w.flight}/{w.test_point}" for w in work],
            progress=progress,
            kernels=compilation.WARM_UP_KERNELS["sim"],
            costs=[manoeuvre(w.manoeuvre).duration_s for w in work],  # the longest first
        )
    database = model.database
    database.save(folder / TRUTH_DATABASE_FOLDER)
    index_document = {
        "format": CAMPAIGN_FORMAT,
        "plan": plan.to_dict(),
        "truth_database": {**identity, "folder": TRUTH_DATABASE_FOLDER},
        "sensors": describe(replace(sensors, rate_hz=plan.rate_hz)),
        "test_points": [
            {
                "flight": p.description["flight"],
                "test_point": p.description["test_point"],
                "folder": f"{p.description['flight']}/{p.description['test_point']}",
                "manoeuvre": p.description["manoeuvre"]["name"],
                "title": p.description["manoeuvre"]["title"],
                "duration_s": p.description["manoeuvre"]["duration_s"],
                "alpha_deg": p.description["achieved"]["alpha"],
                "beta_deg": p.description["achieved"]["beta"],
                "checks_passed": all(c["passed"] for c in p.description["checks"]),
            }
            for p in points
        ],
    }
    (folder / "campaign.json").write_text(
        json.dumps(index_document, indent=1, default=json_fallback) + "\n", encoding="utf-8"
    )
    return points


def load_campaign(folder: str | os.PathLike[str]) -> tuple[dict[str, JsonValue], list[TestPoint]]:
    """The index document and the test points of a campaign folder."""
    folder = Path(folder)
    path = folder / "campaign.json"
    if not path.is_file():
        raise GenerationError(f"{folder}: not a synthetic campaign (no campaign.json)")
    document = json.loads(path.read_text(encoding="utf-8"))
    if document.get("format") != CAMPAIGN_FORMAT:
        raise GenerationError(f"{path}: not a {CAMPAIGN_FORMAT} index")
    points = [load_test_point(folder / entry["folder"]) for entry in document["test_points"]]
    return document, points


def bundled_campaign(name: str = "vista_demo") -> Path:
    """Folder of a campaign shipped with the package."""
    root = Path(str(resources.files("highalpha") / "data" / "campaigns"))
    folder = root / name
    if not (folder / "campaign.json").is_file():
        known = sorted(p.name for p in root.iterdir()) if root.is_dir() else []
        listed = ", ".join(known) or "none"
        raise GenerationError(f"no bundled campaign {name!r} (bundled: {listed})")
    return folder


def write_demo_campaign(
    out_dir: str | os.PathLike[str] | None = None, overwrite: bool = False
) -> list[TestPoint]:
    """Generate the bundled example (default: into the package's ``data/campaigns/vista_demo``)."""
    if out_dir is None:
        out_dir = Path(str(resources.files("highalpha") / "data" / "campaigns")) / "vista_demo"
    return generate_campaign(vista_truth_database(), VISTA_DEMO_PLAN, out_dir, overwrite=overwrite)
