# The paper's Table "accuracy" (collision, deadlock and success rates by number of vehicles),
# rebuilt in SUMO for our strategies: the crossing, episodes, 33 % aggressive, held drivers who
# may break form (default trigger: impatience). Every cell: 30 seeds x 30 episodes. Report: gameplan-sumo report DIR -> report/accuracy_table.md
schema_version: 1
name: paper-accuracy
base: ../intersection.yaml
set:
  compliance: incentive
  demand.mode: episode
  demand.episode_count: 30
  demand.episode_interval_s: 60
  drivers.aggressive_share: 0.33
  drain_s: 120
axes:
  strategy: [gameplan, economic, fifo, random, sumo]
  demand.episode_vehicles: [2, 3, 4, 6, 8, 10]
seeds: 30
