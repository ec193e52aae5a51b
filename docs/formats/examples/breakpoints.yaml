# Breakpoints of the wind-tunnel example: the grid the runs are gridded onto.
format: highalpha-breakpoints/1
sets:
  alpha_tunnel: {variable: alpha, unit: deg, values: [0, 5, 10, 15, 20]}
  beta_tunnel: {variable: beta, unit: deg, values: [-5, 0, 5]}
  dh_tunnel: {variable: dh, unit: deg, values: [-10, 0]}
