# At saturation: does the controller make gridlock of its own, and do its gridlock measures
# help? The bundled 20 x 20 right_before_left grid (city-grid-20: 80 fringe entries) at
# 300 veh/h per entry for 10 simulated minutes (no drain), full compliance; SUMO's own rules,
# GamePlan without the gridlock measures (control.cycle_reserve_veh: 0, gridlock_clear_s: 0)
# and GamePlan as it comes (a reserve of one vehicle on short cycles of lanes, waits-for
# cycles dissolved), 5 seeds a cell. Arrivals within the 10 minutes are the measure.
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
seeds: 5
blocks:
  - {name: "SUMO's rules", set: {strategy: sumo}}
  - name: "gameplan, no gridlock measures"
    set: {strategy: gameplan, control.cycle_reserve_veh: 0, control.gridlock_clear_s: 0}
  - {name: gameplan, set: {strategy: gameplan}}
