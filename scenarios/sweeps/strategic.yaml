# Strategic drivers: conservative drivers who act aggressive on the approach to raise their
# profile. What do they gain in waiting time, and what does it cost in conflicts and
# collisions, under each strategy? The crossing's flow, 33 % aggressive, 30 seeds a cell;
# the same seeds with and without strategic drivers (same demand, same drivers otherwise).
#   gameplan-sumo sweep scenarios/sweeps/strategic.yaml --out docs/results/strategic
#   gameplan-sumo report docs/results/strategic
schema_version: 1
name: strategic
base: ../intersection.yaml
set:
  compliance: incentive
  drivers.aggressive_share: 0.33
axes:
  strategy: [gameplan, economic, fifo, random]
  drivers.strategic_share: [0.0, 0.3]
seeds: 30
