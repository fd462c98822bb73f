# At saturation: does the controller make gridlock of its own, and does dissolving waits-for
# cycles help? The bundled 20 x 20 right_before_left grid (city-grid-20: 80 fringe entries)
# at 300 veh/h per entry for 10 simulated minutes (no drain), full compliance; SUMO's own
# rules against GamePlan with the gridlock guard (control.gridlock_clear_s: 20, the default)
# and without it (0), 5 seeds a cell. Arrivals within the 10 minutes are the measure.
#   gameplan-sumo sweep scenarios/sweeps/saturation.yaml --out docs/results/saturation
#   gameplan-sumo report docs/results/saturation
schema_version: 1
name: saturation
base: ../city-grid.yaml
set:
  network: city-grid-20
  demand.veh_per_hour: 300
  duration_s: 600
  drain_s: 0
axes:
  strategy: [sumo, gameplan]
  control.gridlock_clear_s: [0, 20]
exclude:
  - {strategy: sumo, control.gridlock_clear_s: 20}
seeds: 5
