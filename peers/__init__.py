"""Independent peer checks against other tools (benchmark/test-only dependencies).

- :mod:`~peers.jsbsim_f16`: the coefficient extraction of
  :mod:`highalpha.identification.extraction` checked against JSBSim's F-16: fly JSBSim, record it as
  a flight test, extract, compare with JSBSim's own aerodynamic forces and moments. Needs the
  ``jsbsim`` package (the ``bench`` extra); importing this package does not.
"""

__all__ = ["jsbsim_f16"]
