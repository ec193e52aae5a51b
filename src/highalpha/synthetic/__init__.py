"""Synthetic flight tests: a scripted test pilot flies a truth aircraft through a manoeuvre library.

- :mod:`~highalpha.synthetic.pilot`: :class:`TestPilot` and :func:`fly` (closed-loop stick,
  pedals, throttle and nozzle through the FCS, exact segmented runs), :class:`Schedule`,
  :class:`PilotTargets`, :class:`PilotGains`, :func:`matv_fcs` (MATV-like opened limits).
- :mod:`~highalpha.synthetic.manoeuvres`: the high-alpha test points of the 1997 F-16/VISTA
  method (:data:`MANOEUVRES`), :func:`fly_manoeuvre`, :func:`check_flight`.
- :mod:`~highalpha.synthetic.campaigns`: :func:`generate` (one test point: flight record, truth,
  pilot inputs and surfaces, description), :func:`generate_campaign`, the VISTA truth database
  and the bundled example campaign, the command functions.
- :mod:`~highalpha.synthetic.accuracy`: how well the extraction recovers the truth.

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
    VISTA_DEMO_PLAN,
    CampaignPlan,
    GenerationError,
    PlannedPoint,
    TestPoint,
    bundled_campaign,
    generate,
    generate_campaign,
    load_campaign,
    load_test_point,
    vista_truth_database,
    vista_truth_edits,
)
from highalpha.synthetic.manoeuvres import (
    MANOEUVRES,
    Check,
    CheckResult,
    Manoeuvre,
    ManoeuvreError,
    check_flight,
    fly_manoeuvre,
    manoeuvre,
    manoeuvre_names,
)
from highalpha.synthetic.pilot import (
    FlownManoeuvre,
    PilotError,
    PilotGains,
    PilotTargets,
    Schedule,
    SegmentRunner,
    TestPilot,
    fly,
    matv_fcs,
)

__all__ = [
    "MANOEUVRES",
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
    "vista_truth_database",
    "vista_truth_edits",
]
