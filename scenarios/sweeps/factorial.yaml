# The factorial study of issue 19: do the headline findings survive the human model's
# assumptions? Pre-registered in docs/results/factorial/README.md (endpoints, contrasts,
# Holm family, decision rule) before any run. NOT RUN YET: 8,420 runs, about 13 CPU hours
# at the run times measured on the shared 2-core machine (episodes 2-4 s, 1 h flow 2-16 s).
#   gameplan-sumo sweep scenarios/sweeps/factorial.yaml --out docs/results/factorial
#   gameplan-sumo report docs/results/factorial
#
# Factors: incentive.hazard_shape (proportional | none | class) x incentive.complier_risk
# (zeroed | kept) x drivers.commandable_share (1.0 | 0.5), on the crossing, in episodes and
# in 1 h of flow, 33 % aggressive, base defection rate 0.04 / s.
# Arms: gameplan (cmetric+speed), gameplan with the max-speed-ratio bid, oracle (ablation:
# the true valuation), fifo, random, economic; SUMO's rules; matched-compliance SUMO.
# Primary cells (complier_risk zeroed, every vehicle commandable): 100 seeds; every other
# cell 30 (seeds 1..30 of the same demand and drivers: common random numbers throughout).
# SUMO's rules are run once per demand mode: none of the factors changes a run without a
# controller (they act on held drivers and commands only), so that arm is every cell's.
# The matched-compliance rates (drivers.sumo_rule_breaking) were calibrated on seeds
# 1001-1010 with tools/calibrate_matched.py (records: docs/results/factorial/calibration/).
schema_version: 1
name: factorial
base: ../intersection.yaml
set:
  compliance: incentive
  drivers.aggressive_share: 0.33
  incentive.base_rate_per_s: 0.04
blocks:
  # --- episodes: 8 vehicles an episode, 30 episodes a run --------------------------------
  - name: episode-primary
    set: &episodes
      demand.mode: episode
      demand.episode_count: 30
      demand.episode_interval_s: 60
      demand.episode_vehicles: 8
      drain_s: 120
    axes: &controlled
      incentive.hazard_shape: [proportional, none, class]
      strategy: [gameplan, oracle, fifo, random, economic]
      behavior.profile: [cmetric+speed, max-speed-ratio]
    exclude: &one-profile
      - {strategy: oracle, behavior.profile: max-speed-ratio}
      - {strategy: fifo, behavior.profile: max-speed-ratio}
      - {strategy: random, behavior.profile: max-speed-ratio}
      - {strategy: economic, behavior.profile: max-speed-ratio}
    seeds: 100
  - name: episode-sumo
    set: *episodes
    axes: {strategy: [sumo]}
    seeds: 100
  - name: episode-matched
    set: *episodes
    axes:
      strategy: [sumo]
      incentive.hazard_shape: [proportional, none, class]
      drivers.sumo_rule_breaking:
        - {aggressive: 0.018565, conservative: 0.011972}  # proportional
        - {aggressive: 0.011055, conservative: 0.023839}  # none
        - {aggressive: 0.022528, conservative: 0.013846}  # class
    zip: [[incentive.hazard_shape, drivers.sumo_rule_breaking]]
    seeds: 100
  - name: episode-assumptions
    set: *episodes
    axes:
      incentive.hazard_shape: [proportional, none, class]
      strategy: [gameplan, oracle, fifo, random, economic]
      behavior.profile: [cmetric+speed, max-speed-ratio]
      incentive.complier_risk: [zeroed, kept]
      drivers.commandable_share: [1.0, 0.5]
    exclude:
      - {incentive.complier_risk: zeroed, drivers.commandable_share: 1.0}
      - {strategy: oracle, behavior.profile: max-speed-ratio}
      - {strategy: fifo, behavior.profile: max-speed-ratio}
      - {strategy: random, behavior.profile: max-speed-ratio}
      - {strategy: economic, behavior.profile: max-speed-ratio}
    seeds: 30
  - name: episode-junction-risk
    set: *episodes
    axes:
      drivers.junction_risk: [independent]
      incentive.hazard_shape: [proportional, none]
      strategy: [gameplan, oracle, fifo, random, economic, sumo]
      behavior.profile: [cmetric+speed, max-speed-ratio]
    exclude:
      - {incentive.hazard_shape: none, strategy: sumo}
      - {strategy: oracle, behavior.profile: max-speed-ratio}
      - {strategy: fifo, behavior.profile: max-speed-ratio}
      - {strategy: random, behavior.profile: max-speed-ratio}
      - {strategy: economic, behavior.profile: max-speed-ratio}
      - {strategy: sumo, behavior.profile: max-speed-ratio}
    seeds: 30
  # --- flow: 1 h of Poisson arrivals, 300 veh/h per approach ------------------------------
  - name: flow-primary
    set: &flow
      demand.mode: flow
    axes: *controlled
    exclude: *one-profile
    seeds: 100
  - name: flow-sumo
    set: *flow
    axes: {strategy: [sumo]}
    seeds: 100
  - name: flow-matched
    set: *flow
    axes:
      strategy: [sumo]
      incentive.hazard_shape: [proportional, none, class]
      drivers.sumo_rule_breaking:
        - {aggressive: 0.018599, conservative: 0.008715}  # proportional
        - {aggressive: 0.011202, conservative: 0.017304}  # none
        - {aggressive: 0.018599, conservative: 0.009467}  # class
    zip: [[incentive.hazard_shape, drivers.sumo_rule_breaking]]
    seeds: 100
  - name: flow-assumptions
    set: *flow
    axes:
      incentive.hazard_shape: [proportional, none, class]
      strategy: [gameplan, oracle, fifo, random, economic]
      behavior.profile: [cmetric+speed, max-speed-ratio]
      incentive.complier_risk: [zeroed, kept]
      drivers.commandable_share: [1.0, 0.5]
    exclude:
      - {incentive.complier_risk: zeroed, drivers.commandable_share: 1.0}
      - {strategy: oracle, behavior.profile: max-speed-ratio}
      - {strategy: fifo, behavior.profile: max-speed-ratio}
      - {strategy: random, behavior.profile: max-speed-ratio}
      - {strategy: economic, behavior.profile: max-speed-ratio}
    seeds: 30
  - name: flow-junction-risk
    set: *flow
    axes:
      drivers.junction_risk: [independent]
      incentive.hazard_shape: [proportional, none]
      strategy: [gameplan, oracle, fifo, random, economic, sumo]
      behavior.profile: [cmetric+speed, max-speed-ratio]
    exclude:
      - {incentive.hazard_shape: none, strategy: sumo}
      - {strategy: oracle, behavior.profile: max-speed-ratio}
      - {strategy: fifo, behavior.profile: max-speed-ratio}
      - {strategy: random, behavior.profile: max-speed-ratio}
      - {strategy: economic, behavior.profile: max-speed-ratio}
      - {strategy: sumo, behavior.profile: max-speed-ratio}
    seeds: 30
