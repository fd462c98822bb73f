# Held drivers who may break form on the roundabout and the merge (the crossing is in
# auctions.yaml and paper-auctions.yaml): 1 h of flow, 33 % aggressive, 30 seeds a cell.
#   gameplan-sumo sweep scenarios/sweeps/envious-networks.yaml --out docs/results/envious-networks
#   gameplan-sumo report docs/results/envious-networks
schema_version: 1
name: envious-networks
axes:
  strategy: [gameplan, economic, fifo, random, sumo]
set:
  compliance: incentive
seeds: 30
blocks:
  - {name: roundabout, base: ../roundabout.yaml}
  - {name: merge, base: ../merge.yaml}
