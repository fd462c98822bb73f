# Where does the ranking flip? The headline episode cell (crossing, 33 % aggressive, 8 vehicles)
# over a grid of defection rates, for the two perception-only triggers. 30 seeds a cell.
#   gameplan-sumo sweep scenarios/sweeps/sensitivity.yaml --out docs/results/sensitivity
#   gameplan-sumo report docs/results/sensitivity
schema_version: 1
name: sensitivity
base: ../intersection.yaml
set:
  compliance: incentive
  drivers.aggressive_share: 0.33
  demand.mode: episode
  demand.episode_count: 30
  demand.episode_interval_s: 60
  demand.episode_vehicles: 8
  drain_s: 120
axes:
  strategy: [gameplan, economic, fifo, random]
  incentive.base_rate_per_s: [0.0025, 0.005, 0.01, 0.02, 0.04]
seeds: 30
blocks:
  - {name: impatience, set: {incentive.trigger: impatience}}
  - {name: unfairness, set: {incentive.trigger: unfairness}}
