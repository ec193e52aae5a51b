# Configuration of the example: VISTA-like increments to two components of the F-16 database,
# each on the breakpoints of the table it changes.
format: highalpha-configuration/1
name: vista
base: f16
version: "1-vista"
description: F-16 with VISTA-like increments (normal-force loss at high alpha, pitch offset)
increments:
  CZ.basic:
    constant: 0.05
    region: {alpha: [25, 45]}
    blend: {alpha: 10}
    reason: normal force 0.05 lower (less negative CZ) between 25 and 45 deg alpha
  dCm:
    constant: -0.01
    reason: nose-down pitching-moment offset of the configuration
