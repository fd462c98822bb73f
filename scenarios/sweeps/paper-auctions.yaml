# The paper's Table "comp_auctions" (collisions with different bidding strategies), rebuilt in
# SUMO: the crossing, episodes of vehicles that reach it together, envious drivers.
# Every cell: 10 seeds x 30 episodes. Report: gameplan-sumo report DIR -> report/auctions_table.md
schema_version: 1
name: paper-auctions
base: ../intersection.yaml
set:
  compliance: incentive
  demand.mode: episode
  demand.episode_count: 30
  demand.episode_interval_s: 60
  demand.episode_vehicles: 8
  drivers.aggressive_share: 0.33
  drain_s: 120
axes:
  strategy: [gameplan, economic, fifo, random, sumo]
blocks:
  - name: "% aggressive"
    axes: {drivers.aggressive_share: [0.2, 0.25, 0.33, 0.5]}
  - name: "# aggressive"
    axes: {drivers.aggressive_count: [1, 2]}
  - name: "# vehicles (1 aggressive)"
    set: {drivers.aggressive_count: 1}
    axes: {demand.episode_vehicles: [4, 6, 8, 10]}
  - name: "max speed"
    axes: {speed_limit: [45mph, 60mph]}
seeds: 10
