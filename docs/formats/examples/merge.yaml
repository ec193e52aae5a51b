# Merge spec of the example: the F-16 database with the wind-tunnel tables laid over alpha
# 5..15 deg, ramped out over 10 deg on either side (tunnel: the import of runs.csv).
format: highalpha-merge/1
name: f16_tunnel
version: "1-tunnel"
description: F-16 TP-1538 data with the example wind-tunnel runs over alpha 5..15 deg
base: f16
sources:
  f16: {database: f16}
  tunnel: {database: tunnel}
tables: [CX_basic, CZ_basic, Cm_basic]
regions:
  - {source: tunnel, alpha: [5, 15], blend: {alpha: 10}, priority: 1, label: tunnel band}
max_jump: 2.0
