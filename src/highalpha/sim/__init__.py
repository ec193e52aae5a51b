"""6-DOF simulation of the F-16: compiled step, trim, inputs, runs, histories, comparison.

- :mod:`~highalpha.sim.vehicle`: :class:`Vehicle` (aero model, aircraft, engine, FCS, Earth),
  :func:`f16`.
- :mod:`~highalpha.sim.step`: the compiled step (FCS, engine, thrust vectoring, aerodynamics,
  atmosphere, rigid body, RK4) and the parallel batch kernel.
- :mod:`~highalpha.sim.trim`: wings-level, sideslip and turn trims of the F-16;
  :mod:`~highalpha.sim.trim_recorded` the wings-level trim with recorded propulsion,
  :mod:`~highalpha.sim.trim_solver` their equations and solver, :mod:`~highalpha.sim.trim_result`
  the result and the start of a run from it.
- :mod:`~highalpha.sim.inputs`: scripted test inputs and recorded inputs.
- :mod:`~highalpha.sim.daveml_vehicle`: :class:`DaveMLVehicle`, a vehicle of DAVE-ML models
  (aerodynamics, propulsion, control laws, inertia), :func:`daveml_vehicle`;
  :mod:`~highalpha.sim.daveml_step` its compiled step (WGS-84 rotating Earth, US 1976
  atmosphere, wind); :mod:`~highalpha.sim.daveml_run` what a run gives it
  (:class:`DaveMLInputs`, :class:`Wind`) and the run; :mod:`~highalpha.sim.daveml_trim` its trim.
- :mod:`~highalpha.sim.simulation`: :func:`simulate` (either kind of vehicle),
  :func:`simulate_batch`, :func:`replay`.
- :mod:`~highalpha.sim.history`: :class:`History` (DataFrame of named channels with units).
- :mod:`~highalpha.validation.compare`: channel-by-channel comparison with qualification tolerances.
- :mod:`~highalpha.sim.manoeuvres`, :mod:`~highalpha.cli.sim`: named manoeuvres and the
  functions behind the command line.
"""

from highalpha.sim.daveml_run import DaveMLInputs, Wind, daveml_initial_state
from highalpha.sim.daveml_trim import trim_daveml
from highalpha.sim.daveml_vehicle import DaveMLVehicle, daveml_vehicle
from highalpha.sim.history import History, HistoryError, read_history
from highalpha.sim.inputs import (
    Doublet,
    InputError,
    Multistep,
    Pulse,
    Ramp,
    RecordedInput,
    ScriptedInput,
    Step,
    Sweep,
)
from highalpha.sim.runner import InitialCondition
from highalpha.sim.simulation import (
    SimulationWarning,
    initial_condition_from_history,
    replay,
    simulate,
    simulate_batch,
)
from highalpha.sim.trim import TrimError, TrimResult, trim, trim_level, trim_sideslip, trim_turn
from highalpha.sim.vehicle import SimulationError, Vehicle, f16

__all__ = [
    "DaveMLInputs",
    "DaveMLVehicle",
    "Doublet",
    "History",
    "HistoryError",
    "InitialCondition",
    "InputError",
    "Multistep",
    "Pulse",
    "Ramp",
    "RecordedInput",
    "ScriptedInput",
    "SimulationError",
    "SimulationWarning",
    "Step",
    "Sweep",
    "TrimError",
    "TrimResult",
    "Vehicle",
    "Wind",
    "daveml_initial_state",
    "daveml_vehicle",
    "f16",
    "initial_condition_from_history",
    "read_history",
    "replay",
    "simulate",
    "simulate_batch",
    "trim",
    "trim_daveml",
    "trim_level",
    "trim_sideslip",
    "trim_turn",
]
