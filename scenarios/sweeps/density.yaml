# Delay and collisions against demand at the crossing: flows of 100-400 veh/h per approach,
# 1 simulated hour, envious drivers, 33 % aggressive. Report: time_loss_vs_density.png.
schema_version: 1
name: density
base: ../intersection.yaml
set:
  compliance: incentive
axes:
  strategy: [gameplan, fifo, sumo]
  demand.veh_per_hour: [100, 200, 300, 400]
seeds: 10
