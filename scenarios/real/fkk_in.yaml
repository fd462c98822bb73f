# Ingolstadt (SUMO's game "fkk_in", tools/game/fkk_in/ingolstadt.net.xml.gz): a few streets
# around one signalized crossing; 31 nodes: 21 priority, 2 right_before_left, 2 traffic_light,
# 6 dead_end. Used from the installed SUMO, never copied.
# Demand: the game's own tools/game/fkk_in/fkk_in.rou.xml (17 flows, fixed periods 10-60 s,
# about 2,500 veh/h in all, running to 90000 s), cut to the first duration_s by routes mode.
# The game mixes buses, trucks and bicycles in; here every vehicle is a passenger car driven
# by a driver from the population (routes as duarouter gives them). fkk_in.sumocfg: step 0.2 s.
schema_version: 1
name: real-fkk_in
network: sumo:tools/game/fkk_in/ingolstadt.net.xml.gz
junctions: auto
signals: keep
strategy: sumo
compliance: full
seed: 1
duration_s: 600
drain_s: 300
step_length_s: 0.2
demand:
  mode: routes
  route_files: [sumo:tools/game/fkk_in/fkk_in.rou.xml]
drivers:
  aggressive_share: 0.33
