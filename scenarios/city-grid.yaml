# A district of 100 unsignalized junctions: the bundled 10 x 10 right_before_left grid
# (built by netgenerate on demand), every junction under control with junctions: auto.
# Poisson flows enter at each of the 40 fringe edges; 10 simulated minutes.
schema_version: 1
name: city-grid
network: city-grid
junctions: auto
strategy: gameplan             # sumo (no controller) | gameplan | economic | fifo | random
compliance: full
seed: 1
duration_s: 600                # demand period [s]
drain_s: 600
step_length_s: 0.5
demand:
  mode: flow
  veh_per_hour: 150            # per entry edge (40 of them)
drivers:
  aggressive_share: 0.33
