# City scale: the bundled 10 x 10 right_before_left grid (city-grid.yaml: 150 veh/h at each of
# 40 entries for 10 simulated minutes, 33 % aggressive, full compliance), SUMO's own rules
# against the auction controllers, 5 seeds a cell.
#   gameplan-sumo sweep scenarios/sweeps/city.yaml --out docs/results/city
#   gameplan-sumo report docs/results/city
schema_version: 1
name: city
base: ../city-grid.yaml
axes:
  strategy: [sumo, gameplan, fifo]
seeds: 5
