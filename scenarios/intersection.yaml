# 4-way unsignalized crossing (junction C, right_before_left), 2 lanes each way,
# 1 simulated hour of Poisson flows, a third of the drivers aggressive.
schema_version: 1
name: intersection
network: intersection          # or intersection_allway_stop, intersection_priority, a .net.xml path
junctions: [C]
strategy: sumo                 # sumo (no controller) | gameplan | economic | fifo | random
compliance: full               # full | incentive (envious drivers may break form)
concurrent: true               # non-conflicting movements go together (false: one at a time)
seed: 1
duration_s: 3600               # demand period [s]
drain_s: 600                   # extra time for the last vehicles to finish [s]
step_length_s: 0.5
speed_limit: null              # null keeps the network's 13.89 m/s; e.g. 45mph
demand:
  mode: flow                   # flow | episode
  veh_per_hour: 300            # per approach (4 approaches): moderate, mean time loss ~7 s
  episode_vehicles: 4
drivers:
  aggressive_share: 0.33
  aggressive_count: null       # an exact number of aggressive drivers instead of a share
deadlock:
  standstill_s: null           # null: 30 s in flow mode, 10 s in episode mode
sumo:
  options: {}                  # extra SUMO options, e.g. {threads: 2}
