# The paper's Table "comp_auctions" (collisions with different bidding strategies), rebuilt in
# SUMO: the crossing, episodes of vehicles that reach it together, held drivers who may break
# form (the default trigger: impatience). 30 seeds x 30 episodes a cell; the headline cell
# (33 % aggressive, 8 vehicles) 100 seeds. The paper's "# vehicles: 8" column (1 aggressive) is
# the same runs as its "# aggressive: 1" column, so it appears once ("# aggressive: 1").
# Report: gameplan-sumo report DIR -> report/auctions_table.md, comparisons.md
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
seeds: 30
blocks:
  - name: "headline: 33 % aggressive, 8 vehicles"
    seeds: 100
  - name: "% aggressive"
    axes: {drivers.aggressive_share: [0.2, 0.25, 0.5]}
  - name: "# aggressive"
    axes: {drivers.aggressive_count: [1, 2]}
  - name: "# vehicles (1 aggressive)"
    set: {drivers.aggressive_count: 1}
    axes: {demand.episode_vehicles: [4, 6, 10]}
  - name: "max speed"
    axes: {speed_limit: [45mph, 60mph]}
