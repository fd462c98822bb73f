# SUMO's own right of way (no controller) against the share of aggressive drivers, on every
# bundled network: 1 simulated hour of flow per run, 10 seeds a cell.
#   gameplan-sumo sweep scenarios/sweeps/native.yaml --out docs/results/native
#   gameplan-sumo report docs/results/native          -> report/summary.md
schema_version: 1
name: native
axes:
  drivers.aggressive_share: [0.0, 0.2, 0.33, 0.5]
set:
  strategy: sumo
blocks:
  - {name: "crossing, right_before_left", base: ../intersection.yaml}
  - {name: "crossing, allway_stop", base: ../intersection.yaml, set: {network: intersection_allway_stop}}
  - {name: "crossing, priority", base: ../intersection.yaml, set: {network: intersection_priority}}
  - {name: roundabout, base: ../roundabout.yaml}
  - {name: "merge (zipper)", base: ../merge.yaml}
seeds: 10
