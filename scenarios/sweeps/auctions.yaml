# The auction strategies against SUMO's own right of way:
# - full compliance on the three bundled networks, 10 seeds (every collision would be a
#   controller bug);
# - the flow comparison: the crossing, 1 h of flow, 33 % aggressive, held drivers who may
#   break form (default trigger), 100 seeds (the episode tables: paper-auctions.yaml,
#   paper-accuracy.yaml);
# - delay on the crossing's flow under full compliance: concurrent vs strict (one at a time).
#   gameplan-sumo sweep scenarios/sweeps/auctions.yaml --out docs/results/auctions
#   gameplan-sumo report docs/results/auctions        -> report/summary.md
schema_version: 1
name: auctions
axes:
  strategy: [gameplan, economic, fifo, random, sumo]
blocks:
  - {name: "compliance: crossing", base: ../intersection.yaml, set: {compliance: full}}
  - {name: "compliance: roundabout", base: ../roundabout.yaml, set: {compliance: full}}
  - {name: "compliance: merge", base: ../merge.yaml, set: {compliance: full}}
  - {name: "incentive: flow 1 h", base: ../intersection.yaml, set: {compliance: incentive}, seeds: 100}
  - name: "delay: strict"
    base: ../intersection.yaml
    set: {compliance: full, concurrent: false}
    axes: {strategy: [gameplan]}
seeds: 10
