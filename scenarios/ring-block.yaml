# Gridlock on a ring of junctions: four right_before_left junctions around a 60 m block,
# every vehicle driving three sides of it, more demand than the ring carries. With
# control.cycle_reserve_veh: 0 the ring can fill until every lead waits for the next full side.
#   gameplan-sumo run scenarios/ring-block.yaml
#   gameplan-sumo sweep scenarios/sweeps/gridlock-ring.yaml --out docs/results/gridlock-ring
schema_version: 1
network: ring-block
strategy: gameplan
duration_s: 600
drain_s: 0
demand: {mode: routes, route_files: [ring-block.rou.xml]}
drivers: {aggressive_share: 0.33}
