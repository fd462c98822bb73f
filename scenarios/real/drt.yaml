# An OpenStreetMap city extract (SUMO's game "DRT", tools/game/DRT/osm.net.xml): 1,033
# nodes: 533 priority, 108 right_before_left, 20 traffic_light, 3 rail_signal, 3 rail_crossing,
# 366 dead_end; bus-only and pedestrian edges. Used from the installed SUMO.
# Demand: the game has no car demand (only DRT rides), so the package's own generated flow
# demand (as scenarios/city-osm.yaml, three times its rate): 90 veh/h at each fringe entry, passenger cars on lanes
# they may use, random destinations (what randomTrips.py would do, seeded by the run's seed).
# DRT.sumocfg uses step 0.2 s with every signal off; 0.5 s and signals kept here.
schema_version: 1
name: real-drt
network: sumo:tools/game/DRT/osm.net.xml
junctions: auto
signals: keep
strategy: sumo
compliance: full
seed: 1
duration_s: 600
drain_s: 300
step_length_s: 0.5
demand:
  mode: flow
  veh_per_hour: 90
drivers:
  aggressive_share: 0.33
