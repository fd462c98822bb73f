# The auction strategies against SUMO's own right of way, 10 seeds a cell:
# - full compliance on the three bundled networks (every collision would be a controller bug);
# - the crossing with envious drivers (33 % aggressive): episodes of 4 and of 8 vehicles
#   (30 episodes a run) and 1 h of flow;
# - delay on the crossing's flow under full compliance: concurrent vs strict (one at a time).
#   gameplan-sumo sweep scenarios/sweeps/auctions.yaml --out docs/results/auctions
#   gameplan-sumo report docs/results/auctions        -> report/summary.md
schema_version: 1
name: auctions
axes:
  strategy: [gameplan, economic, fifo, random, sumo]
blocks:
  - {name: "compliance: crossing", base: ../intersection.yaml, set: {compliance: full}}
  - {name: "compliance: roundabout", base: ../roundabout.yaml, set: {compliance: full}}
  - {name: "compliance: merge", base: ../merge.yaml, set: {compliance: full}}
  - name: "incentive: episodes of 4"
    base: ../intersection.yaml
    set: {compliance: incentive, demand.mode: episode, demand.episode_count: 30,
          demand.episode_interval_s: 60, demand.episode_vehicles: 4}
  - name: "incentive: episodes of 8"
    base: ../intersection.yaml
    set: {compliance: incentive, demand.mode: episode, demand.episode_count: 30,
          demand.episode_interval_s: 60, demand.episode_vehicles: 8}
  - {name: "incentive: flow 1 h", base: ../intersection.yaml, set: {compliance: incentive}}
  - name: "delay: strict"
    base: ../intersection.yaml
    set: {compliance: full, concurrent: false}
    axes: {strategy: [gameplan]}
seeds: 10
