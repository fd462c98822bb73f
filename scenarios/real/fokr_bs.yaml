# Braunschweig research intersection (SUMO's game "fokr_bs_demo",
# tools/game/fokr_bs_demo/fokr_bs.net.xml.gz): one large signalized crossing with its
# approach and exit segments; 24 nodes: 23 priority (lane-count changes and turn-lane splits
# along the approaches), 1 traffic_light. Used from the installed SUMO.
# Demand: the game's measured vehicle trips 15:00-16:00 (15_16_veh.trips.xml.gz, 2,325 cars,
# trucks, vans, motorbikes; bicycle and pedestrian files left out), shifted to start at 0 s
# by tools/real_demand.py into fokr_bs.veh.trips.xml (beside this file), cut to the first
# duration_s. fokr_bs_demo.sumocfg uses step 0.05 s; 0.2 s here keeps a run in time.
schema_version: 1
name: real-fokr_bs
network: sumo:tools/game/fokr_bs_demo/fokr_bs.net.xml.gz
junctions: auto
signals: keep
strategy: sumo
compliance: full
seed: 1
duration_s: 900
drain_s: 300
step_length_s: 0.2
demand:
  mode: routes
  route_files: [fokr_bs.veh.trips.xml]
drivers:
  aggressive_share: 0.33
