"""JSBSim aircraft: their aerodynamics imported as databases, checked against JSBSim, flown.

- :mod:`~highalpha.jsbsim.importer`: ``import_aircraft`` writes a database, ``aircraft.yaml``
  and JSBSim check data; ``verify_import`` compares them again.
- :mod:`~highalpha.jsbsim.functions`, :mod:`~highalpha.jsbsim.tables`,
  :mod:`~highalpha.jsbsim.properties`, :mod:`~highalpha.jsbsim.aerodynamics`: FGFunctions,
  tables, properties and axes converted to the build-up.
- :mod:`~highalpha.jsbsim.check`: JSBSim evaluating its own aerodynamics at chosen states.
- :mod:`~highalpha.jsbsim.flight`, :mod:`~highalpha.jsbsim.record`,
  :mod:`~highalpha.jsbsim.manoeuvres`: JSBSim flown (trimmed, its FCS on) through pilot inputs
  into a flight record, with JSBSim's own aerodynamics as the truth.

The ``jsbsim`` package (the ``bench`` extra) is imported only where JSBSim runs.
"""

from highalpha.jsbsim.check import CheckError, CheckResult, compare_with_jsbsim, jsbsim_check_data
from highalpha.jsbsim.functions import REFUSED, JSBSimImportError
from highalpha.jsbsim.importer import (
    AircraftSource,
    ConvertedAircraft,
    ImportReport,
    convert_aircraft,
    import_aircraft,
    locate_aircraft,
    verify_import,
)
from highalpha.jsbsim.package import JSBSimUnavailableError, aircraft_root, import_jsbsim
from highalpha.jsbsim.xmltree import JSBSimXMLError

__all__ = [
    "REFUSED",
    "AircraftSource",
    "CheckError",
    "CheckResult",
    "ConvertedAircraft",
    "ImportReport",
    "JSBSimImportError",
    "JSBSimUnavailableError",
    "JSBSimXMLError",
    "aircraft_root",
    "compare_with_jsbsim",
    "convert_aircraft",
    "import_aircraft",
    "import_jsbsim",
    "jsbsim_check_data",
    "locate_aircraft",
    "verify_import",
]
