# Issue 18's pacing study: does pacing held vehicles to their turn (control.pacing:
# advisory) save stops, fuel and time against holds only, SUMO's own rules and today's
# signals? NOT RUN YET (about 1,000 runs; docs/results/pacing will hold it).
#   gameplan-sumo sweep scenarios/sweeps/pacing.yaml --out docs/results/pacing --workers 2
#   gameplan-sumo report docs/results/pacing
#
# Arms: gameplan holds only, gameplan paced, fifo paced (the turn order without bids),
# SUMO's rules, and today's signals (SUMO's actuated programs: the crossing signalized, the
# real networks' own signals). Human model, two levels, zipped: exact (full compliance,
# advice followed at once and exactly: connected vehicles) and the default human model
# (incentive compliance: impatient drivers may break form; advice followed 1 s late at
# each driver's own share, drivers.advice_lag_s / advice_speed_noise defaults).
# Endpoints: mean time loss, time to goal, stops per vehicle, fuel and CO2 per vehicle,
# collisions (SUMO's check) and serious TTC conflicts; throughput at saturation on the
# crossing. 30 seeds a cell, common random numbers (seeds 1-30 in every cell).
schema_version: 1
name: pacing
set:
  drivers.aggressive_share: 0.33
seeds: 30
blocks:
  - name: crossing
    base: ../intersection.yaml
    axes: &controlled
      strategy: [gameplan, fifo]
      control.pacing: ["off", advisory]
      compliance: [full, incentive]
      drivers.advice_lag_s: [0.0, 1.0]
      drivers.advice_speed_noise: [0.0, 0.1]
    zip: &human [[compliance, drivers.advice_lag_s, drivers.advice_speed_noise]]
    exclude: &holds-only-gameplan
      - {strategy: fifo, control.pacing: "off"}
  - name: crossing-sumo
    base: ../intersection.yaml
    axes: {strategy: [sumo]}
  - name: crossing-signals
    base: ../intersection.yaml
    set: {network: intersection_signal, junctions: auto, signals: actuated}
    axes: {strategy: [sumo]}
  - name: crossing-saturation
    base: ../intersection.yaml
    set: {demand.veh_per_hour: 700, duration_s: 1200, drain_s: 300}
    axes:
      strategy: [gameplan, fifo, sumo]
      control.pacing: ["off", advisory]
    exclude:
      - {strategy: fifo, control.pacing: "off"}
      - {strategy: sumo, control.pacing: advisory}
  - name: roundabout
    base: ../roundabout.yaml
    axes: *controlled
    zip: *human
    exclude: *holds-only-gameplan
  - name: roundabout-sumo
    base: ../roundabout.yaml
    axes: {strategy: [sumo]}
  - name: kuehne
    base: ../real/kuehne.yaml
    set: {signals: remove}
    axes: *controlled
    zip: *human
    exclude: *holds-only-gameplan
  - name: kuehne-baselines
    base: ../real/kuehne.yaml
    axes: {strategy: [sumo], signals: [remove, actuated]}
  - name: drt
    base: ../real/drt.yaml
    set: {signals: remove}
    axes: *controlled
    zip: *human
    exclude: *holds-only-gameplan
  - name: drt-baselines
    base: ../real/drt.yaml
    axes: {strategy: [sumo], signals: [remove, keep]}
