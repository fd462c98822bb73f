# Does the ranking of strategies depend on what makes drivers break form? The headline cells
# (crossing, 33 % aggressive: episodes of 8 vehicles, and 1 h of flow) under each trigger,
# and the defectors' hazard model as an ablation. 30 seeds a cell.
#   gameplan-sumo sweep scenarios/sweeps/triggers.yaml --out docs/results/triggers
#   gameplan-sumo report docs/results/triggers
schema_version: 1
name: triggers
base: ../intersection.yaml
set:
  compliance: incentive
  drivers.aggressive_share: 0.33
axes:
  strategy: [gameplan, economic, fifo, random]
  incentive.trigger: [impatience, unfairness, envy-oracle]
seeds: 30
blocks:
  - name: "episodes of 8"
    set: {demand.mode: episode, demand.episode_count: 30, demand.episode_interval_s: 60,
          demand.episode_vehicles: 8, drain_s: 120}
  - name: "flow 1 h"
  - name: "episodes of 8, blind defectors"
    set: {demand.mode: episode, demand.episode_count: 30, demand.episode_interval_s: 60,
          demand.episode_vehicles: 8, drain_s: 120, incentive.hazard: blind}
