# Gridlock on a ring of junctions: four right_before_left junctions around a 60 m block
# (each side holds about 6 queued cars), 700 veh/h on each arm with random destinations round
# the ring, more than the ring carries. With control.cycle_reserve_veh: 0 the ring can fill
# until every lead waits for the next full side.
#   gameplan-sumo run scenarios/ring-block.yaml
#   gameplan-sumo sweep scenarios/sweeps/gridlock-ring.yaml --out docs/results/gridlock-ring
schema_version: 1
network: ring-block
strategy: gameplan
duration_s: 600
drain_s: 0
demand: {veh_per_hour: 700}
drivers: {aggressive_share: 0.33}
