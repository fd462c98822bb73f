# A10KW (SUMO's game "A10KW", tools/game/A10KW/osm.net.xml): an OpenStreetMap extract
# around the A10 motorway junction at Königs Wusterhausen, south of Berlin; 232 nodes: 114
# priority, 92 right_before_left, 2 traffic_light, 24 dead_end. Used from the installed SUMO.
# Demand: the game's routed passenger and truck vehicles (osm.passenger.rou.xml,
# osm.truck.rou.xml: 1,820 vehicles over 1800 s; A10KW.sumocfg adds the _mw/_mwb motorway
# variants, left out here), cut to the first duration_s. Every vehicle is a passenger car
# with a driver from the population. A10KW.sumocfg: step 0.5 s, end 1800 s.
schema_version: 1
name: real-a10kw
network: sumo:tools/game/A10KW/osm.net.xml
junctions: auto
signals: keep
strategy: sumo
compliance: full
seed: 1
duration_s: 900
drain_s: 300
step_length_s: 0.5
demand:
  mode: routes
  route_files:
    - sumo:tools/game/A10KW/osm.passenger.rou.xml
    - sumo:tools/game/A10KW/osm.truck.rou.xml
drivers:
  aggressive_share: 0.33
