# The "remove these signals" what-if on the OSM city extract in SUMO's wheel
# (city-osm.yaml: 30 veh/h at each of 28 fringe entries, 10 simulated minutes, 33 % aggressive,
# full compliance): signals kept under SUMO's own rules, signals removed under SUMO's rules,
# signals removed under GamePlan (and signals kept under GamePlan). 5 seeds a cell.
#   gameplan-sumo sweep scenarios/sweeps/city-osm.yaml --out docs/results/city-osm
#   gameplan-sumo report docs/results/city-osm
schema_version: 1
name: city-osm
base: ../city-osm.yaml
seeds: 5
blocks:
  - {name: "signals kept", axes: {strategy: [sumo, gameplan]}, set: {signals: keep}}
  - {name: "signals removed", axes: {strategy: [sumo, gameplan]}, set: {signals: remove}}
