# A real city extract: the OpenStreetMap network that ships inside SUMO's wheel
# (tools/game/DRT/osm.net.xml: 533 priority, 108 right_before_left, 20 signalized junctions,
# bus-only and pedestrian edges). Used from the installed SUMO, never copied.
# junctions: auto controls every unsignalized junction whose movements conflict (the rest
# are reported and left to SUMO); signals: keep leaves the 20 signals running
# (signals: remove is the "take these signals out" what-if).
schema_version: 1
name: city-osm
network: sumo:tools/game/DRT/osm.net.xml
junctions: auto
signals: keep
strategy: gameplan             # sumo (no controller) | gameplan | economic | fifo | random
compliance: full
seed: 1
duration_s: 600                # demand period [s]
drain_s: 600
step_length_s: 0.5
demand:
  mode: flow
  veh_per_hour: 30             # per fringe entry (28 of them), passenger cars on lanes they may use
drivers:
  aggressive_share: 0.33
