# Gridlock dissolution, on and off: the saturation study's setting (bundled 20 x 20
# right_before_left grid, 300 veh/h per entry, 10 simulated minutes, no drain, full
# compliance) under GamePlan, with the controller dissolving waits-for cycles across
# junctions (control.gridlock_clear_s: 20, the default) and without (0), 5 seeds a cell.
#   gameplan-sumo sweep scenarios/sweeps/gridlock.yaml --out docs/results/gridlock
#   gameplan-sumo report docs/results/gridlock
schema_version: 1
name: gridlock
base: ../city-grid.yaml
set:
  network: city-grid-20
  demand.veh_per_hour: 300
  duration_s: 600
  drain_s: 0
  strategy: gameplan
axes:
  control.gridlock_clear_s: [0, 20]
seeds: 5
