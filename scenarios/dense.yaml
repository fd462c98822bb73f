# The crossing at about the paper's density: episodes of 20 vehicles that reach the junction
# together (the paper's scenes have ~20 vehicles within 4,800 m2, about a 70 m square; here
# 20 vehicles within the four 50 m control zones and their queues), a third aggressive.
# Where the graph part of CMetric (cmetric-graph) has neighbours to measure.
schema_version: 1
name: dense
network: intersection
junctions: [C]
strategy: gameplan
compliance: full
seed: 1
duration_s: 1800               # 30 episodes, 60 s apart
drain_s: 300
step_length_s: 0.5
demand:
  mode: episode
  episode_vehicles: 20
  episode_count: 30
  episode_interval_s: 60
  episode_jitter_s: 2
drivers:
  aggressive_share: 0.33
