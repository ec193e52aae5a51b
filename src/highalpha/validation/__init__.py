"""Validation: time histories compared under tolerances, replays of flights, NESC check cases.

- :mod:`~highalpha.validation.compare`: two time histories channel by channel, with the
  simulator-qualification tolerances.
- :mod:`~highalpha.validation.replay`: a flight re-flown with one or more models, from its
  recorded pilot inputs through the FCS or its recorded surfaces open loop, and judged.
- :mod:`~highalpha.validation.nesc`: the NASA NESC atmospheric 6-DOF check cases.
"""
