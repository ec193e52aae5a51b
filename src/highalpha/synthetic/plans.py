"""Campaign plans: several flights of several test points; the bundled example's plan."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from highalpha.jsonvalue import JsonValue
from highalpha.safeyaml import load_yaml_text
from highalpha.synthetic.errors import GenerationError
from highalpha.synthetic.manoeuvres import manoeuvre

__all__ = ["VISTA_DEMO_PLAN", "CampaignPlan", "PlannedPoint"]


@dataclass(frozen=True)
class PlannedPoint:
    """One test point of a campaign plan: flight and test-point labels, manoeuvre, noise seed."""

    flight: str
    test_point: str
    manoeuvre: str
    seed: int | None = None

    @property
    def folder(self) -> str:
        """Relative folder ``<flight>/<test point>``."""
        return f"{self.flight}/{self.test_point}"


@dataclass(frozen=True)
class CampaignPlan:
    """Several flights of several test points.

    Attributes
    ----------
    name, description
        Identity of the campaign.
    points
        The test points, in flying order.
    rate_hz
        Record rate of every point.
    noise
        Default sensor noise (True) or ideal sensors (False).
    seed
        Base noise seed; a point without its own seed gets ``seed + its index``.
    """

    name: str
    description: str
    points: tuple[PlannedPoint, ...]
    rate_hz: float = 50.0
    noise: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        points = tuple(p if isinstance(p, PlannedPoint) else PlannedPoint(**p) for p in self.points)
        if not points:
            raise GenerationError(f"campaign {self.name!r} has no test points")
        folders = [p.folder for p in points]
        if len(set(folders)) != len(folders):
            raise GenerationError(f"campaign {self.name!r}: repeated flight/test point labels")
        for point in points:
            manoeuvre(point.manoeuvre)  # unknown names fail here, before anything is flown
            for label in (point.flight, point.test_point):
                if not label or "/" in label or label.startswith("."):
                    raise GenerationError(f"campaign {self.name!r}: bad label {label!r}")
        object.__setattr__(self, "points", points)

    def to_dict(self) -> dict[str, JsonValue]:
        """Plain-JSON form."""
        return {
            "name": self.name,
            "description": self.description,
            "rate_hz": self.rate_hz,
            "noise": self.noise,
            "seed": self.seed,
            "points": [
                {
                    "flight": p.flight,
                    "test_point": p.test_point,
                    "manoeuvre": p.manoeuvre,
                    **({} if p.seed is None else {"seed": p.seed}),
                }
                for p in self.points
            ],
        }

    @classmethod
    def from_dict(cls, document: Mapping[str, JsonValue]) -> CampaignPlan:
        """From :meth:`to_dict` (or a JSON/YAML plan file's content)."""
        try:
            return cls(
                name=str(document["name"]),
                description=str(document.get("description", "")),
                points=tuple(PlannedPoint(**dict(p)) for p in document["points"]),
                rate_hz=float(document.get("rate_hz", 50.0)),
                noise=bool(document.get("noise", True)),
                seed=int(document.get("seed", 0)),
            )
        except (KeyError, TypeError) as error:
            raise GenerationError(f"campaign plan: missing or bad field ({error})") from None

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> CampaignPlan:
        """Read a plan from a ``.json`` or ``.yaml`` file."""

        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as error:
            raise GenerationError(
                f"{path}: cannot read the campaign plan ({str(error)[:120]})"
            ) from None
        if path.suffix.lower() == ".json":
            try:
                document = json.loads(text)
            except json.JSONDecodeError as error:
                raise GenerationError(f"{path}: not valid JSON ({error})") from None
        else:
            document = load_yaml_text(text, str(path), GenerationError)
        if not isinstance(document, Mapping):
            raise GenerationError(f"{path}: a campaign plan is a mapping")
        return cls.from_dict(document)


def _demo_plan() -> CampaignPlan:
    # The build-up of a high-alpha clearance: the linear range first, then towards the stall,
    # stabilised 30..40 deg with small sideslip and roll inputs before the large sideslips, the
    # post-stall points and the departures last; key points repeated (another noise seed).
    flights = {
        "F01": ("doublets-5", "doublets-10", "doublets-15", "doublets-20"),
        "F02": ("doublets-25", "wind-up-turn", "rolls-20", "sideslip-sweep-25"),
        "F03": ("doublets-30", "sideslip-sweep-30", "rolls-30", "doublets-35"),
        "F04": ("sideslip-sweep-35-pos", "sideslip-sweep-35-neg", "sideslip-sweep-35-neg",
                "rolls-40"),
        "F05": ("alpha-sweep-tv", "doublets-40", "sideslip-sweep-40", "rolls-45"),
        "F06": ("wind-up-turn-15k", "alpha-sweep-tv-15k", "departure-50", "departure-45"),
    }  # fmt: skip
    return CampaignPlan(
        name="vista_demo",
        description=(
            "Example F-16/VISTA high-alpha campaign, six flights built up as a clearance: "
            "F01 linear-range doublets at 5..20 deg alpha; F02 towards the stall (doublets at "
            "25 deg, a wind-up turn, rolls at 20 deg, a +-8 deg sideslip sweep at 25 deg); F03 "
            "stabilised 30..35 deg (doublets, a +-10 deg sideslip sweep, rolls at 30 deg); F04 "
            "the sideslip sweeps at 35 deg alpha to +5 and to -20 deg (flown twice) and rolls at "
            "40 deg; F05 post-stall (alpha sweep to 65 deg, doublets and a +-5 deg sideslip "
            "sweep at 40 deg, rolls at 45 deg); F06 another altitude (wind-up turn and alpha "
            "sweep to 60 deg at 15,000 ft) and two departures (50 and 45 deg alpha, either "
            "side); flown with the synthetic VISTA truth (normal force lowered 22.5-50 deg "
            "alpha, rolling moment mirrored at negative sideslip 35-45 deg alpha) and recorded "
            "at 50 Hz with the default instrumentation noise"
        ),
        points=tuple(
            PlannedPoint(flight, f"TP{number:02d}", name)
            for flight, names in flights.items()
            for number, name in enumerate(names, start=1)
        ),
        rate_hz=50.0,
        noise=True,
        seed=1997,
    )


#: The bundled example campaign's plan.
VISTA_DEMO_PLAN = _demo_plan()
