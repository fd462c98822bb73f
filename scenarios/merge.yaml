# Highway on-ramp: 2-lane main road (main_in) and a 1-lane ramp zipping at junction Z.
schema_version: 1
name: merge
network: merge
junctions: [Z]
strategy: sumo                 # sumo (no controller) | gameplan | economic | fifo | random
compliance: full               # full | incentive (envious drivers may break form)
concurrent: true               # non-conflicting movements go together (false: one at a time)
seed: 1
duration_s: 3600
drain_s: 600
step_length_s: 0.5
speed_limit: null              # null keeps 27.78 m/s main road, 22.22 m/s ramp
demand:
  mode: flow
  veh_per_hour:                # per approach
    main_in: 1200
    ramp: 400
  episode_vehicles: 4
drivers:
  aggressive_share: 0.33
  aggressive_count: null
sumo:
  options: {}
