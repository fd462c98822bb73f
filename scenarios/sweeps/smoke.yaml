# A sweep that finishes in well under 2 minutes on 2 cores: 3 strategies x 2 shares x 2 seeds,
# 15 simulated minutes of the crossing each.
schema_version: 1
name: smoke
base: ../intersection.yaml
set:
  duration_s: 900
  drain_s: 120
  compliance: incentive
axes:
  strategy: [gameplan, fifo, sumo]
  drivers.aggressive_share: [0.2, 0.5]
seeds: 2
