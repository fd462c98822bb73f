# The cycle reserve on a ring of junctions (scenarios/ring-block.yaml): GamePlan with a
# reserve of one vehicle (the default) and without (0), SUMO's own rules for reference;
# 10 seeds a cell (random departures, destinations and drivers).
#   gameplan-sumo sweep scenarios/sweeps/gridlock-ring.yaml --out docs/results/gridlock-ring
#   gameplan-sumo report docs/results/gridlock-ring
schema_version: 1
name: gridlock-ring
base: ../ring-block.yaml
seeds: 10
blocks:
  - {name: "SUMO's rules", set: {strategy: sumo}}
  - {name: "gameplan, no reserve", set: {strategy: gameplan, control.cycle_reserve_veh: 0}}
  - {name: gameplan, set: {strategy: gameplan}}
