# "kuehne" (SUMO's tools/game/kuehne/kuehne.net.xml, a netgenerate 2 x 2 grid, 300 m square):
# 12 nodes, all traffic_light (4 crossings A0 A1 B0 B1 and 8 signalized fringe ends). With
# signals: keep nothing is left to control (validate refuses it), so signals: remove puts
# the crossings under control. Used from the installed SUMO.
# Demand: the game's tools/game/kuehne/kuehne.rou.xml (a horizontal flow every 2 s and a
# vertical one every 4 s over random straight routes, to 90000 s), cut to the first
# duration_s; every vehicle is a passenger car (the game's trolleys and ants are not).
# The game has no sumocfg for kuehne: step 0.5 s.
schema_version: 1
name: real-kuehne
network: sumo:tools/game/kuehne/kuehne.net.xml
junctions: auto
signals: remove              # keep: no junction left to control (all 12 are signalized)
strategy: sumo
compliance: full
seed: 1
duration_s: 600
drain_s: 300
step_length_s: 0.5
demand:
  mode: routes
  route_files: [sumo:tools/game/kuehne/kuehne.rou.xml]
drivers:
  aggressive_share: 0.33
