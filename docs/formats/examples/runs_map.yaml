# Runs map of the wind-tunnel example (runs.csv): alpha sweeps at fixed sideslip and
# stabilator, coefficients in stability axes about 0.25 cbar, gridded for the F-16 database
# (body axes about 0.35 cbar).
format: highalpha-runs-map/1
name: tunnel
version: "1"
description: Example wind-tunnel runs, alpha 0..20 deg, beta -5..5 deg, dh -10..0 deg
source: Example low-speed wind-tunnel test (synthetic data for the format documentation)
columns:
  run: RUN
  variables:
    alpha: {column: AOA, unit: deg}
    beta: {column: BETA, unit: deg}
    dh: {column: DE, unit: deg}
  coefficients: {CL: CL, CD: CD, CY: CY, Cl: CRM, Cm: CPM, Cn: CYM}
axes: stability
sweep: alpha
tolerance: {alpha: 0.05, beta: 0.05, dh: 0.05}
reference:
  tunnel: {S: 300.0, b: 30.0, cbar: 11.32}
moment_reference:
  unit: cbar
  tunnel: [0.25, 0.0, 0.0]
  database: [0.35, 0.0, 0.0]
tables:
  CX_basic:
    coefficient: CX
    axes: [alpha_tunnel, beta_tunnel, dh_tunnel]
    description: CX from the tunnel, body axes
  CZ_basic:
    coefficient: CZ
    axes: [alpha_tunnel, beta_tunnel, dh_tunnel]
    description: CZ from the tunnel, body axes
  Cm_basic:
    coefficient: Cm
    axes: [alpha_tunnel, beta_tunnel, dh_tunnel]
    description: Cm from the tunnel, about 0.35 cbar
  dCm_dh_increment:
    coefficient: Cm
    axes: [alpha_tunnel]
    where: {beta: 0, dh: -10}
    minus: {dh: 0}
    description: Cm of dh -10 deg minus dh 0 at zero sideslip
