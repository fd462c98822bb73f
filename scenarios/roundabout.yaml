# 4-arm single-lane roundabout; each entry (RN, RW, RS, RE) is a junction.
schema_version: 1
name: roundabout
network: roundabout
junctions: [RN, RW, RS, RE]
strategy: sumo                 # sumo (no controller) | gameplan | economic | fifo | random
compliance: full               # full | incentive (envious drivers may break form)
concurrent: true               # non-conflicting movements go together (false: one at a time)
seed: 1
duration_s: 3600
drain_s: 600
step_length_s: 0.5
speed_limit: null
demand:
  mode: flow
  veh_per_hour: 150            # per arm
  episode_vehicles: 4
drivers:
  aggressive_share: 0.33
  aggressive_count: null
sumo:
  options: {}
