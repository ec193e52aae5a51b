"""Synthetic flight tests: a scripted test pilot flies a truth aircraft through a manoeuvre library.

- :mod:`~highalpha.synthetic.targets`: what the pilot flies (:class:`Schedule`,
  :class:`PilotTargets`); :mod:`~highalpha.synthetic.pilot`: the :class:`TestPilot` and his
  :class:`PilotGains` (closed-loop stick, pedals, throttle and nozzle through the FCS);
  :mod:`~highalpha.synthetic.segments`: :class:`SegmentRunner` (exact segmented runs);
  :mod:`~highalpha.synthetic.flying`: :func:`fly` (a piloted flight, :class:`FlownManoeuvre`);
  :mod:`~highalpha.synthetic.matv`: :func:`matv_fcs` (MATV-like opened limits).
- :mod:`~highalpha.synthetic.manoeuvres`: the high-alpha test points of the 1997 F-16/VISTA
  method (:data:`MANOEUVRES`), :func:`fly_manoeuvre`, :func:`check_flight`; the type of an entry
  is :class:`Manoeuvre` (:mod:`~highalpha.synthetic.manoeuvre_definition`), its pass/fail
  criteria :class:`Check` (:mod:`~highalpha.synthetic.checks`).
- :mod:`~highalpha.synthetic.sensors`: the instrumentation that records a flight.
- :mod:`~highalpha.synthetic.truth`: the VISTA truth database and the truth of a flight;
  :mod:`~highalpha.synthetic.generation`: :func:`generate` (one test point: flight record, truth,
  pilot inputs and surfaces, description), stored as :mod:`~highalpha.synthetic.storage` says and
  read back as a :class:`TestPoint` (:mod:`~highalpha.synthetic.flight_test_point`).
- :mod:`~highalpha.synthetic.plans` and :mod:`~highalpha.synthetic.campaigns`: campaign plans
  (the bundled example's :data:`VISTA_DEMO_PLAN`), :func:`generate_campaign`, the bundled
  example campaign.
- :mod:`~highalpha.synthetic.accuracy`: how well the extraction recovers the truth;
  :mod:`~highalpha.synthetic.replays`: replays of a test point against its truth.

::

    from highalpha.synthetic import generate, vista_truth_database, test_point_accuracy

    point = generate(vista_truth_database(), "alpha-sweep-tv", "out/sweep")
    print(test_point_accuracy(point).table())
"""

from highalpha.synthetic.accuracy import (
    AccuracyReport,
    CoefficientAccuracy,
    extraction_accuracy,
    pooled_accuracy,
    test_point_accuracy,
)
from highalpha.synthetic.campaigns import (
    bundled_campaign,
    generate_campaign,
    load_campaign,
)
from highalpha.synthetic.checks import Check, CheckResult
from highalpha.synthetic.errors import GenerationError, ManoeuvreError, PilotError
from highalpha.synthetic.flight_test_point import TestPoint, load_test_point
from highalpha.synthetic.flying import FlownManoeuvre, fly
from highalpha.synthetic.generation import generate
from highalpha.synthetic.manoeuvre_definition import Manoeuvre
from highalpha.synthetic.manoeuvres import (
    MANOEUVRES,
    check_flight,
    fly_manoeuvre,
    manoeuvre,
    manoeuvre_names,
    vehicle_for,
)
from highalpha.synthetic.matv import matv_fcs
from highalpha.synthetic.pilot import PilotGains, TestPilot
from highalpha.synthetic.plans import VISTA_DEMO_PLAN, CampaignPlan, PlannedPoint
from highalpha.synthetic.segments import SegmentRunner
from highalpha.synthetic.sensors import SensorSuite
from highalpha.synthetic.targets import PILOT_CHANNELS, PilotTargets, Schedule
from highalpha.synthetic.truth import truth_database, vista_truth_database, vista_truth_edits

__all__ = [
    "MANOEUVRES",
    "PILOT_CHANNELS",
    "VISTA_DEMO_PLAN",
    "AccuracyReport",
    "CampaignPlan",
    "Check",
    "CheckResult",
    "CoefficientAccuracy",
    "FlownManoeuvre",
    "GenerationError",
    "Manoeuvre",
    "ManoeuvreError",
    "PilotError",
    "PilotGains",
    "PilotTargets",
    "PlannedPoint",
    "Schedule",
    "SegmentRunner",
    "SensorSuite",
    "TestPilot",
    "TestPoint",
    "bundled_campaign",
    "check_flight",
    "extraction_accuracy",
    "fly",
    "fly_manoeuvre",
    "generate",
    "generate_campaign",
    "load_campaign",
    "load_test_point",
    "manoeuvre",
    "manoeuvre_names",
    "matv_fcs",
    "pooled_accuracy",
    "test_point_accuracy",
    "truth_database",
    "vehicle_for",
    "vista_truth_database",
    "vista_truth_edits",
]
