# Braunschweig inner city (SUMO's game "bs3d", tools/game/bs3d/bs.net.xml); 205 nodes: 154
# priority, 40 right_before_left, 10 unregulated, 1 traffic_light. Used from the installed SUMO.
# Demand: the game's tools/game/bs3d/bs3d.rou.xml (12 routes through its central crossing,
# flows with fixed periods running to 90000 s), cut to the first duration_s. Every vehicle is a
# passenger car with a driver from the population. bs3d.sumocfg: step 0.2 s.
# signals: remove only. The one traffic light (cluster_104171179_28142770_28298581_28298587,
# the central crossing) is the game's: each of its 4 programs holds one direction green for
# 1000 s (the player switches programs), so under signals: keep program 0 never gives 10 of
# its 20 links green and half the approaches queue for good (SUMO's rules: 112 of 327
# vehicles departed, 2 arrived in 900 s). Removed, it becomes a priority node.
schema_version: 1
name: real-bs3d
network: sumo:tools/game/bs3d/bs.net.xml
junctions: auto
signals: remove
strategy: sumo
compliance: full
seed: 1
duration_s: 600
drain_s: 300
step_length_s: 0.2
demand:
  mode: routes
  route_files: [sumo:tools/game/bs3d/bs3d.rou.xml]
drivers:
  aggressive_share: 0.33
